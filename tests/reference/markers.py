"""The replay.mcap samples and local plan as rosbags message objects, serialised by rosbags.

This is how ``dwatune.replay.mcap_out`` built them before it wrote the CDR bytes itself: one
rosbags object per point and colour. The tests compare its bytes with the direct ones, and
:class:`ReferenceSink` writes a whole replay.mcap this way.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from rosbags.typesys import Stores, get_typestore

from dwatune.replay.mcap_out import LOCAL_PLAN, SAMPLES, McapSink
from dwatune.types import SampleStatus

ROLLOUT_POINTS = 8
STORE = get_typestore(Stores.ROS2_HUMBLE)
New = Callable[..., Any]


def new(typename: str, **fields: Any) -> Any:
    """A message object of the reference typestore."""
    return STORE.types[typename](**fields)


def thin(traj: np.ndarray) -> np.ndarray:
    """``traj`` with at most ROLLOUT_POINTS poses, evenly spread, both ends kept."""
    n = traj.shape[0]
    if n <= ROLLOUT_POINTS:
        return traj
    keep = np.unique(np.linspace(0, n - 1, ROLLOUT_POINTS).round().astype(np.intp))
    return np.asarray(traj[keep], dtype=np.float64)


def marker(
    mk: New, t: int, frame: str, ns: str, ident: int, points: list, colours: list, action: int = 0
) -> Any:
    """One LINE_LIST visualization_msgs/Marker, every other field at its fixed value."""
    sec, nsec = divmod(t, 1_000_000_000)
    header = mk(
        "std_msgs/msg/Header",
        stamp=mk("builtin_interfaces/msg/Time", sec=sec, nanosec=nsec),
        frame_id=frame,
    )
    zero = mk("builtin_interfaces/msg/Duration", sec=0, nanosec=0)
    pose = mk(
        "geometry_msgs/msg/Pose",
        position=mk("geometry_msgs/msg/Point", x=0.0, y=0.0, z=0.0),
        orientation=mk("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=0.0, w=1.0),
    )
    return mk(
        "visualization_msgs/msg/Marker",
        header=header,
        ns=ns,
        id=ident,
        type=5,
        action=action,
        pose=pose,
        scale=mk("geometry_msgs/msg/Vector3", x=0.01, y=0.0, z=0.0),
        color=mk("std_msgs/msg/ColorRGBA", r=1.0, g=1.0, b=1.0, a=1.0),
        lifetime=zero,
        frame_locked=False,
        points=points,
        colors=colours,
        texture_resource="",
        texture=mk(
            "sensor_msgs/msg/CompressedImage",
            header=header,
            format="",
            data=np.zeros(0, dtype=np.uint8),
        ),
        uv_coordinates=[],
        text="",
        mesh_resource="",
        mesh_file=mk(
            "visualization_msgs/msg/MeshFile", filename="", data=np.zeros(0, dtype=np.uint8)
        ),
        mesh_use_embedded_materials=False,
    )


def markers(
    mk: New, t: int, frame: str, status: np.ndarray, total: np.ndarray, rollouts: Sequence
) -> list:
    """The samples' markers: clear all, the kept rollouts by cost, the rejected ones in grey."""
    cmap = colormaps["viridis"]
    kept = status == SampleStatus.KEPT
    costs = total[kept]
    lo, hi = (float(costs.min()), float(costs.max())) if costs.size else (0.0, 1.0)
    out = [marker(mk, t, frame, "clear", 0, [], [], action=3)]
    for ns, mask in (("kept", kept), ("rejected", ~kept)):
        points: list = []
        colours: list = []
        for i in np.flatnonzero(mask):
            traj = thin(rollouts[i])
            if traj.shape[0] < 2:
                continue
            if ns == "kept":
                rgba = cmap((total[i] - lo) / (hi - lo) if hi > lo else 0.0)
            else:
                rgba = (0.6, 0.6, 0.6, 0.35)
            r, g, b, a = (float(v) for v in rgba)
            colour = mk("std_msgs/msg/ColorRGBA", r=r, g=g, b=b, a=a)
            for p, q in itertools.pairwise(traj):
                for pose in (p, q):
                    x, y = float(pose[0]), float(pose[1])
                    points.append(mk("geometry_msgs/msg/Point", x=x, y=y, z=0.0))
                colours += [colour, colour]
        out.append(marker(mk, t, frame, ns, 1, points, colours))
    return out


def samples_cdr(
    t: int, frame: str, status: np.ndarray, total: np.ndarray, rollouts: Sequence
) -> bytes:
    """The MarkerArray's bytes as rosbags serialises them."""
    msg = new(
        "visualization_msgs/msg/MarkerArray",
        markers=markers(new, t, frame, status, total, rollouts),
    )
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__, little_endian=True))


class ReferenceSink(McapSink):
    """McapSink writing the samples and local plan through rosbags objects, as it used to."""

    def _local_plan(self, t: int, poses: np.ndarray) -> None:
        self.writer.path(LOCAL_PLAN, t, stamp_ns=t, frame_id=self.odom_frame, poses=poses)

    def _markers(self, t: int, status: Any, total: Any, rollouts: Any) -> None:
        w = self.writer
        found = markers(w.new, t, self.odom_frame, status, total, rollouts)
        w.message(SAMPLES, t, "visualization_msgs/msg/MarkerArray", markers=found)


def path_cdr(t: int, frame: str, poses: np.ndarray) -> bytes:
    """A nav_msgs/Path of planar poses as rosbags serialises it (quaternions about z)."""
    sec, nsec = divmod(t, 1_000_000_000)
    stamp = new("builtin_interfaces/msg/Time", sec=sec, nanosec=nsec)
    header = new("std_msgs/msg/Header", stamp=stamp, frame_id=frame)
    stamped = []
    for x, y, yaw in poses.tolist():
        point = new("geometry_msgs/msg/Point", x=x, y=y, z=0.0)
        turn = new(
            "geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
        )
        pose = new("geometry_msgs/msg/Pose", position=point, orientation=turn)
        stamped.append(new("geometry_msgs/msg/PoseStamped", header=header, pose=pose))
    msg = new("nav_msgs/msg/Path", header=header, poses=stamped)
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__, little_endian=True))
