"""Scan beams and plan poses read a window of ticks at a time, for a replay whose memory must
not grow with the recording (the recording opened with ``scan_beams=False`` and
``plan_poses=False`` holds only their times and geometry)."""

from __future__ import annotations

import dataclasses

from dwatune.errors import RecordingError
from dwatune.recording.load import ReadOptions, Recording, _read, _sorted
from dwatune.recording.source import open_source
from dwatune.recording.streams import F64, PathBuilder, PoseListStream, ScanBuilder, ScanStream
from dwatune.recording.timed import Timed


class ScanWindows:
    """The scans and plans of a recording opened with ``scan_beams=False`` and
    ``plan_poses=False``, read with their beams and poses a window at a time (a context
    manager: it keeps the recording open)."""

    def __init__(self, rec: Recording, options: ReadOptions) -> None:
        self._rec = rec
        self._fast = options.fast_decode
        self._src = open_source(list(rec.paths), distro=options.distro)
        self._plans: dict[int, F64] = {}

    def __enter__(self) -> ScanWindows:
        return self

    def __exit__(self, *exc: object) -> None:
        self._src.__exit__(*exc)

    def plan(self, needed: range) -> Timed[PoseListStream] | None:
        """The recording's plan (``rec.plan``, opened with ``plan_poses=False``) with the poses
        of messages ``needed`` (indices in time order) read in; those of the last call are kept,
        so consecutive windows read only the plans that are new to them.

        Raises:
            RecordingError: A plan does not decode, or the file is damaged part-way.
        """
        whole = self._rec.plan
        if whole is None:
            return None
        have = {i: self._plans[i] for i in needed if i in self._plans}
        missing = [i for i in needed if i not in have]
        if missing:
            w = whole.stream
            receive = w.receive[missing]
            builder = PathBuilder(w.topic)
            _read(self._src, {w.topic: builder}, {}, self._fast,
                  (int(receive.min()), int(receive.max())))  # fmt: skip
            read = builder.build()
            times = self._rec.clock.times(w.topic, read.receive, read.stamp)
            found: dict[tuple[int, int], list[F64]] = {}
            for t, r, got in zip(times.tolist(), read.receive.tolist(), read.poses, strict=True):
                found.setdefault((t, r), []).append(got)
            for i in missing:
                # Each message is known by its time and receive time; equal ones keep their order.
                at = found.get((int(whole.t[i]), int(w.receive[i])))
                if not at:
                    msg = f"{self._rec.name}: plan message {i} on {w.topic} could not be read again"
                    raise RecordingError(msg)
                have[i] = at.pop(0)
        self._plans = have
        every = list(whole.stream.poses)
        for i, p in have.items():
            every[i] = p
        return Timed(dataclasses.replace(whole.stream, poses=tuple(every)), whole.t)

    def read(self, window_ns: tuple[int, int]) -> tuple[Timed[ScanStream], ...]:
        """The recording's scans (as in ``rec.scans``, same order and clock) received from
        ``window_ns[0]`` to ``window_ns[1]`` (both included), beams and all.

        Raises:
            RecordingError: A scan does not decode, or the file is damaged part-way.
        """
        topics = [s.stream.topic for s in self._rec.scans]
        builders = {t: ScanBuilder(t) for t in topics}
        _read(self._src, builders, {}, self._fast, window_ns)
        clock = self._rec.clock
        scans = []
        for whole, topic in zip(self._rec.scans, topics, strict=True):
            # The frame is the one of the topic's first message in the whole recording.
            s = dataclasses.replace(builders[topic].build(), frame_id=whole.stream.frame_id)
            scans.append(_sorted(s, clock.times(topic, s.receive, s.stamp)))
        return tuple(scans)
