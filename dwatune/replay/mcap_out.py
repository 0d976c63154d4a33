"""``replay.mcap``: the planner's decisions as ROS 2 messages, to show in Foxglove.

Topics, stamped on the recording's clock, so they line up with the original recording:
``/dwatune/cmd_vel`` (TwistStamped); ``/dwatune/local_plan`` (Path: the chosen rollout);
``/dwatune/samples`` (MarkerArray: kept rollouts as one line list coloured by total cost, the
rejected ones as a grey line list in their own namespace); ``/dwatune/costmap`` (OccupancyGrid,
each time the costmap changed); ``/tf`` (odom -> base).
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from numpy.typing import NDArray

from dwatune.costmap.recorded import cost_to_occupancy
from dwatune.recording.writer import RecordingWriter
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


def _thin(traj: NDArray[np.float64]) -> NDArray[np.float64]:
    """``traj`` with at most ROLLOUT_POINTS poses, evenly spread, both ends kept."""
    n = traj.shape[0]
    if n <= ROLLOUT_POINTS:
        return traj
    keep = np.unique(np.linspace(0, n - 1, ROLLOUT_POINTS).round().astype(np.intp))
    return np.asarray(traj[keep], dtype=np.float64)


class McapSink:
    """Writes each replayed tick into ``path`` (which must not exist); use as a context manager."""

    def __init__(self, path: Path, odom_frame: str, base_frame: str) -> None:
        self.writer = RecordingWriter(path, "mcap")
        self.odom_frame = odom_frame
        self.base_frame = base_frame
        self._last_costmap: Costmap | None = None
        self._cmap = colormaps["viridis"]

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
        w.path(LOCAL_PLAN, t, stamp_ns=t, frame_id=self.odom_frame, poses=poses)
        if tick.input.costmap is not self._last_costmap:
            self._costmap(t, tick.input.costmap)
            self._last_costmap = tick.input.costmap
        if samples is not None and samples.rollouts is not None:
            self._markers(t, samples.status, samples.total, samples.rollouts)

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

    def _markers(
        self, t: int, status: NDArray[np.int8], total: NDArray[np.float64], rollouts: Any
    ) -> None:
        w = self.writer
        kept = status == SampleStatus.KEPT
        costs = total[kept]
        lo, hi = (float(costs.min()), float(costs.max())) if costs.size else (0.0, 1.0)
        markers = [self._marker(t, "clear", 0, [], [], action=3)]
        for ns, mask in (("kept", kept), ("rejected", ~kept)):
            points: list[Any] = []
            colours: list[Any] = []
            for i in np.flatnonzero(mask):
                traj = _thin(rollouts[i])
                if traj.shape[0] < 2:
                    continue
                if ns == "kept":
                    rgba = self._cmap((total[i] - lo) / (hi - lo) if hi > lo else 0.0)
                else:
                    rgba = (0.6, 0.6, 0.6, 0.35)
                r, g, b, a = (float(v) for v in rgba)
                colour = w.new("std_msgs/msg/ColorRGBA", r=r, g=g, b=b, a=a)
                for p, q in itertools.pairwise(traj):
                    points += [self._point(p), self._point(q)]
                    colours += [colour, colour]
            markers.append(self._marker(t, ns, 1, points, colours))
        w.message(SAMPLES, t, "visualization_msgs/msg/MarkerArray", markers=markers)

    def _point(self, pose: NDArray[np.float64]) -> Any:
        return self.writer.new("geometry_msgs/msg/Point", x=float(pose[0]), y=float(pose[1]), z=0.0)

    def _marker(
        self, t: int, ns: str, ident: int, points: list[Any], colours: list[Any], action: int = 0
    ) -> Any:
        w = self.writer
        sec, nsec = divmod(t, 1_000_000_000)
        header = w.new(
            "std_msgs/msg/Header",
            stamp=w.new("builtin_interfaces/msg/Time", sec=sec, nanosec=nsec),
            frame_id=self.odom_frame,
        )
        zero = w.new("builtin_interfaces/msg/Duration", sec=0, nanosec=0)
        pose = w.new(
            "geometry_msgs/msg/Pose",
            position=w.new("geometry_msgs/msg/Point", x=0.0, y=0.0, z=0.0),
            orientation=w.new("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=0.0, w=1.0),
        )
        return w.new(
            "visualization_msgs/msg/Marker",
            header=header,
            ns=ns,
            id=ident,
            type=5,  # LINE_LIST
            action=action,
            pose=pose,
            scale=w.new("geometry_msgs/msg/Vector3", x=0.01, y=0.0, z=0.0),
            color=w.new("std_msgs/msg/ColorRGBA", r=1.0, g=1.0, b=1.0, a=1.0),
            lifetime=zero,
            frame_locked=False,
            points=points,
            colors=colours,
            texture_resource="",
            texture=w.new(
                "sensor_msgs/msg/CompressedImage",
                header=header,
                format="",
                data=np.zeros(0, dtype=np.uint8),
            ),
            uv_coordinates=[],
            text="",
            mesh_resource="",
            mesh_file=w.new(
                "visualization_msgs/msg/MeshFile", filename="", data=np.zeros(0, dtype=np.uint8)
            ),
            mesh_use_embedded_materials=False,
        )
