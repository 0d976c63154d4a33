"""A planar tf buffer over ``/tf`` and ``/tf_static``: lookups interpolated in time, as tf2 does.

Every frame has one parent. A dynamic edge is interpolated between the two transforms around the
time asked (linear in x, y; shortest arc in yaw); outside the times it knows, it answers with the
nearest transform when that is within ``tolerance_ns`` and raises otherwise, like tf2's lookup
with a transform tolerance. Static edges hold at all times.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import TransformError
from dwatune.geometry import compose, interpolate_pose, inverse
from dwatune.recording.streams import F64, I32, I64, frame_name

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class Edge:
    """Transforms of ``child`` in ``parent`` (the child's pose in the parent), sorted by time."""

    parent: str
    child: str
    static: bool
    times: I64
    poses: F64  # (N, 3)

    def __post_init__(self) -> None:
        n = self.times.shape[0]
        if n == 0 or self.poses.shape != (n, 3):
            msg = f"edge {self.parent}->{self.child} needs N >= 1 times and (N, 3) poses"
            raise ValueError(msg)
        if n > 1 and np.any(np.diff(self.times) < 0):
            msg = f"edge {self.parent}->{self.child} times must be sorted"
            raise ValueError(msg)

    def at_many(self, t_ns: I64, tolerance_ns: int) -> tuple[F64, NDArray[np.bool_]]:
        """:meth:`at` for many times: the transforms (N, 3) and which of them are known."""
        times = self.times
        last = times.shape[0] - 1
        if self.static:
            return np.broadcast_to(self.poses[-1], (t_ns.shape[0], 3)).copy(), np.ones_like(
                t_ns, dtype=bool
            )
        hi = np.clip(np.searchsorted(times, t_ns, side="left"), 0, last)
        lo = np.clip(hi - 1, 0, last)
        span = (times[hi] - times[lo]).astype(np.float64)
        ratio = np.where(span > 0, (t_ns - times[lo]) / np.where(span > 0, span, 1.0), 0.0)
        ratio = np.clip(ratio, 0.0, 1.0)
        poses = interpolate_pose(self.poses[lo], self.poses[hi], ratio)
        ok = (t_ns >= times[0] - tolerance_ns) & (t_ns <= times[last] + tolerance_ns)
        return poses, ok


@dataclass(frozen=True, slots=True)
class TfRows:
    """Transforms of one topic, one row each: row ``i`` is the pose ``poses[i]`` of frame
    ``frames[child[i]]`` in frame ``frames[parent[i]]`` at ``times[i]`` (the replay's clock)."""

    frames: tuple[str, ...]
    times: I64
    parent: I32
    child: I32
    poses: F64  # (N, 3)
    static: bool
    """Whether the rows come from ``/tf_static``."""

    def __post_init__(self) -> None:
        n = self.times.shape[0]
        shapes = (self.times.shape, self.parent.shape, self.child.shape)
        if shapes != ((n,), (n,), (n,)) or self.poses.shape != (n, 3):
            msg = f"times, parent, child and poses must hold {n} rows"
            raise ValueError(msg)
        for codes in (self.parent, self.child):
            if n and not 0 <= int(codes.min()) <= int(codes.max()) < len(self.frames):
                msg = f"frame codes must index the {len(self.frames)} frames"
                raise ValueError(msg)


@dataclass(slots=True)
class _Pair:
    """The rows of one ``parent -> child`` pair over all the blocks of rows."""

    first: tuple[int, int]
    """(block, row) of its first row."""
    count: int = 0
    static: bool = False
    runs: list[tuple[int, int, int]] = field(default_factory=list)
    """(block, start, end): its rows are ``order[block][start:end]``."""


class TfBuffer:
    """The tf tree of a recording; :meth:`lookup` answers "where is frame A in frame B at t"."""

    def __init__(self, edges: Sequence[Edge], *, tolerance_ns: int = 200_000_000) -> None:
        self._edges: dict[str, Edge] = {e.child: e for e in edges}
        self.tolerance_ns = tolerance_ns

    @classmethod
    def from_rows(cls, blocks: Sequence[TfRows], *, tolerance_ns: int = 200_000_000) -> TfBuffer:
        """Build the tree from blocks of transforms, taken as one sequence of rows in order.

        A child published under several parents keeps the parent it has most often (tf2 would
        flip between them; on a tie, the pair seen first), the others are dropped with a
        warning. A transform that is on ``/tf_static`` at least once is static, with its
        latest static value. An edge's rows are sorted by time, stably.
        """
        names: dict[str, int] = {}
        codes = [[names.setdefault(f, len(names)) for f in b.frames] for b in blocks]
        size = max(len(names), 1)
        # A pair's key is parent * size + child: int32 keys halve the sort's memory.
        dtype = np.int32 if size * size <= np.iinfo(np.int32).max else np.int64
        remaps: list[NDArray[np.signedinteger[Any]]] = [np.asarray(c, dtype) for c in codes]
        pairs: dict[int, _Pair] = {}
        orders = []
        for k, (block, remap) in enumerate(zip(blocks, remaps, strict=True)):
            keys = remap[block.parent]
            keys *= size
            keys += remap[block.child]
            order, distinct, starts, ends = _runs(keys)
            del keys
            orders.append(order)
            found = zip(distinct.tolist(), starts.tolist(), ends.tolist(), strict=True)
            for key, start, end in found:
                pair = pairs.setdefault(key, _Pair((k, int(order[start]))))
                pair.count += end - start
                pair.static |= block.static
                pair.runs.append((k, start, end))
        frames = list(names)
        edges: dict[str, Edge] = {}
        # Most rows first; on a tie, the pair whose first row comes first.
        for key, pair in sorted(pairs.items(), key=lambda kv: (-kv[1].count, kv[1].first)):
            par, chi = frames[key // size], frames[key % size]
            if chi in edges:
                kept = edges[chi].parent
                log.warning("tf: frame %s also has parent %s; keeping %s", chi, par, kept)
                continue
            runs = [r for r in pair.runs if blocks[r[0]].static or not pair.static]
            rows = [(blocks[k], orders[k][start:end]) for k, start, end in runs]
            times = _joined([b.times[i] for b, i in rows])
            poses = _joined([b.poses[i] for b, i in rows])
            if not np.all(times[:-1] <= times[1:]):
                by_time = np.argsort(times, kind="stable")
                times, poses = times[by_time], poses[by_time]
            edges[chi] = Edge(par, chi, pair.static, times, poses)
        return cls(list(edges.values()), tolerance_ns=tolerance_ns)

    def with_defaults(self, defaults: Mapping[tuple[str, str], Sequence[float]]) -> TfBuffer:
        """This buffer plus static ``(parent, child) -> (x, y, yaw)`` edges for absent children."""
        edges = dict(self._edges)
        for (par, chi), pose in defaults.items():
            if chi not in edges:
                edges[chi] = Edge(par, chi, True, np.zeros(1, np.int64), np.asarray([pose], float))
        return TfBuffer(list(edges.values()), tolerance_ns=self.tolerance_ns)

    def has_edge(self, parent: str, child: str) -> bool:
        """Whether the tree has ``child`` directly under ``parent``."""
        edge = self._edges.get(child)
        return edge is not None and edge.parent == parent

    @property
    def parents(self) -> dict[str, str]:
        """Each frame's parent."""
        return {c: e.parent for c, e in self._edges.items()}

    @property
    def edges(self) -> tuple[Edge, ...]:
        """Every edge of the tree."""
        return tuple(self._edges.values())

    def _chain(self, frame: str) -> list[str]:
        chain = [frame]
        while (edge := self._edges.get(chain[-1])) is not None and edge.parent not in chain:
            chain.append(edge.parent)
        return chain

    def _walk(
        self, frame: str, ancestor: str, t_ns: I64
    ) -> tuple[F64, NDArray[np.bool_], Edge | None]:
        """Pose of ``frame`` in ``ancestor`` at each time, which times are known, and the
        first edge that is not known at some of them."""
        pose, ok, failed = np.zeros((t_ns.shape[0], 3)), np.ones(t_ns.shape[0], dtype=bool), None
        while frame != ancestor:
            edge = self._edges[frame]
            step, known = edge.at_many(t_ns, self.tolerance_ns)
            if failed is None and not known.all():
                failed = edge
            ok &= known
            pose = compose(step, pose)
            frame = edge.parent
        return pose, ok, failed

    def require_connected(self, target: str, source: str) -> str:
        """The nearest frame above both ``target`` and ``source`` in the tree.

        Raises:
            TransformError: The two frames are not connected.
        """
        target, source = frame_name(target), frame_name(source)
        up_target = self._chain(target)
        common = next((f for f in self._chain(source) if f in up_target), None)
        if common is None:
            known = ", ".join(sorted(set(self._edges) | {e.parent for e in self._edges.values()}))
            msg = (
                f"no transform from {source!r} to {target!r}: the frames are not connected in "
                f"the tf tree (frames: {known or 'none'}); record /tf and /tf_static, or give a "
                "static default for the missing transform (--static-tf PARENT,CHILD,X,Y,YAW)"
            )
            raise TransformError(msg)
        return common

    def lookup_many(self, target: str, source: str, t_ns: I64) -> tuple[F64, NDArray[np.bool_]]:
        """:meth:`lookup` at many times at once: poses (N, 3) and which are known.

        Rows that are not known hold the nearest transforms; :meth:`lookup` at such a time
        raises the error that explains why.

        Raises:
            TransformError: The frames are not connected.
        """
        poses, ok, _ = self._lookup(target, source, t_ns)
        return poses, ok

    def _lookup(
        self, target: str, source: str, t_ns: I64
    ) -> tuple[F64, NDArray[np.bool_], Edge | None]:
        target, source = frame_name(target), frame_name(source)
        if target == source:
            return np.zeros((t_ns.shape[0], 3)), np.ones(t_ns.shape[0], dtype=bool), None
        common = self.require_connected(target, source)
        in_source, ok_source, failed_source = self._walk(source, common, t_ns)
        in_target, ok_target, failed_target = self._walk(target, common, t_ns)
        pose = compose(inverse(in_target), in_source)
        return pose, ok_source & ok_target, failed_source or failed_target

    def lookup(self, target: str, source: str, t_ns: int) -> F64:
        """The pose of frame ``source`` in frame ``target`` at ``t_ns`` (``[x, y, yaw]``).

        ``transform_points(lookup(target, source, t), p)`` moves points from source to target.

        Raises:
            TransformError: The frames are not connected, or a transform between them is not
                known near ``t_ns``.
        """
        poses, ok, failed = self._lookup(target, source, np.array([t_ns], np.int64))
        if not ok[0]:
            assert failed is not None
            lo, hi = failed.times[0] / 1e9, failed.times[-1] / 1e9
            msg = (
                f"no transform from {frame_name(source)!r} to {frame_name(target)!r} at "
                f"t={t_ns / 1e9:.3f} s: {failed.parent!r} -> {failed.child!r} is known only "
                f"from {lo:.3f} to {hi:.3f} s"
            )
            raise TransformError(msg)
        return np.asarray(poses[0], np.float64)


def _runs(
    keys: NDArray[np.signedinteger[Any]],
) -> tuple[I64, NDArray[np.signedinteger[Any]], I64, I64]:
    """The rows of ``keys`` grouped by key: ``order`` (within a key, rows in increasing order),
    and each distinct key with its run ``order[start:end]``."""
    if keys.shape[0] == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, empty
    order = np.argsort(keys, kind="stable")
    ordered = keys[order]
    starts = np.concatenate(
        [np.zeros(1, np.int64), np.flatnonzero(ordered[1:] != ordered[:-1]) + 1]
    )
    ends = np.append(starts[1:], ordered.shape[0])
    return order, ordered[starts], starts, ends


def _joined(parts: list[NDArray[Any]]) -> NDArray[Any]:
    return parts[0] if len(parts) == 1 else np.concatenate(parts)
