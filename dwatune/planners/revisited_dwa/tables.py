"""Heading tables: the part of every rollout that many samples share, computed once a tick.

generateTrajectory's heading ``th`` follows ``w = ramp(w_s, w, acc_theta, dt)``, ``th += w dt``
from the start pose's heading and the odometry's ``w``: it depends only on the sample's ``w_s``
and its step count ``n`` (``dt = sim_time / n``), not on ``vx_s`` or ``vy_s``. The 3-D loop has
a few dozen ``w_s`` values and step counts against thousands of samples, so each (w_s, n) pair's
headings, their cos and sin, cos and sin of ``pi/2 + th`` (the lateral axis) and the poses that
update the path and goal distances are tabled once; each sample's poses then take only its
``vx``/``vy`` ramps and the position sums. The values are those of
:func:`~dwatune.planners.trajectory.rollout._tp_poses_kernel` bit for bit (the same expressions
in the same order: a table entry is the value that kernel computes for that pose).

Pairs are told apart by the bits of ``w_s`` (so ``-0.0`` and ``0.0`` stay apart) and by ``n``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.trajectory.rollout import _ramp_kernel, _tp_steps_kernel
from dwatune.planners.trajectory.scene import RolloutConfig
from dwatune.types import F64

I64 = NDArray[np.int64]


class HeadingTables(NamedTuple):
    """One tick's tables: sample ``i`` (moving) uses pair ``pair[i]`` (-1: not moving) with
    ``steps[i]`` poses; pair ``p``'s rows are ``offset[p] .. offset[p + 1]``, one per pose:
    ``th``, ``trig`` (cos th, sin th), ``lateral`` (cos, sin of pi/2 + th), ``update`` (the pose
    sets the path and goal distances); ``scored[p]`` is the last such pose, or -1."""

    pair: I64
    steps: I64
    offset: I64
    th: F64
    trig: F64
    lateral: F64
    update: NDArray[np.bool_]
    scored: I64


@kernel
def _pairs_kernel(
    samples: F64, moving: NDArray[np.bool_], cfg: RolloutConfig
) -> tuple[I64, I64, F64, I64]:
    """(pair per sample, steps per sample, each pair's w_s, each pair's n) in first-use order."""
    nsamp = samples.shape[0]
    pair = np.full(nsamp, -1, dtype=np.int64)
    steps = np.zeros(nsamp, dtype=np.int64)
    size = 64
    while size < 2 * nsamp:
        size *= 2
    # open addressing on (bits of w_s, n); slot holds pair id + 1
    slots = np.zeros(size, dtype=np.int64)
    keys_w = np.empty(nsamp, dtype=np.int64)
    keys_n = np.empty(nsamp, dtype=np.int64)
    pair_w = np.empty(nsamp, dtype=np.float64)
    count = 0
    bits = samples[:, 2].copy().view(np.int64)
    mask = size - 1
    for i in range(nsamp):
        if not moving[i]:
            continue
        n = _tp_steps_kernel(samples[i, 0], samples[i, 1], samples[i, 2], cfg)
        steps[i] = n
        b = bits[i]
        h = (((b & 0xFFFFFFFF) ^ ((b >> 32) & 0xFFFFFFFF)) * 31 + n) & mask
        while True:
            s = slots[h]
            if s == 0:
                slots[h] = count + 1
                keys_w[count] = b
                keys_n[count] = n
                pair_w[count] = samples[i, 2]
                pair[i] = count
                count += 1
                break
            if keys_w[s - 1] == b and keys_n[s - 1] == n:
                pair[i] = s - 1
                break
            h = (h + 1) & mask
    return pair, steps, pair_w[:count].copy(), keys_n[:count].copy()


@kernel
def _fill_tables_kernel(
    th0: float, w0: float, pair_w: F64, pair_n: I64, cfg: RolloutConfig
) -> tuple[I64, F64, F64, F64, NDArray[np.bool_], I64]:
    """Each pair's rows, as ``_tp_poses_kernel`` computes them from heading ``th0`` at ``w0``."""
    npair = pair_w.shape[0]
    offset = np.zeros(npair + 1, dtype=np.int64)
    for p in range(npair):
        offset[p + 1] = offset[p] + pair_n[p]
    total = offset[npair]
    th_t = np.empty(total)
    trig = np.empty((total, 2))
    lateral = np.empty((total, 2))
    update = np.empty(total, dtype=np.bool_)
    scored = np.full(npair, -1, dtype=np.int64)
    hst = cfg.heading_scoring_timestep
    heading_scoring = cfg.heading_scoring
    for p in range(npair):
        n = pair_n[p]
        w_s = pair_w[p]
        dt = cfg.sim_time / n
        t = 0.0
        th = th0
        w = w0
        for k in range(n):
            r = offset[p] + k
            th_t[r] = th
            trig[r, 0] = math.cos(th)
            trig[r, 1] = math.sin(th)
            lateral[r, 0] = math.cos(math.pi / 2 + th)
            lateral[r, 1] = math.sin(math.pi / 2 + th)
            up = not heading_scoring or (t >= hst and t < hst + dt)
            update[r] = up
            if up:
                scored[p] = k
            w = _ramp_kernel(w_s, w, cfg.acc_theta, dt)
            th = th + w * dt
            t += dt
    return offset, th_t, trig, lateral, update, scored


def heading_tables(samples: F64, moving: NDArray[np.bool_], cfg: RolloutConfig,
                   start: F64, vel: F64) -> HeadingTables:  # fmt: skip
    """The tick's tables for ``samples`` (N, 3) (``moving`` False: no rollout, no pair) from
    ``start`` (x, y, th) at the odometry ``vel`` (vx, vy, w)."""
    smp = np.ascontiguousarray(samples, dtype=np.float64)
    mov = np.ascontiguousarray(moving, dtype=np.bool_)
    if smp.ndim != 2 or smp.shape[1] != 3 or mov.shape != (smp.shape[0],):
        msg = f"samples must be (N, 3) with N moving flags, got {smp.shape} {mov.shape}"
        raise ValueError(msg)
    pair, steps, pair_w, pair_n = _pairs_kernel(smp, mov, cfg)
    offset, th, trig, lateral, update, scored = _fill_tables_kernel(
        float(start[2]), float(vel[2]), pair_w, pair_n, cfg
    )
    return HeadingTables(pair, steps, offset, th, trig, lateral, update, scored)
