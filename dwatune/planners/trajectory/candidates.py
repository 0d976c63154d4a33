"""TrajectoryPlanner's sampling window and candidate list, and the originals' angle helpers.

The window and samples follow createTrajectories (planners.md section 2, "Sampling window"):
samples are accumulated by repeated addition of the step, as the original does, so they match it
bit for bit.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.planners.trajectory.search import (
    GROUP_ESCAPE,
    GROUP_FORWARD,
    GROUP_HOLONOMIC,
    GROUP_IN_PLACE,
    GROUP_LATERAL,
)
from dwatune.types import F64

_LEADING_FLOAT = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")


def quat_yaw(yaw: float) -> float:
    """Yaw after the original's round trip through a quaternion (setRPY, then tf2::getYaw).

    This is how an odometry angular velocity above pi rad/s wraps.
    """
    half = yaw * 0.5
    z = math.sin(half)
    w = math.cos(half)
    return math.atan2(2.0 * (0.0 * 0.0 + w * z), w * w + 0.0 - 0.0 - z * z)


def shortest_angular_distance(a_from: float, a_to: float) -> float:
    """angles::shortest_angular_distance: ``to - from`` normalised into (-pi, pi] with fmod."""
    two_pi = 2.0 * math.pi
    a = math.fmod(math.fmod(a_to - a_from, two_pi) + two_pi, two_pi)
    return a - two_pi if a > math.pi else a


def parse_y_vels(text: str) -> list[float]:
    """The original's y_vels parsing: split on commas and spaces, each token read as a double.

    A token that does not start with a number reads as 0 (as istream extraction leaves it).
    """
    values = []
    for token in re.split(r"[, ]+", text):
        m = _LEADING_FLOAT.match(token)
        values.append(float(m.group(1)) if m else 0.0)
    return values


@dataclass(frozen=True, slots=True)
class Window:
    """The sampling window of one cycle."""

    vx_min: float
    vx_max: float
    w_min: float
    w_max: float
    dvx: float
    dw: float


def sampling_window(
    p: TrajectoryParams,
    sim_period: float,
    x: float,
    y: float,
    vx: float,
    w: float,
    goal: tuple[float, float] | None,
) -> Window:
    """Return the window around the odometry velocity (over h with ``dwa``, else sim_time)."""
    max_vx = p.max_vel_x
    if goal is not None:
        max_vx = min(max_vx, math.hypot(goal[0] - x, goal[1] - y) / p.sim_time)
    horizon = sim_period if p.dwa else p.sim_time
    vx_max = max(min(max_vx, vx + p.acc_lim_x * horizon), p.min_vel_x)
    vx_min = max(p.min_vel_x, vx - p.acc_lim_x * horizon)
    w_max = min(p.max_vel_theta, w + p.acc_lim_theta * horizon)
    w_min = max(p.min_vel_theta, w - p.acc_lim_theta * horizon)
    dvx = _step(vx_max - vx_min, p.vx_samples)
    dw = _step(w_max - w_min, p.vtheta_samples)
    return Window(vx_min, vx_max, w_min, w_max, dvx, dw)


def _step(span: float, samples: int) -> float:
    """``span / (samples - 1)`` as the original's double division does it.

    With one sample (the ``.cfg`` allows it) the step is +-inf, or NaN for an empty span; the
    original then keeps the window's lowest value alone, and its in-place test
    ``|w| > dvtheta`` is never true (unless the window is inverted and the step -inf).
    """
    if samples > 1:
        return span / (samples - 1)
    return math.copysign(math.inf, span) if span != 0.0 else math.nan


@kernel
def _np_max(a: float, b: float) -> float:
    # np.maximum: NaN wins
    return a if (a >= b or a != a) else b


@kernel
def _np_min(a: float, b: float) -> float:
    return a if (a <= b or a != a) else b


@kernel
def _candidates_kernel(
    vx_min: float, dvx: float, nvx: int, w_min: float, dw: float, nw: int, escaping: bool,
    holonomic: bool, y_vels: F64, min_in_place: float, escape_vel: float,
) -> tuple[F64, F64, NDArray[np.int8]]:  # fmt: skip
    ws = np.empty(nw)
    v = w_min
    for j in range(nw):
        if j > 0:
            v += dw  # the original's repeated "+= step"
        ws[j] = v
    nfwd = 0 if escaping else nvx * nw + (2 if holonomic else 0)
    nlat = y_vels.shape[0] if holonomic else 0
    n = nfwd + nw + nlat + 1
    samples = np.zeros((n, 3))
    raw_w = np.zeros(n)
    group = np.empty(n, dtype=np.int8)
    r = 0
    if not escaping:
        vx = vx_min
        for i in range(nvx):
            if i > 0:
                vx += dvx
            for j in range(nw):
                samples[r, 0] = vx
                if j > 0:
                    samples[r, 2] = ws[j - 1]
                    raw_w[r] = ws[j - 1]
                group[r] = GROUP_FORWARD
                r += 1
        if holonomic:
            for vy in (0.1, -0.1):
                samples[r, 0] = 0.1
                samples[r, 1] = vy
                group[r] = GROUP_HOLONOMIC
                r += 1
    for j in range(nw):
        w = ws[j]
        samples[r, 2] = _np_max(w, min_in_place) if w > 0 else _np_min(w, -1.0 * min_in_place)
        raw_w[r] = w
        group[r] = GROUP_IN_PLACE
        r += 1
    for j in range(nlat):
        samples[r, 1] = y_vels[j]
        group[r] = GROUP_LATERAL
        r += 1
    samples[r, 0] = escape_vel
    group[r] = GROUP_ESCAPE
    return samples, raw_w, group


def candidates(
    p: TrajectoryParams, win: Window, escaping: bool, y_vels: F64
) -> tuple[F64, F64, NDArray[np.int8]]:
    """Return (samples (C, 3) as simulated, the unlimited w of each, group of each), in order.

    The in-place samples are simulated at ``w' = sign(w) max(|w|, min_in_place)`` (w = 0 gives
    ``-min_in_place``); their rules look at the unlimited ``w``. The list ends with the escape
    sample. ``y_vels``: :func:`parse_y_vels` as a float64 array.
    """
    return _candidates_kernel(
        float(win.vx_min), float(win.dvx), int(p.vx_samples), float(win.w_min), float(win.dw),
        int(p.vtheta_samples), bool(escaping), bool(p.holonomic_robot),
        np.ascontiguousarray(y_vels, dtype=np.float64), float(p.min_in_place_vel_theta),
        float(p.escape_vel),
    )  # fmt: skip
