"""base_local_planner's SimpleTrajectoryGenerator as DWAPlanner drives it (planners.md section 3).

The original keeps positions, velocities, limits and samples in ``Eigen::Vector3f``: every stored
component is float32, while each expression is evaluated in double (C++ promotes a float meeting a
double). This module does the same: inputs are rounded to float32 where the original stores them,
and every arithmetic step promotes to float64 before rounding its result back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dwatune._jit import kernel
from dwatune.errors import PlannerError
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.shared.velocity import velocity_samples
from dwatune.types import F64, SampleStatus

F32 = NDArray[np.float32]
I64 = NDArray[np.int64]

EPS = 1e-4
"""The speed filter's margin (``eps`` in generateTrajectory)."""


def quaternion_yaw(yaw: float) -> float:
    """Return ``yaw`` after a round trip through a quaternion, as odometry and tf2 hand it over.

    The original passes the odometry's angular velocity as the yaw of a quaternion and reads it
    back with ``tf2::getYaw``, so ``|w| > pi`` wraps (planners.md section 1).
    """
    s, c = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    return math.atan2(2.0 * (c * s), c * c - s * s)


def as_f32(values: ArrayLike) -> F32:
    """Return ``values`` rounded to float32, as an ``Eigen::Vector3f`` stores them."""
    return np.asarray(values, dtype=np.float64).astype(np.float32)


def sample_counts(params: DWAParams) -> tuple[int, int, int]:
    """Return (vx, vy, vth) sample counts; the original raises values <= 0 to 1."""
    return (max(1, params.vx_samples), max(1, params.vy_samples), max(1, params.vth_samples))


def acc_limits(params: DWAParams) -> F32:
    """Return ``LocalPlannerLimits::getAccLimits()``: (acc_lim_x, acc_lim_y, acc_lim_theta) f32."""
    return as_f32([params.acc_lim_x, params.acc_lim_y, params.acc_lim_theta])


def velocity_window(
    params: DWAParams, pos: F32, vel: F32, goal: F32, sim_period: float
) -> tuple[F32, F32]:
    """Return the window's (min, max) per axis (x, y, theta) as float32, as initialise() does.

    use_dwa: the limits intersected with what the accelerations reach in ``sim_period``.
    Otherwise: over sim_time, with the x and y maxima first limited to ``dist / sim_time``
    (no overshoot of ``goal``) but never below the minima. Theta spans
    ``[-max_vel_theta, max_vel_theta]``. ``min > max`` is possible (the step is then negative).
    """
    acc = acc_limits(params)
    max_x, max_y = params.max_vel_x, params.max_vel_y
    if params.use_dwa:
        horizon = sim_period
    else:
        horizon = params.sim_time
        # goal - pos is a float32 difference in the original
        dx, dy = float(goal[0] - pos[0]), float(goal[1] - pos[1])
        # sim_time 0: C++ divides to inf or NaN, and std::min then keeps the maximum
        reach = math.hypot(dx, dy) / params.sim_time if params.sim_time > 0.0 else math.inf
        max_x = max(min(max_x, reach), params.min_vel_x)
        max_y = max(min(max_y, reach), params.min_vel_y)
    upper = (max_x, max_y, params.max_vel_theta)
    lower = (params.min_vel_x, params.min_vel_y, -params.max_vel_theta)
    hi = [min(upper[i], float(vel[i]) + float(acc[i]) * horizon) for i in range(3)]
    lo = [max(lower[i], float(vel[i]) - float(acc[i]) * horizon) for i in range(3)]
    return as_f32(lo), as_f32(hi)


def sample_velocities(lo: F32, hi: F32, counts: tuple[int, int, int]) -> F32:
    """Return every (vx, vy, w) sample (N, 3) float32: x outermost, theta innermost."""
    axes = [
        velocity_samples(float(lo[i]), float(hi[i]), counts[i]).astype(np.float32) for i in range(3)
    ]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.reshape(-1) for g in grid], axis=1)


def speed_status(params: DWAParams, samples: F32) -> NDArray[np.int8]:
    """Return KEPT, TOO_SLOW or TOO_FAST per sample (generateTrajectory's two speed checks).

    Too slow needs both |v| and |w| below their minima (each check active when the minimum is
    >= 0); too fast: |v| above max_vel_trans (if >= 0). |v| = hypot(vx, vy), margins 1e-4.
    """
    s = samples.astype(np.float64)
    vmag = np.hypot(s[:, 0], s[:, 1])
    slow_v = (vmag + EPS < params.min_vel_trans) & (params.min_vel_trans >= 0.0)
    slow_w = (np.abs(s[:, 2]) + EPS < params.min_vel_theta) & (params.min_vel_theta >= 0.0)
    fast = (vmag - EPS > params.max_vel_trans) & (params.max_vel_trans >= 0.0)
    status = np.full(len(samples), SampleStatus.KEPT, dtype=np.int8)
    status[fast] = SampleStatus.TOO_FAST
    status[slow_v & slow_w] = SampleStatus.TOO_SLOW
    return status


def check_granularity(params: DWAParams) -> None:
    """Raise PlannerError unless both step granularities are positive."""
    if not (params.sim_granularity > 0.0 and params.angular_sim_granularity > 0.0):
        msg = (
            f"sim_granularity ({params.sim_granularity}) and angular_sim_granularity "
            f"({params.angular_sim_granularity}) must be positive"
        )
        raise PlannerError(msg)


def step_counts(params: DWAParams, samples: F32) -> I64:
    """Return N per sample: ceil(max(|v| T / sim_granularity, |w| T / angular_sim_granularity)).

    DWA discretises by distance, not time; N = 0 (the zero sample) means no trajectory.
    """
    check_granularity(params)
    s = samples.astype(np.float64)
    dist = np.hypot(s[:, 0], s[:, 1]) * params.sim_time
    angle = np.abs(s[:, 2]) * params.sim_time
    steps = np.ceil(
        np.maximum(dist / params.sim_granularity, angle / params.angular_sim_granularity)
    )
    return steps.astype(np.int64)


# In numba, float() of a float32 stays float32: kernels promote with np.float64() instead.


@kernel
def _ramp_kernel(target: float, current: float, acc: float, dt: float) -> float:
    # computeNewVelocities for one axis, rounded to float32 as stored
    if current < target:
        return np.float64(np.float32(min(target, current + acc * dt)))
    return np.float64(np.float32(max(target, current - acc * dt)))


@kernel
def _heading_slot_kernel(keys: I64, key: int) -> int:
    """The slot of ``key`` in the open-addressing table ``keys`` (-1 = free), or a free one."""
    mask = keys.shape[0] - 1
    h = (key ^ (key >> 29)) & 0xFFFFFFFF
    slot = ((h * 40503) >> 8) & mask  # below 2^48: no overflow
    while keys[slot] >= 0 and keys[slot] != key:
        slot = (slot + 1) & mask
    return int(slot)


@kernel
def _rollout_kernel(
    pos: F32,
    vel: F32,
    samples: F32,
    w_bits: NDArray[np.uint32],
    steps: I64,
    sim_time: float,
    acc: F32,
    ramp: bool,
    poses: F64,
    trig: F64,
    lateral: F64,
    offsets: I64,
    commands: F32,
) -> None:
    # The headings (and their sines and cosines) depend only on the sample's w and its step
    # count: samples sharing both copy them from the first one instead of recomputing them.
    # The lateral terms are only computed for samples whose vy may be non-zero.
    half_pi = 0.5 * math.pi
    cap = 16
    while cap < 2 * samples.shape[0]:
        cap *= 2
    keys = np.full(cap, -1, dtype=np.int64)
    sources = np.empty(cap, dtype=np.int64)
    with_lateral = np.zeros(cap, dtype=np.bool_)
    for i in range(samples.shape[0]):
        n = steps[i]
        start = offsets[i]
        sx, sy, sw = np.float64(samples[i, 0]), np.float64(samples[i, 1]), np.float64(samples[i, 2])
        if n <= 0:
            commands[i, 0], commands[i, 1], commands[i, 2] = (
                samples[i, 0],
                samples[i, 1],
                samples[i, 2],
            )
            continue
        dt = sim_time / n
        ax, ay, aw = np.float64(acc[0]), np.float64(acc[1]), np.float64(acc[2])
        if ramp:
            vx = _ramp_kernel(sx, np.float64(vel[0]), ax, dt)
            vy = _ramp_kernel(sy, np.float64(vel[1]), ay, dt)
            vw = _ramp_kernel(sw, np.float64(vel[2]), aw, dt)
        else:
            vx, vy, vw = sx, sy, sw
        # vy stays 0 from a zero sample (ramped from a zero velocity, or constant)
        lateral_needed = not (sy == 0.0 and (not ramp or np.float64(vel[1]) == 0.0))
        commands[i, 0], commands[i, 1], commands[i, 2] = vx, vy, vw
        slot = _heading_slot_kernel(keys, (n << 32) | np.int64(w_bits[i]))
        src = sources[slot] if keys[slot] >= 0 else -1
        if src < 0:
            keys[slot] = (n << 32) | np.int64(w_bits[i])
            sources[slot] = start
            with_lateral[slot] = lateral_needed
        copy_lateral = src >= 0 and with_lateral[slot]
        x, y, th = np.float64(pos[0]), np.float64(pos[1]), np.float64(pos[2])
        lc = ls = 0.0
        for k in range(n):
            if src < 0:
                c, s = math.cos(th), math.sin(th)
                trig[start + k, 0] = c
                trig[start + k, 1] = s
                poses[start + k, 2] = th
            else:
                c, s = trig[src + k, 0], trig[src + k, 1]
                trig[start + k, 0] = c
                trig[start + k, 1] = s
                th = poses[src + k, 2]
                poses[start + k, 2] = th
            if copy_lateral:
                lc, ls = lateral[src + k, 0], lateral[src + k, 1]
            elif lateral_needed:
                # the lateral term uses cos/sin(pi/2 + th) as the original, not -sin/cos(th)
                lc, ls = math.cos(half_pi + th), math.sin(half_pi + th)
                if src < 0:
                    lateral[start + k, 0] = lc
                    lateral[start + k, 1] = ls
            poses[start + k, 0] = x
            poses[start + k, 1] = y
            if ramp:
                vx = _ramp_kernel(sx, vx, ax, dt)
                vy = _ramp_kernel(sy, vy, ay, dt)
                vw = _ramp_kernel(sw, vw, aw, dt)
            # with vy = 0 the lateral term only adds a signed zero, so it is skipped
            if vy != 0.0:
                nx = x + (vx * c + vy * lc) * dt
                ny = y + (vx * s + vy * ls) * dt
            else:
                nx = x + (vx * c) * dt
                ny = y + (vx * s) * dt
            x, y = np.float64(np.float32(nx)), np.float64(np.float32(ny))
            if src < 0:
                th = np.float64(np.float32(th + vw * dt))


@dataclass(frozen=True, slots=True)
class Rollouts:
    """Every trajectory of one cycle, stored flat.

    Sample ``i`` owns ``poses[offsets[i]:offsets[i + 1]]`` (float32 values, t = 0 .. (N-1) dt,
    the end pose never stored); ``trig`` holds each pose's (cos th, sin th), computed once for
    the integration and the critics alike. ``commands[i]`` is what the trajectory commands: the
    sample itself with use_dwa, else the first-step velocity (the sample ramped from the
    current velocity over one dt).
    """

    poses: F64
    trig: F64
    offsets: I64
    commands: F32

    def of(self, i: int) -> F64:
        """Return sample ``i``'s poses (T, 3)."""
        return self.poses[self.offsets[i] : self.offsets[i + 1]]


def rollouts(
    params: DWAParams, pos: F32, vel: F32, samples: F32, steps: I64, mask: NDArray[np.bool_]
) -> Rollouts:
    """Simulate the samples where ``mask`` is set (the others get no poses).

    Explicit Euler at the start-of-step heading; with use_dwa the velocity is the sample
    throughout, else it is ramped toward the sample by the acceleration limits every step, the
    first ramp giving the command and the second the first displacement.
    """
    n = np.where(mask, steps, 0).astype(np.int64)
    offsets = np.zeros(len(samples) + 1, dtype=np.int64)
    np.cumsum(n, out=offsets[1:])
    poses = np.empty((int(offsets[-1]), 3), dtype=np.float64)
    trig = np.empty((int(offsets[-1]), 2), dtype=np.float64)
    lateral = np.empty((int(offsets[-1]), 2), dtype=np.float64)  # only shared rows written
    commands = np.empty((len(samples), 3), dtype=np.float32)
    s32 = np.ascontiguousarray(samples, dtype=np.float32)
    _rollout_kernel(
        pos.astype(np.float32),
        vel.astype(np.float32),
        s32,
        np.ascontiguousarray(s32[:, 2]).view(np.uint32),
        n,
        float(params.sim_time),
        acc_limits(params),
        not params.use_dwa,
        poses,
        trig,
        lateral,
        offsets,
        commands,
    )
    return Rollouts(poses, trig, offsets, commands)
