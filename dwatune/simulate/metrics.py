"""The outcome of a simulated run and its figures.

- ``status``: ``succeeded`` (the planner's own goal check: its decision GOAL_REACHED),
  ``collided`` (the unpadded footprint's outline crossed an occupied map cell), ``timed_out``
  or ``stuck`` (no progress for move_base's oscillation timeout, or no valid command for its
  controller patience, after the recoveries);
- ``time_s``: simulated seconds until the outcome; ``path_length_m``: the true path's length;
- ``min_clearance_m``: the smallest distance between the footprint's outline and an occupied
  cell over the run (cell centre to cell centre, as the replay's clearance);
- ``mean_abs_accel``, ``mean_abs_jerk``: means of ``|dv/dt|`` and ``|d^2 v/dt^2|`` of the
  true translational velocity vector (m/s^2, m/s^3), and the same of the yaw rate
  (``..._yaw``), sampled at the control period;
- ``barn_score``: the BARN challenge's score, ``success * t_opt / clip(t, 2 t_opt, 8 t_opt)``
  with ``t_opt = reference length / 2 m/s`` (the challenge's published formula; the reference
  length is the scenario's ``path_length`` or, without one, the first global plan's length).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from dwatune.types import F64

BARN_MAX_SPEED = 2.0


@dataclass(frozen=True, slots=True)
class Outcome:
    """What became of one run (module docstring)."""

    status: str
    reason: str
    time_s: float
    path_length_m: float
    min_clearance_m: float
    mean_abs_accel: float
    mean_abs_jerk: float
    mean_abs_accel_yaw: float
    mean_abs_jerk_yaw: float
    recoveries: int
    ticks: int
    reference_length_m: float
    barn_score: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return asdict(self)


def barn_score(succeeded: bool, time_s: float, reference_length_m: float) -> float:
    """The BARN score of a run (module docstring); 0 unless it succeeded."""
    if not succeeded or not reference_length_m > 0.0:
        return 0.0
    t_opt = reference_length_m / BARN_MAX_SPEED
    return float(t_opt / np.clip(time_s, 2.0 * t_opt, 8.0 * t_opt))


def smoothness(velocity: F64, dt: float) -> tuple[float, float, float, float]:
    """Mean ``|dv/dt|`` and ``|d^2 v/dt^2|`` of the translational velocity (``velocity`` (N, 3)
    body twists at ``dt`` apart, compared as vectors in the body frame) and of the yaw rate;
    NaN where there are too few samples."""
    v = np.asarray(velocity, dtype=np.float64).reshape(-1, 3)
    if v.shape[0] < 2:
        return (float("nan"),) * 4
    a = np.diff(v, axis=0) / dt
    lin = float(np.mean(np.hypot(a[:, 0], a[:, 1])))
    yaw = float(np.mean(np.abs(a[:, 2])))
    if v.shape[0] < 3:
        return lin, float("nan"), yaw, float("nan")
    j = np.diff(a, axis=0) / dt
    return lin, float(np.mean(np.hypot(j[:, 0], j[:, 1]))), yaw, float(np.mean(np.abs(j[:, 2])))
