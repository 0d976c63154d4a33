"""The simulated base: it follows velocity commands within its acceleration limits, integrated
at a fixed step finer than the control period, and reports odometry as a real base does.

The true pose lives in the map frame; odometry integrates the measured velocity from the start
pose in its own ``odom`` frame, so ``map -> odom`` is what a perfect localisation would
publish: ``true_pose * inverse(odom_pose)``, the identity while odometry is exact.

Realism knobs (all off by default), each drawn from the run's numpy Generator:

- ``command_delay``: a command takes effect this many seconds after it is sent;
- ``time_constant``: the velocity approaches the command as a first-order lag, then the
  acceleration limits apply;
- ``odometry_noise``: relative standard deviation of the measured velocity on each axis;
- ``scan_noise`` (the laser's): standard deviation of each range (m).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from dwatune.geometry import FloatArray, compose, inverse

Kinematics = Literal["holonomic", "differential"]


def limit(current: ArrayLike, target: ArrayLike, step: ArrayLike) -> FloatArray:
    """``current`` (vx, vy, wz) moved toward ``target`` by at most ``step`` on each axis."""
    cur, s = np.asarray(current), np.asarray(step)
    return np.asarray(cur + np.clip(np.asarray(target) - cur, -s, s))


def ramp(current: ArrayLike, target: ArrayLike, lin: float, rot: float) -> FloatArray:
    """:func:`limit` by ``lin`` on each linear axis and ``rot`` in yaw."""
    return limit(current, target, np.array([lin, lin, rot]))


def integrate(pose: ArrayLike, twist: ArrayLike, dt: float) -> FloatArray:
    """``pose`` after ``dt`` seconds of the body ``twist``: one step of the composition
    ``pose * (twist dt)``, as the sample base integrates."""
    return compose(pose, np.asarray(twist) * dt)


@dataclass(frozen=True, slots=True)
class BaseSpec:
    """The base: its kinematic model, acceleration limits (x, y, yaw) and the realism knobs."""

    kinematics: Kinematics = "holonomic"
    acceleration: tuple[float, float, float] = (2.5, 2.5, 3.2)
    step_s: float = 0.005
    command_delay: float = 0.0
    time_constant: float = 0.0
    odometry_noise: float = 0.0


class Base:
    """One robot base in a world: true pose, velocity, odometry."""

    def __init__(self, spec: BaseSpec, start: ArrayLike, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng
        self.pose = np.asarray(start, dtype=np.float64).copy()
        self.odom = np.zeros(3)
        self.velocity = np.zeros(3)
        self.measured = np.zeros(3)
        self._start = self.pose.copy()
        self._cmd = np.zeros(3)
        self._queue: deque[tuple[float, FloatArray]] = deque()
        self.time_s = 0.0

    def command(self, twist: ArrayLike) -> None:
        """Send a body twist (vx, vy, wz); a differential base drops vy."""
        cmd = np.asarray(twist, dtype=np.float64).copy()
        if self.spec.kinematics == "differential":
            cmd[1] = 0.0
        self._queue.append((self.time_s + self.spec.command_delay, cmd))

    def step(self) -> None:
        """Advance one integration step."""
        spec, dt = self.spec, self.spec.step_s
        while self._queue and self._queue[0][0] <= self.time_s + 1e-12:
            self._cmd = self._queue.popleft()[1]
        target = self._cmd
        if spec.time_constant > 0.0:
            target = self.velocity + (target - self.velocity) * (
                1.0 - math.exp(-dt / spec.time_constant)
            )
        ax, ay, aw = spec.acceleration
        self.velocity = limit(self.velocity, target, np.array([ax * dt, ay * dt, aw * dt]))
        self.pose = integrate(self.pose, self.velocity, dt)
        measured = self.velocity
        if spec.odometry_noise > 0.0:
            measured = measured * (1.0 + self.rng.normal(0.0, spec.odometry_noise, 3))
        self.measured = measured
        self.odom = integrate(self.odom, measured, dt)
        self.time_s += dt

    @property
    def map_to_odom(self) -> FloatArray:
        """``map -> odom``: the true pose times the inverse of the odometry pose."""
        return compose(self.pose, inverse(self.odom))

    @property
    def odom_in_map_at_start(self) -> FloatArray:
        """The start pose (where the odom frame's origin was put)."""
        return self._start
