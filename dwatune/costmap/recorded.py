"""A recorded local costmap (``nav_msgs/OccupancyGrid``) as the planner's costmap.

costmap_2d publishes its grid through a translation table (``costmap_2d_publisher.cpp``): 0 to 0,
253 to 99, 254 to 100, 255 to -1, and 1..252 to ``1 + (97 * (c - 1)) // 251`` (1..98). Reading
it back inverts the table: 0, 99, 100 and -1 are exact; each of 1..98 stands for a run of two or
three costs and becomes the lowest of its run. Values the publisher never writes read as unknown
(other negatives) or lethal (101..127).

The grid is moved into the odom frame with the transform at its stamp. When the grid is not
axis-aligned with odom (its frame turns relative to odom, or its origin has a yaw), it is resampled
at the same resolution onto the axis-aligned grid that covers it: each cell takes the recorded cell
under its centre, unknown where there is none.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import RecordingError
from dwatune.types import F64, Costmap, Scan

if TYPE_CHECKING:  # at run time only their attributes are read: no import of the readers
    from dwatune.recording.load import Recording
    from dwatune.recording.streams import GridMessage

I64 = NDArray[np.int64]
U8 = NDArray[np.uint8]
FrameLookup = Callable[[str, int], F64]
"""``lookup(frame, t_ns)``: the pose of ``frame`` in odom at ``t_ns``."""

_YAW_TOLERANCE = 1e-9


def _publisher_table() -> NDArray[np.int8]:
    table = np.empty(256, dtype=np.int8)
    table[0], table[253], table[254], table[255] = 0, 99, 100, -1
    costs = np.arange(1, 253)
    table[1:253] = 1 + (97 * (costs - 1)) // 251
    return table


COST_TO_OCCUPANCY = _publisher_table()
"""costmap_2d's ``cost_translation_table_``: ``COST_TO_OCCUPANCY[cost]``."""


def _inverse_table() -> U8:
    table = np.empty(256, dtype=np.uint8)  # indexed by the int8 value viewed as uint8
    table[:] = 255
    table[101:128] = 254
    for cost in range(254, -1, -1):  # downward, so each value keeps its lowest cost
        table[int(COST_TO_OCCUPANCY[cost]) & 0xFF] = cost
    table[0xFF] = 255
    return table


OCCUPANCY_TO_COST = _inverse_table()
"""The inverse, indexed by the occupancy value as an unsigned byte (``-1`` is 255)."""


def cost_to_occupancy(costs: U8) -> NDArray[np.int8]:
    """Translate costs as costmap_2d's publisher does."""
    return COST_TO_OCCUPANCY[np.asarray(costs, dtype=np.uint8)]


def occupancy_to_cost(values: NDArray[np.int8]) -> U8:
    """Translate published occupancy values back to costs (see the module docstring)."""
    return OCCUPANCY_TO_COST[np.asarray(values, dtype=np.int8).view(np.uint8)]


def grid_to_costmap(
    grid: GridMessage, pose_in_odom: F64 | None = None, frame_id: str = "odom"
) -> Costmap:
    """The costmap of ``grid``; ``pose_in_odom`` is the pose of the grid's frame in odom
    (None: the grid is in odom already)."""
    costs = occupancy_to_cost(grid.data)
    ox, oy, oyaw = (float(v) for v in grid.origin)
    if pose_in_odom is not None:
        fx, fy, fyaw = (float(v) for v in pose_in_odom)
        c, s = math.cos(fyaw), math.sin(fyaw)
        ox, oy, oyaw = fx + c * ox - s * oy, fy + s * ox + c * oy, fyaw + oyaw
    oyaw = math.remainder(oyaw, 2.0 * math.pi)
    if abs(oyaw) <= _YAW_TOLERANCE:
        return Costmap(np.ascontiguousarray(costs), grid.resolution, ox, oy, frame_id)
    return _resampled(costs, grid.resolution, ox, oy, oyaw, frame_id)


def _resampled(costs: U8, res: float, ox: float, oy: float, yaw: float, frame_id: str) -> Costmap:
    """``costs`` (cell ``[my, mx]`` at ``(ox, oy)`` turned by ``yaw``) on an axis-aligned grid."""
    h, w = costs.shape
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[0.0, 0.0], [w * res, 0.0], [0.0, h * res], [w * res, h * res]])
    xs = ox + c * corners[:, 0] - s * corners[:, 1]
    ys = oy + s * corners[:, 0] + c * corners[:, 1]
    x0, y0 = float(xs.min()), float(ys.min())
    nx = max(1, math.ceil((float(xs.max()) - x0) / res))
    ny = max(1, math.ceil((float(ys.max()) - y0) / res))
    cx = x0 + (np.arange(nx) + 0.5) * res - ox
    cy = y0 + (np.arange(ny) + 0.5) * res - oy
    u = c * cx[None, :] + s * cy[:, None]
    v = -s * cx[None, :] + c * cy[:, None]
    mx = np.floor(u / res).astype(np.int64)
    my = np.floor(v / res).astype(np.int64)
    inside = (mx >= 0) & (my >= 0) & (mx < w) & (my < h)
    out = np.full((ny, nx), 255, dtype=np.uint8)
    out[inside] = costs[my[inside], mx[inside]]
    return Costmap(out, res, x0, y0, frame_id)


class RecordedCostmaps:
    """The recorded local costmaps of ``rec`` (opened with ``ReadOptions(read_costmap=True)``)
    on the replay's clock: at each time, the latest one, in the odom frame.

    Raises:
        RecordingError: The recording has no local costmap messages, or they were not read.
    """

    def __init__(self, rec: Recording) -> None:
        grids = rec.costmaps
        receive = np.asarray([g.receive for g in grids], dtype=np.int64)
        stamp = np.asarray([g.stamp for g in grids], dtype=np.int64)
        times = rec.clock.times(rec.roles.costmap or "", receive, stamp)
        odom = rec.odom_frame if rec.odom is not None else "odom"

        def lookup(frame: str, t_ns: int) -> F64:
            return rec.tf.lookup(odom, frame, t_ns)

        self._setup(grids, times, odom, lookup, rec.name)

    @classmethod
    def from_grids(
        cls,
        grids: Sequence[GridMessage],
        times: I64,
        *,
        odom_frame: str = "odom",
        lookup: FrameLookup | None = None,
        name: str = "recording",
    ) -> RecordedCostmaps:
        """Costmaps from grid messages and their times on the replay's clock; ``lookup`` gives
        the pose of a grid's frame in odom at its time (needed only for grids in another frame).
        """
        self = cls.__new__(cls)
        self._setup(grids, times, odom_frame, lookup, name)
        return self

    def _setup(
        self,
        grids: Sequence[GridMessage],
        times: I64,
        odom_frame: str,
        lookup: FrameLookup | None,
        name: str,
    ) -> None:
        if len(grids) == 0:
            msg = (
                f"{name}: no local costmap (nav_msgs/OccupancyGrid like local_costmap/costmap) "
                "recorded; build it from the scans, or name its topic with --costmap-topic"
            )
            raise RecordingError(msg)
        order = np.argsort(times, kind="stable")
        self.grids = tuple(grids[i] for i in order)
        self.times: I64 = np.asarray(times, dtype=np.int64)[order]
        self.odom_frame = odom_frame
        self._lookup = lookup
        self._name = name
        self._index = -1
        self._costmap: Costmap | None = None

    @property
    def costmap(self) -> Costmap | None:
        """The costmap last returned (None before the first)."""
        return self._costmap

    def at(self, time_ns: int) -> Costmap:
        """The latest recorded costmap at or before ``time_ns``, in odom.

        Raises:
            RecordingError: No costmap was recorded yet at ``time_ns``.
            TransformError: The grid's frame cannot be moved into odom at its stamp.
        """
        i = int(np.searchsorted(self.times, time_ns, side="right")) - 1
        if i < 0:
            first = (int(self.times[0]) - time_ns) / 1e9
            msg = f"{self._name}: no local costmap recorded yet ({first:.3f} s before the first)"
            raise RecordingError(msg)
        if i != self._index or self._costmap is None:
            grid = self.grids[i]
            pose = None
            if grid.frame_id and grid.frame_id != self.odom_frame:
                if self._lookup is None:
                    msg = (
                        f"{self._name}: a local costmap is in {grid.frame_id!r}, "
                        f"not in {self.odom_frame!r}, and no transform was given"
                    )
                    raise RecordingError(msg)
                pose = self._lookup(grid.frame_id, int(self.times[i]))
            self._costmap = grid_to_costmap(grid, pose, self.odom_frame)
            self._index = i
        return self._costmap

    def reset(self) -> Costmap:
        """``resetLayers`` on the recorded costmap: the last one returned, every cell free; it
        stays the costmap until the next recorded message, the robot's next map update.

        Raises:
            RecordingError: No costmap was returned yet.
        """
        if self._costmap is None:
            msg = f"{self._name}: no local costmap to reset yet"
            raise RecordingError(msg)
        c = self._costmap
        cleared = np.zeros_like(c.data)
        self._costmap = Costmap(cleared, c.resolution, c.origin_x, c.origin_y, c.frame_id)
        return self._costmap

    def update(self, pose: F64, scans: Sequence[Scan], time_ns: int) -> Costmap:
        """:meth:`at` ``time_ns``: the same call as :meth:`LocalCostmap.update`; the pose and the
        scans are not used."""
        del pose, scans
        return self.at(time_ns)
