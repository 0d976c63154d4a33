"""Value types that cross module boundaries: frozen, slotted, holding checked numpy arrays.

All poses, points and paths are in the odometry frame of the recording unless a field says
otherwise; poses are ``[x, y, yaw]`` and twists ``[vx, vy, omega]`` (the twist in the robot frame).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum, StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]


def _vector(name: str, value: F64, size: int = 3) -> None:
    if value.shape != (size,) or value.dtype != np.float64:
        msg = f"{name} must be float64 of shape ({size},), got {value.dtype} {value.shape}"
        raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class Scan:
    """One laser scan moved into the odom frame.

    ``origin`` is the sensor's pose in odom at the scan's stamp, ``ranges`` the raw beams.
    """

    topic: str
    frame_id: str
    time_ns: int
    origin: F64
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: F32

    def __post_init__(self) -> None:
        _vector("origin", self.origin)
        if self.ranges.ndim != 1:
            msg = f"ranges must be 1-D, got {self.ranges.shape}"
            raise ValueError(msg)

    @property
    def points(self) -> F64:
        """The returns (finite ranges within ``[range_min, range_max]``) in odom, (M, 2).

        Computed on each call: the costmap works from the ranges, so a replay never needs it.
        """
        r = self.ranges
        valid = np.isfinite(r) & (r >= self.range_min) & (r <= self.range_max)
        angles = self.angles[valid]
        hit = r[valid].astype(np.float64)
        lx, ly = hit * np.cos(angles), hit * np.sin(angles)
        x, y, yaw = (float(v) for v in self.origin)
        c, s = math.cos(yaw), math.sin(yaw)
        return np.column_stack([x + c * lx - s * ly, y + s * lx + c * ly]).reshape(-1, 2)

    @property
    def angles(self) -> F64:
        """The beam angles in the sensor frame."""
        return self.angle_min + self.angle_increment * np.arange(self.ranges.shape[0], dtype=float)


@dataclass(frozen=True, slots=True)
class Path2D:
    """A plan in the odom frame: ``poses`` (K, 3); ``source_frame`` is the frame it came in,
    ``time_ns`` when it was received (it tells one plan message from the next)."""

    poses: F64
    source_frame: str
    time_ns: int

    def __post_init__(self) -> None:
        if self.poses.ndim != 2 or self.poses.shape[1] != 3 or self.poses.dtype != np.float64:
            msg = f"poses must be float64 (K, 3), got {self.poses.dtype} {self.poses.shape}"
            raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class Frame:
    """What a local planner sees at one controller tick.

    ``pose`` and ``velocity`` come from the latest odometry at or before ``time_ns``; ``scans``
    has the latest scan of each scanner; ``cmd`` is the recorded command nearest in time within
    one tick (None when there is none so close); ``odom_ns`` is when that odometry was received
    (None when not known), so ``time_ns - odom_ns`` is its age.
    """

    index: int
    time_ns: int
    pose: F64
    velocity: F64
    scans: tuple[Scan, ...]
    plan: Path2D | None
    goal: F64 | None
    cmd: F64 | None
    odom_ns: int | None = None

    def __post_init__(self) -> None:
        _vector("pose", self.pose)
        _vector("velocity", self.velocity)
        if self.goal is not None:
            _vector("goal", self.goal)
        if self.cmd is not None:
            _vector("cmd", self.cmd)


class Cost(IntEnum):
    """costmap_2d's special cell values; everything in 1..252 is inflation cost."""

    FREE = 0
    INSCRIBED = 253
    LETHAL = 254
    UNKNOWN = 255


@dataclass(frozen=True, slots=True)
class Costmap:
    """A local costmap: ``data`` is uint8 of shape (size_y, size_x), indexed ``[my, mx]``.

    Row 0 lies at ``origin_y``; cell ``(mx, my)`` covers ``[origin_x + mx * resolution,
    origin_x + (mx + 1) * resolution)`` in x, and likewise in y.
    """

    data: NDArray[np.uint8]
    resolution: float
    origin_x: float
    origin_y: float
    frame_id: str = "odom"

    def __post_init__(self) -> None:
        if self.data.ndim != 2 or self.data.dtype != np.uint8:
            shape = self.data.shape
            msg = f"costmap data must be uint8 (size_y, size_x), got {self.data.dtype} {shape}"
            raise ValueError(msg)
        if not (self.resolution > 0.0 and np.isfinite(self.resolution)):
            msg = f"costmap resolution must be positive, got {self.resolution}"
            raise ValueError(msg)

    @property
    def size_x(self) -> int:
        """Cells along x."""
        return int(self.data.shape[1])

    @property
    def size_y(self) -> int:
        """Cells along y."""
        return int(self.data.shape[0])

    def world_to_cell(self, x: float, y: float) -> tuple[int, int] | None:
        """Return ``(mx, my)`` of the cell holding ``(x, y)``, or None off the map (costmap_2d)."""
        if x < self.origin_x or y < self.origin_y:
            return None
        mx = int((x - self.origin_x) / self.resolution)
        my = int((y - self.origin_y) / self.resolution)
        if mx >= self.size_x or my >= self.size_y:
            return None
        return mx, my

    def cell_to_world(self, mx: int, my: int) -> tuple[float, float]:
        """Return the centre of cell ``(mx, my)``."""
        return (
            self.origin_x + (mx + 0.5) * self.resolution,
            self.origin_y + (my + 0.5) * self.resolution,
        )


@dataclass(frozen=True, slots=True)
class PlannerInput:
    """Everything one planning cycle reads, all in the costmap's frame.

    ``plan`` is the global plan (K, 3) ``[x, y, yaw]`` as the planner's ROS wrapper receives it,
    before any transform or pruning; None when there is no plan. ``plan_id`` names the global
    plan it came from: a planner treats a new id as a new plan (move_base's setPlan, called only
    when the global planner publishes), since one plan moved into the odom frame with a moving
    map -> odom changes from tick to tick; with None, a plan of other contents is a new plan.
    ``reset_costmap``, when given, clears the costmap as ``Costmap2DROS::resetLayers`` does and
    returns the cleared one (eband's setPlan calls it before its one retry); None: no reset.
    """

    costmap: Costmap
    pose: F64
    velocity: F64
    plan: F64 | None
    time_ns: int = 0
    plan_id: int | None = None
    reset_costmap: Callable[[], Costmap] | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        _vector("pose", self.pose)
        _vector("velocity", self.velocity)
        if self.plan is not None and (
            self.plan.ndim != 2 or self.plan.shape[1] != 3 or self.plan.dtype != np.float64
        ):
            msg = f"plan must be float64 (K, 3), got {self.plan.dtype} {self.plan.shape}"
            raise ValueError(msg)


class SampleStatus(IntEnum):
    """What became of one sampled velocity."""

    KEPT = 0
    """Rolled out, legal, scored (cost >= 0)."""
    TOO_SLOW = 1
    """Removed by a minimum-speed limit before any rollout."""
    TOO_FAST = 2
    """Removed by a maximum-speed limit before any rollout."""
    NO_MOTION = 3
    """Removed because it does not move (zero steps, or inside a dead band)."""
    COLLISION = 4
    """A footprint touched a lethal cell, or a pose left the map."""
    OFF_MAP = 5
    """A rollout point fell off the map (critics that tell this apart from a collision)."""
    NO_PATH = 6
    """A rollout point had no path or goal distance (obstacle or unreachable cell)."""
    OSCILLATION = 7
    """Forbidden by the oscillation flags."""
    RULE = 8
    """Legal, but refused by a planner rule (e.g. an in-place turn that does not bring the
    heading closer to the goal)."""
    SKIPPED = 9
    """Not rolled out, or not to its end: the least cost its rollout could have could not beat
    the chosen sample's, so it could not change the decision (legality unknown)."""


STATUS_NAMES = tuple(s.name.lower() for s in SampleStatus)
"""The built-in rejection reasons (and "kept"): each SampleStatus's lower-case name, by value."""


class DecisionStatus(StrEnum):
    """The outcome of one planning cycle."""

    OK = "ok"
    NO_VALID_TRAJECTORY = "no_valid_trajectory"
    GOAL_REACHED = "goal_reached"
    NO_PLAN = "no_plan"


@dataclass(frozen=True, slots=True)
class SampleSet:
    """Every velocity a sampling planner tried in one cycle, in the order it tried them.

    ``terms`` holds each cost term's raw value (N, C) before its scale; ``total`` is the cost the
    planner compared (NaN where the sample was never scored). ``group`` names the candidate
    block a sample belongs to (``group_names[group[i]]``). ``chosen`` is -1 when none was.
    ``rollouts`` holds every rolled-out trajectory (T_i, 3) when asked for, else None.

    ``reason`` says which limit or critic ended each sample: ``reason_names[reason[i]]``, where
    the names begin with :data:`STATUS_NAMES` (a built-in reason's index is its status) and go
    on with a planner's own reasons (a plugin critic's name, whose samples have status RULE).
    None means the statuses say it all.
    """

    vx: F64
    vy: F64
    omega: F64
    status: NDArray[np.int8]
    terms: F64
    term_names: tuple[str, ...]
    term_scales: F64
    total: F64
    group: NDArray[np.int8]
    group_names: tuple[str, ...]
    chosen: int
    chosen_rollout: F64 | None
    rollouts: tuple[F64, ...] | None = None
    reason: NDArray[np.int8] | None = None
    reason_names: tuple[str, ...] = STATUS_NAMES

    def __post_init__(self) -> None:
        n = self.vx.shape[0]
        for name in ("vx", "vy", "omega", "total"):
            arr = getattr(self, name)
            if arr.shape != (n,) or arr.dtype != np.float64:
                msg = f"SampleSet.{name} must be float64 ({n},), got {arr.dtype} {arr.shape}"
                raise ValueError(msg)
        for name in ("status", "group"):
            arr = getattr(self, name)
            if arr.shape != (n,) or arr.dtype != np.int8:
                msg = f"SampleSet.{name} must be int8 ({n},), got {arr.dtype} {arr.shape}"
                raise ValueError(msg)
        c = len(self.term_names)
        if self.terms.shape != (n, c) or self.term_scales.shape != (c,):
            msg = f"SampleSet terms must be ({n}, {c}) with {c} scales, got {self.terms.shape}"
            raise ValueError(msg)
        if not -1 <= self.chosen < n:
            msg = f"SampleSet.chosen {self.chosen} outside [-1, {n})"
            raise ValueError(msg)
        if self.rollouts is not None and len(self.rollouts) != n:
            msg = f"SampleSet.rollouts must hold {n} trajectories, got {len(self.rollouts)}"
            raise ValueError(msg)
        if self.reason_names[: len(STATUS_NAMES)] != STATUS_NAMES:
            msg = f"SampleSet.reason_names must begin with {STATUS_NAMES}"
            raise ValueError(msg)
        r = self.reason
        if r is not None and (
            r.shape != (n,)
            or r.dtype != np.int8
            or (n and not 0 <= int(r.min()) <= int(r.max()) < len(self.reason_names))
        ):
            msg = f"SampleSet.reason must be int8 ({n},) indices of reason_names"
            raise ValueError(msg)

    def __len__(self) -> int:
        return int(self.vx.shape[0])

    def count(self, status: SampleStatus) -> int:
        """Return how many samples ended with ``status``."""
        return int(np.count_nonzero(self.status == status))

    def reasons(self) -> NDArray[np.int8]:
        """Return each sample's index into ``reason_names`` (its status where not told)."""
        return self.status if self.reason is None else self.reason

    def rejection_counts(self) -> dict[str, int]:
        """Return how many samples each reason rejected, by reason name (all listed, not kept)."""
        counts = np.bincount(self.reasons().astype(np.intp), minlength=len(self.reason_names))
        names = self.reason_names
        return {names[i]: int(counts[i]) for i in range(len(names)) if i != SampleStatus.KEPT}


@dataclass(frozen=True, slots=True)
class Decision:
    """A planner's answer to one cycle.

    ``command`` is ``[vx, vy, omega]`` in the robot frame (zero unless ``status`` is OK);
    ``mode`` names the branch that decided (``"sampling"``, ``"stop"``, ``"rotate_to_goal"``,
    ``"escape"``, ``"band"``, ...); ``cost`` is the chosen trajectory's total (NaN if none);
    ``timings`` are seconds per phase; ``extras`` holds planner-specific arrays (the band's
    bubbles as ``(K, 3)`` ``[x, y, r]`` under ``"bubbles"``).
    """

    command: F64
    status: DecisionStatus
    mode: str
    cost: float = float("nan")
    samples: SampleSet | None = None
    timings: dict[str, float] = field(default_factory=dict)
    extras: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _vector("command", self.command)
