"""Whether the odometry's twist agrees with its own poses, and the velocity the poses imply.

nav_msgs/Odometry carries its twist in the child frame (the robot base). Some drivers publish it
in the odom frame instead, or publish a twist that has nothing to do with the motion; the
planners then sample around a wrong velocity. The poses tell what the robot really did: their
difference over a short span, turned into the robot frame, is the velocity they imply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune.recording.streams import F64, I64

SPAN_S = 0.1
"""Poses are differenced over at least this span, so that a fast odometry's quantised poses do
not turn into velocity noise."""
AXES = ("vx", "vy", "omega")
UNITS = ("m/s", "m/s", "rad/s")
TOLERANCE = (0.1, 0.1, 0.2)
"""How far (per axis) the twist may stray from the poses' velocity on most messages before it is
called implausible: above a controller's tracking error and a pose's jitter."""
PERCENTILE = 90.0
CHECKED = 500
"""At most this many messages, spread over the recording, are compared: bounded work and memory
however long the recording."""


def pose_velocity(
    t_ns: I64, pose: F64, span_s: float = SPAN_S, at: NDArray[np.intp] | None = None
) -> F64:
    """The velocity ``[vx, vy, omega]`` in the robot frame that poses ``pose`` (N, 3) at times
    ``t_ns`` (sorted) imply at messages ``at`` (default all; (len(at), 3)): each message's
    difference with the latest one at least ``span_s`` earlier (the first ones: with the first
    one that far later), turned by the mean yaw of the two; NaN where no message is that far."""
    n = t_ns.shape[0]
    index = np.arange(n) if at is None else at
    out = np.full((index.shape[0], 3), np.nan)
    if n < 2:
        return out
    span = round(span_s * 1e9)
    t = t_ns[index]
    other = np.searchsorted(t_ns, t - span, side="right") - 1
    later = np.searchsorted(t_ns, t + span, side="left")
    other = np.where(other >= 0, other, np.where(later < n, later, -1))
    ok = other >= 0
    rows, j = np.flatnonzero(ok), other[ok]
    i = index[rows]
    dt = (t_ns[i] - t_ns[j]) / 1e9
    dyaw = np.angle(np.exp(1j * (pose[i, 2] - pose[j, 2])))
    mid = pose[j, 2] + dyaw / 2.0
    dx, dy = pose[i, 0] - pose[j, 0], pose[i, 1] - pose[j, 1]
    c, s = np.cos(mid), np.sin(mid)
    out[rows, 0] = (c * dx + s * dy) / dt
    out[rows, 1] = (-s * dx + c * dy) / dt
    out[rows, 2] = dyaw / dt
    return out


@dataclass(frozen=True, slots=True)
class Disagreement:
    """One axis on which the odometry's twist and its poses disagree."""

    axis: str
    unit: str
    error: float
    """The 90th percentile over the messages of |twist - the poses' velocity|."""
    poses: float
    """The 90th percentile of |the poses' velocity| on that axis."""
    odom_frame: bool
    """Whether the twist agrees with the poses when read as given in the odom frame."""

    def describe(self, topic: str) -> str:
        """One line naming the axis and the size, and what to do."""
        why = (
            "it agrees with them read in the odom frame, not the child frame"
            if self.odom_frame
            else "the twist is implausible"
        )
        return (
            f"odometry {topic}: twist {self.axis} disagrees with the velocity from its poses by "
            f"{self.error:.3f} {self.unit} (90th percentile; the poses show "
            f"{self.poses:.3f} {self.unit}): {why}; replay with --velocity-from poses"
        )


def percentile(values: F64, q: float = PERCENTILE) -> float:
    """``np.percentile(values, q)`` of finite ``values`` (its linear method, the same float),
    without the np.unique inside numpy's, which imports numpy.ma."""
    n: int = values.shape[0]
    virtual = (n - 1) * (q / 100)
    lo = math.floor(virtual)
    hi = min(lo + 1, n - 1)
    part = np.partition(values, sorted({lo, hi}))
    a, b = float(part[lo]), float(part[hi])
    t = virtual - lo
    # numpy's lerp: from the nearer end, so that t = 1 gives b exactly
    return b - (b - a) * (1 - t) if t >= 0.5 else a + (b - a) * t


def check_twist(t_ns: I64, pose: F64, twist: F64) -> list[Disagreement]:
    """The axes on which ``twist`` (N, 3) disagrees with the velocity of ``pose`` (N, 3):
    |difference| above the axis's tolerance and above half the poses' own speed on most
    (90 %) messages (at most :data:`CHECKED` of them, spread evenly). Empty when fewer than 10
    messages can be compared."""
    n = t_ns.shape[0]
    if not n:
        return []
    at = np.linspace(0, n - 1, min(n, CHECKED)).astype(np.intp)
    # sorted, so repeats are neighbours (np.unique imports numpy.ma, a tenth of info's start)
    at = at[np.concatenate(([True], at[1:] != at[:-1]))]
    derived = pose_velocity(t_ns, pose, at=at)
    both = np.isfinite(derived).all(axis=1) & np.isfinite(twist[at]).all(axis=1)
    if np.count_nonzero(both) < 10:
        return []
    d, tw, yaw = derived[both], twist[at][both], pose[at][both, 2]
    c, s = np.cos(yaw), np.sin(yaw)
    # the twist read as if it were in the odom frame, turned into the robot frame
    turned = np.column_stack([c * tw[:, 0] + s * tw[:, 1], -s * tw[:, 0] + c * tw[:, 1], tw[:, 2]])
    out = []
    for k, axis in enumerate(AXES):
        error = percentile(np.abs(tw[:, k] - d[:, k]))
        scale = percentile(np.abs(d[:, k]))
        if error > TOLERANCE[k] and error > 0.5 * scale:
            again = percentile(np.abs(turned[:, k] - d[:, k]))
            out.append(Disagreement(axis, UNITS[k], error, scale, again <= TOLERANCE[k]))
    return out
