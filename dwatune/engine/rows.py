"""A tick's result row: what was seen, what the planner decided, why samples were rejected.

Every sample a planner rejects is counted under its reason, one ``rejected_<reason>`` column
each (:meth:`~dwatune.types.SampleSet.rejection_counts`): the names of
:class:`~dwatune.types.SampleStatus` other than KEPT (:data:`REJECTIONS`, on every row), then a
planner's own reasons (a plugin critic's name) on the rows of its sample sets, so the columns of
a tick add up to ``samples_tried - samples_kept``.
``rejected_skipped`` counts samples a planner did not roll out because they could not change its
decision (revisited-dwa without kept rollouts): not judged, so not in ``samples_collision_free``.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from dwatune.costmap.clearance import ObstacleDistance, constant_velocity_rollout, judge_rollout
from dwatune.footprint import Footprint
from dwatune.types import Decision, DecisionStatus, Frame, SampleStatus

DBL_MAX = float(np.finfo(np.float64).max)
#: Horizon (s) over which a command without a rollout (eband) is checked for collisions.
COMMAND_HORIZON_S = 1.7

#: Every rejection reason, lower-case, by its status code (KEPT's slot is empty).
REASONS: tuple[str, ...] = tuple(
    "" if s is SampleStatus.KEPT else s.name.lower() for s in sorted(SampleStatus)
)
#: The built-in rejection columns, in status-code order (every row has them).
REJECTIONS: tuple[str, ...] = tuple(f"rejected_{r}" for r in REASONS if r)

# The statuses of samples the limits removed before any rollout, and of illegal rollouts.
_LIMITED = (SampleStatus.TOO_SLOW, SampleStatus.TOO_FAST, SampleStatus.NO_MOTION)
_ILLEGAL = (
    SampleStatus.COLLISION,
    SampleStatus.OFF_MAP,
    SampleStatus.NO_PATH,
    SampleStatus.OSCILLATION,
)
_NO_REJECTIONS = dict.fromkeys(REJECTIONS, 0)


def tick_row(
    start_ns: int,
    frame: Frame,
    decision: Decision,
    distance: ObstacleDistance,
    footprint: Footprint,
    period_s: float,
    costmap_s: float,
    plan_s: float,
) -> dict[str, Any]:
    """The row of one tick; ``start_ns`` is where ``time_s`` counts from, ``period_s`` the
    controller period (the step of a command's rollout when the planner gives none)."""
    cmd = frame.cmd if frame.cmd is not None else np.full(3, np.nan)
    row: dict[str, Any] = {
        "tick": frame.index,
        "time_s": (frame.time_ns - start_ns) / 1e9,
        "stamp_ns": frame.time_ns,
        "x": frame.pose[0],
        "y": frame.pose[1],
        "yaw": frame.pose[2],
        "vx": frame.velocity[0],
        "vy": frame.velocity[1],
        "omega": frame.velocity[2],
        "cmd_vx": decision.command[0],
        "cmd_vy": decision.command[1],
        "cmd_omega": decision.command[2],
        "rec_vx": cmd[0],
        "rec_vy": cmd[1],
        "rec_omega": cmd[2],
        "status": decision.status.value,
        "mode": decision.mode,
        "has_plan": frame.plan is not None,
        "odom_age_s": math.nan if frame.odom_ns is None else (frame.time_ns - frame.odom_ns) / 1e9,
    }
    samples = decision.samples
    if samples is not None:
        status = samples.status.astype(np.intp)
        counts = np.bincount(status, minlength=len(REASONS)).tolist()
        limited = sum(counts[s] for s in _LIMITED)
        # A skipped sample was never rolled out: its legality is unknown, not collision-free.
        unjudged = sum(counts[s] for s in _ILLEGAL) + counts[SampleStatus.SKIPPED]
        n = len(samples)
        row["samples_tried"] = n
        row["samples_within_limits"] = n - limited
        row["samples_collision_free"] = n - limited - unjudged
        row["samples_kept"] = counts[SampleStatus.KEPT]
        chosen = samples.chosen
        row["best_total"] = _applicable(samples.total[chosen]) if chosen >= 0 else math.nan
        terms = (
            [_applicable(v) for v in samples.terms[chosen].tolist()]
            if chosen >= 0
            else [math.nan] * len(samples.term_names)
        )
        row.update(zip(_term_columns(samples.term_names), terms, strict=True))
        rollout = samples.chosen_rollout
        judged = chosen >= 0 and rollout is not None
        own = samples.rejection_counts()
        rejected = {f"rejected_{reason}": n for reason, n in own.items()}
    else:
        row.update(samples_tried=0, samples_within_limits=0, samples_collision_free=0)
        row.update(samples_kept=0, best_total=_applicable(decision.cost))
        rollout = None
        judged = False
        rejected = _NO_REJECTIONS
    # A NaN command (eband with fix_zero_speed_nan false) has no rollout to check.
    moving = bool(np.any(decision.command != 0.0)) and bool(np.isfinite(decision.command).all())
    if rollout is None and decision.status is DecisionStatus.OK and moving:
        rollout = constant_velocity_rollout(
            frame.pose, decision.command, COMMAND_HORIZON_S, period_s
        )
    row.update(judge_rollout(distance, footprint, rollout, judged))
    here = distance.along(footprint, frame.pose[None, :])
    row["actual_clearance_m"] = here if math.isfinite(here) else math.nan
    row["actual_collision"] = bool(here == 0.0)
    row.update(rejected)
    row["costmap_ms"] = 1e3 * costmap_s
    row["plan_ms"] = 1e3 * plan_s
    return row


def _applicable(value: float) -> float:
    """``value``, or NaN where it is not a real figure: an infinite total, or a term of
    DBL_MAX (dwa's map-grid critics on a stop or rotate check, whose grids were never made)."""
    return float(value) if abs(value) < DBL_MAX else math.nan


@functools.lru_cache(maxsize=32)
def _term_columns(names: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(f"term_{name}" for name in names)
