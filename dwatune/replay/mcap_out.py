"""``replay.mcap``: the planner's decisions as ROS 2 messages, to show in Foxglove.

Topics, stamped on the recording's clock, so they line up with the original recording:
``/dwatune/cmd_vel`` (TwistStamped); ``/dwatune/local_plan`` (Path: the chosen rollout);
``/dwatune/samples`` (MarkerArray: kept rollouts as one line list coloured by total cost, the
rejected ones as a grey line list in their own namespace); ``/dwatune/costmap`` (OccupancyGrid,
each time the costmap changed); ``/tf`` (odom -> base).

The samples and the local plan are serialised directly (:mod:`dwatune.replay._cdr`): hundreds
of rollouts a tick as rosbags objects would cost ten times the planning.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from numpy.typing import NDArray

from dwatune.costmap.recorded import cost_to_occupancy
from dwatune.recording.writer import RecordingWriter
from dwatune.replay import _cdr
from dwatune.replay.run import TickResult
from dwatune.types import Costmap, SampleStatus

CMD, LOCAL_PLAN, SAMPLES, COSTMAP, TF = (
    "/dwatune/cmd_vel",
    "/dwatune/local_plan",
    "/dwatune/samples",
    "/dwatune/costmap",
    "/tf",
)


# Points kept per drawn rollout: enough to see its curve, few enough for hundreds per tick.
ROLLOUT_POINTS = 8
# Colour of the rejected rollouts (RGBA).
REJECTED_RGBA = (0.6, 0.6, 0.6, 0.35)
_KEPT = int(SampleStatus.KEPT)
_VIRIDIS = colormaps["viridis"]


# Points of a drawn rollout's line list: each of its ROLLOUT_POINTS - 1 segments twice.
_WIDTH = 2 * (ROLLOUT_POINTS - 1)


def _thinned(n: int) -> NDArray[np.intp]:
    """Which poses of an ``n``-pose rollout are drawn: at most ROLLOUT_POINTS, evenly spread,
    both ends kept."""
    if n <= ROLLOUT_POINTS:
        return np.arange(n, dtype=np.intp)
    return np.unique(np.linspace(0, n - 1, ROLLOUT_POINTS).round().astype(np.intp))


@lru_cache(maxsize=16)
def _segment_table(size: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """For every rollout length ``n < size``: row ``n`` of the first array holds the pose
    indices of the line list's points (the drawn poses as consecutive pairs, then padding), the
    second how many points that is (none below 2 poses)."""
    table = np.zeros((size, _WIDTH), dtype=np.intp)
    counts = np.zeros(size, dtype=np.intp)
    for n in range(2, size):
        keep = _thinned(n)
        pairs = np.stack([keep[:-1], keep[1:]], axis=1).reshape(-1)
        table[n, : pairs.size] = pairs
        counts[n] = pairs.size
    table.flags.writeable = False
    counts.flags.writeable = False
    return table, counts


def _line_points(
    flat: NDArray[np.float64],
    starts: NDArray[np.intp],
    lengths: NDArray[np.intp],
    chosen: NDArray[np.intp],
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The line list of rollouts ``chosen`` (in that order), rollout ``i`` being
    ``flat[starts[i] : starts[i] + lengths[i]]``: its points (M, 3) with z = 0, and how many
    points each chosen rollout gave."""
    n = lengths[chosen]
    if not n.size:
        return np.zeros((0, 3)), n
    # Table sizes are powers of two, so that a few tables serve every tick.
    table, per = _segment_table(max(64, 1 << int(n.max()).bit_length()))
    counts = per[n]
    index = (starts[chosen, None] + table[n])[np.arange(_WIDTH) < counts[:, None]]
    points = flat.take(index, axis=0)
    points[:, 2] = 0.0
    return points, counts


def samples_message(
    t_ns: int,
    frame_id: str,
    status: NDArray[np.int8],
    total: NDArray[np.float64],
    rollouts: Sequence[NDArray[np.float64]],
) -> bytes:
    """The CDR bytes of the samples' visualization_msgs/MarkerArray, stamped ``t_ns`` in
    ``frame_id``: a DELETEALL (ns "clear"), then one line list (ns "kept", id 1) of the kept
    rollouts, each coloured by its total cost on viridis over the kept totals' range, and one
    (ns "rejected", id 1) of the others in grey. Each rollout is drawn through at most
    ROLLOUT_POINTS of its poses; rollouts of fewer than 2 poses are not drawn."""
    kept = status == _KEPT
    costs = total[kept]
    lo, hi = (float(costs.min()), float(costs.max())) if costs.size else (0.0, 1.0)
    lengths = np.fromiter(map(len, rollouts), dtype=np.intp, count=len(rollouts))
    flat = np.concatenate(rollouts) if rollouts else np.zeros((0, 3))
    starts = np.cumsum(lengths) - lengths
    buf = _cdr.CdrBuffer()
    buf.u32(3)
    none = np.zeros((0, 3)), np.zeros((0, 4), dtype=np.float32)
    _cdr.line_list_marker(buf, t_ns, frame_id, "clear", 0, _cdr.DELETEALL, *none)
    chosen = np.flatnonzero(kept)
    points, counts = _line_points(flat, starts, lengths, chosen)
    value = (total[chosen] - lo) / (hi - lo) if hi > lo else np.zeros(chosen.size)
    rgba = np.asarray(_VIRIDIS(value), dtype=np.float32).reshape(-1, 4)
    colours = np.repeat(rgba, counts, axis=0)
    _cdr.line_list_marker(buf, t_ns, frame_id, "kept", 1, _cdr.ADD, points, colours)
    points, _ = _line_points(flat, starts, lengths, np.flatnonzero(~kept))
    colours = np.empty((points.shape[0], 4), dtype=np.float32)
    colours[:] = REJECTED_RGBA
    _cdr.line_list_marker(buf, t_ns, frame_id, "rejected", 1, _cdr.ADD, points, colours)
    return buf.data()


class McapSink:
    """Writes each replayed tick into ``path`` (which must not exist); use as a context manager."""

    def __init__(self, path: Path, odom_frame: str, base_frame: str) -> None:
        self.writer = RecordingWriter(path, "mcap")
        self.odom_frame = odom_frame
        self.base_frame = base_frame
        self._last_costmap: Costmap | None = None

    def __enter__(self) -> McapSink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Finish the file. Closing twice is harmless."""
        self.writer.close()

    def add(self, tick: TickResult) -> None:
        """Write one tick's messages."""
        w, t = self.writer, tick.frame.time_ns
        d = tick.decision
        w.twist_stamped(CMD, t, stamp_ns=t, frame_id=self.base_frame, twist=d.command)
        w.tf(TF, t, [(t, self.odom_frame, self.base_frame, tick.frame.pose)])
        samples = d.samples
        rollout = None if samples is None else samples.chosen_rollout
        poses = rollout if rollout is not None and rollout.shape[0] else np.zeros((0, 3))
        self._local_plan(t, poses)
        if tick.input.costmap is not self._last_costmap:
            self._costmap(t, tick.input.costmap)
            self._last_costmap = tick.input.costmap
        if samples is not None and samples.rollouts is not None:
            self._markers(t, samples.status, samples.total, samples.rollouts)

    def _markers(
        self,
        t: int,
        status: NDArray[np.int8],
        total: NDArray[np.float64],
        rollouts: Sequence[NDArray[np.float64]],
    ) -> None:
        msgtype, msgdef = _cdr.MARKER_ARRAY
        data = samples_message(t, self.odom_frame, status, total, rollouts)
        self.writer.raw(SAMPLES, msgtype, t, data, msgdef=msgdef)

    def _local_plan(self, t: int, poses: NDArray[np.float64]) -> None:
        msgtype, msgdef = _cdr.PATH
        data = _cdr.path_message(t, self.odom_frame, np.asarray(poses, dtype=np.float64))
        self.writer.raw(LOCAL_PLAN, msgtype, t, data, msgdef=msgdef)

    def _costmap(self, t: int, costmap: Costmap) -> None:
        self.writer.occupancy_grid(
            COSTMAP,
            t,
            stamp_ns=t,
            frame_id=costmap.frame_id,
            resolution=costmap.resolution,
            origin=(costmap.origin_x, costmap.origin_y, 0.0),
            data=cost_to_occupancy(costmap.data),
        )
