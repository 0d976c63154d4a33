"""``eband``: eband_local_planner (utexas-bwi, master eefda44), planners.md section 5.

One tick is the ROS wrapper's computeVelocityCommands: connect the robot pose at the front of the
band, append the plan frames that newly entered the window, optimise the band, and let the
controller (differential by default, holonomic with ``differential_drive: false``) turn it into
a command. A plan is set (setPlan: window, bubbles, refinement, one optimisation) when it is a
new one (a new ``plan_id``, or without one other contents), and again after a failed tick, as
move_base re-plans after a controller failure.
Once the goal is reached the planner stays done until a new plan, as move_base stops calling it.

setPlan's retry (``EBandPlannerROS::setPlan``): when the band cannot be built from the plan (a
frame in a lethal or inscribed cell, or a gap that cannot be closed), the wrapper clears the
local costmap (``Costmap2DROS::resetLayers``: the master grid and every layer back to their
default value) and tries once more. The retry, and the rest of that cycle, read the cleared
master grid, so the original drives; the next costmap update marks again what the scans then
see (marks of obstacles no longer in view are gone), a band through them fails that cycle,
move_base re-plans, and the next setPlan resets again: drive, fail, drive, fail (with a new plan
every cycle, as ``--plan odom-future`` gives, each cycle resets and drives). Here the reset is
``PlannerInput.reset_costmap`` (the replay's costmap, or the tick file's); the retry runs on the
costmap it returns, and the decisions of that tick carry ``extras["costmap_reset"] = True``.
Without it (None), a failed setPlan fails the tick. An empty plan window fails without a reset,
as in the original.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np

from dwatune.errors import PlannerError
from dwatune.planners.base import PlannerConfig
from dwatune.planners.description import WindowDescription
from dwatune.planners.eband.band import BandSettings, Bubble, CostField, ElasticBand
from dwatune.planners.eband.controller import differential_command
from dwatune.planners.eband.describe import eband_description
from dwatune.planners.eband.holonomic import holonomic_command
from dwatune.planners.eband.params import EBandParams
from dwatune.planners.shared.plan import plan_key
from dwatune.types import F64, Costmap, Decision, DecisionStatus, PlannerInput

__all__ = ["EBandPlanner", "plan_window"]


def plan_window(
    plan: F64, pose: F64, costmap: Costmap, counts: tuple[int, int]
) -> tuple[F64, tuple[int, int]]:
    """Return the plan frames in the window and their start/end counts (eband's transform).

    Counts are taken from the plan's end. The search starts at the previous start count; the
    window opens at the first frame within ``R = max(W, H) / 2`` of the robot (squared distance
    ``<= R^2``; W, H the costmap size in metres as costmap_2d gives it, (n - 0.5) res) and
    closes after the first frame at or beyond R, which is included. No frame within R: an empty
    window and counts (0, 0).
    """
    k = int(plan.shape[0])
    # getSizeInMetersX/Y: (size - 1 + 0.5) * resolution.
    width = (costmap.size_x - 1 + 0.5) * costmap.resolution
    height = (costmap.size_y - 1 + 0.5) * costmap.resolution
    threshold = max(width / 2.0, height / 2.0)
    sq_threshold = threshold * threshold
    px, py = float(pose[0]), float(pose[1])
    xs = plan[:, 0].tolist()
    ys = plan[:, 1].tolist()
    start = end = 0
    i = k - counts[0]
    sq = math.inf
    while i < k and sq > sq_threshold:
        dx, dy = px - xs[i], py - ys[i]
        sq = dx * dx + dy * dy
        if sq > sq_threshold:
            i += 1
        else:
            start = k - i
    first = i
    while i < k and sq < sq_threshold:
        dx, dy = px - xs[i], py - ys[i]
        sq = dx * dx + dy * dy
        end = k - i
        i += 1
    return plan[first:i], (start, end)


def _check(p: EBandParams) -> None:
    positive = ["costmap_weight"]
    if not p.differential_drive:
        positive += ["max_vel_lin", "max_vel_th", "k_damp", "virtual_mass", "Ctrl_Rate"]
        positive.append("max_rotational_acceleration")
    for name in positive:
        value = getattr(p, name)
        if not value > 0.0:
            msg = f"EBandPlannerROS/{name} must be positive, got {value}"
            raise PlannerError(msg)


class EBandPlanner:
    """The elastic band local planner; state between ticks: the band, the window counts, the
    final-turn flag, the holonomic controller's velocity and the goal-reached latch."""

    name: ClassVar[str] = "eband"
    resets_costmap: ClassVar[bool] = True
    """It may call ``PlannerInput.reset_costmap`` (so it needs costmaps of its own)."""
    Params: ClassVar[type[EBandParams]] = EBandParams

    def __init__(self, config: PlannerConfig[EBandParams]) -> None:
        _check(config.params)
        self.config = config
        self.params = config.params
        self.settings = BandSettings.from_params(
            config.params, config.footprint.circumscribed_radius
        )
        self._band: list[Bubble] | None = None
        self._plan_key: str | None = None
        self._counts = (0, 0)
        self._goal_reached = False
        self._final_turn = False
        self._velocity = (0.0, 0.0, 0.0)
        self._stale = True

    # --- state ---------------------------------------------------------------------------

    def get_state(self) -> dict[str, Any]:
        """Return the state between ticks as JSON-serialisable values."""
        return {
            "band": None if self._band is None else [list(b) for b in self._band],
            "plan_key": self._plan_key,
            "counts": list(self._counts),
            "goal_reached": self._goal_reached,
            "final_turn": self._final_turn,
            "velocity": list(self._velocity),
            "stale": self._stale,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state returned by :meth:`get_state`."""
        try:
            band = state["band"]
            self._band = None if band is None else [_bubble(b) for b in band]
            self._plan_key = state["plan_key"]
            a, b = state["counts"]
            self._counts = (int(a), int(b))
            self._goal_reached = bool(state["goal_reached"])
            self._final_turn = bool(state["final_turn"])
            vx, vy, w = state["velocity"]
            self._velocity = (float(vx), float(vy), float(w))
            self._stale = bool(state["stale"])
        except (KeyError, TypeError, ValueError) as err:
            msg = f"eband state is not one written by get_state ({err!r})"
            raise PlannerError(msg) from err

    # --- one tick ------------------------------------------------------------------------

    def plan(self, inp: PlannerInput) -> Decision:
        """Return the decision for one tick (see the module docstring)."""
        t0 = time.perf_counter()
        decision = self._tick(inp)
        decision.timings["plan"] = time.perf_counter() - t0
        return decision

    def _tick(self, inp: PlannerInput) -> Decision:
        plan = inp.plan
        if plan is None or plan.shape[0] == 0:
            return self._decision(DecisionStatus.NO_PLAN, "no_plan")
        band = self._band_on(inp.costmap)
        key = plan_key(inp)
        reset = False
        if key != self._plan_key or self._stale:
            self._plan_key = key
            ok, band, reset = self._set_plan(band, plan, inp)
            if not ok:
                return self._fail(reset)
        elif self._goal_reached:
            return self._decision(DecisionStatus.GOAL_REACHED, "goal_reached")
        current = self._update_band(band, plan, inp)
        if current is None:
            return self._fail(reset)
        return self._control(current, reset)

    def _band_on(self, costmap: Costmap) -> ElasticBand:
        return ElasticBand(CostField(costmap, self.params.costmap_weight), self.settings)

    def _set_plan(
        self, band: ElasticBand, plan: F64, inp: PlannerInput
    ) -> tuple[bool, ElasticBand, bool]:
        """setPlan: the window from the plan's start, bubbles, refinement, one optimisation.

        Returns (success, the band operations to use for the rest of the tick, whether the
        costmap was reset for the retry).
        """
        k = int(plan.shape[0])
        frames, counts = plan_window(plan, inp.pose, inp.costmap, (k, k))
        if frames.shape[0] == 0:
            self._band = None  # move_base aborts here; no band is in use until the next plan
            return False, band, False
        new = band.set_plan(frames.tolist())
        reset = False
        if new is None and inp.reset_costmap is not None:
            reset = True  # resetLayers(), then the same transformed plan once more
            band = self._band_on(inp.reset_costmap())
            new = band.set_plan(frames.tolist())
        if new is None:
            self._band = None
            return False, band, reset
        self._band = new
        self._counts = counts
        band.optimize(self._band)  # the wrapper ignores this result
        self._goal_reached = False
        self._stale = False
        return True, band, reset

    def _update_band(self, band: ElasticBand, plan: F64, inp: PlannerInput) -> list[Bubble] | None:
        """Connect the robot, append frames newly in the window, optimise (in that order).

        Returns the optimised band, or None when a step fails (the band keeps the steps that
        succeeded, as the original's member band does).
        """
        if self._band is None:
            return None
        connected = band.connect_front(self._band, inp.pose.tolist())
        if connected is None:
            return None
        self._band = connected
        frames, counts = plan_window(plan, inp.pose, inp.costmap, self._counts)
        if frames.shape[0] == 0:
            return None
        if self._counts[1] > counts[1]:
            if self._counts[1] > counts[0]:
                new = frames
            else:
                new = frames[counts[0] - self._counts[1] + 1 :]
            appended = band.append_back(self._band, new.tolist())
            if appended is None:
                return None
            self._band = appended
            self._counts = counts
        return self._band if band.optimize(self._band) else None

    def _control(self, band: list[Bubble], reset: bool) -> Decision:
        p = self.params
        if p.differential_drive:
            cmd = differential_command(band, p, self._final_turn)
            self._final_turn = cmd.final_turn
            command = (cmd.v, 0.0, cmd.w)
            goal_reached, mode = cmd.goal_reached, cmd.mode
        else:
            holo = holonomic_command(band, p, self.settings.robot_radius, self._velocity)
            self._velocity = holo.velocity
            command = holo.command
            goal_reached = holo.goal_reached
            mode = "goal_reached" if goal_reached else "band"
        self._goal_reached = goal_reached
        if goal_reached:
            return self._decision(DecisionStatus.GOAL_REACHED, "goal_reached", reset=reset)
        return self._decision(DecisionStatus.OK, mode, command, reset)

    def _fail(self, reset: bool = False) -> Decision:
        self._stale = True
        return self._decision(DecisionStatus.NO_VALID_TRAJECTORY, "band", reset=reset)

    def _decision(
        self,
        status: DecisionStatus,
        mode: str,
        command: tuple[float, float, float] = (0.0, 0.0, 0.0),
        reset: bool = False,
    ) -> Decision:
        bubbles = np.array(
            [(b[0], b[1], b[3]) for b in self._band or ()], dtype=np.float64
        ).reshape(-1, 3)
        extras: dict[str, Any] = {"bubbles": bubbles}
        if reset:
            extras["costmap_reset"] = True
        return Decision(
            command=np.array(command, dtype=np.float64),
            status=status,
            mode=mode,
            extras=extras,
        )

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """Its search space for ``plot-window`` (eband has no window: it samples nothing)."""
        return eband_description(self.params)


def _bubble(values: Any) -> Bubble:
    x, y, th, r = values
    return float(x), float(y), float(th), float(r)
