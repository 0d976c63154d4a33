"""Inputs prepared once, planned many times: how a sweep replays one recording for many
configurations (product.md section 7).

::

    from dwatune.replay import ReplayOptions, open_for_replay, prepare_inputs, run_config
    from dwatune.planners.base import load_planner
    from dwatune.profiles import resolve_profile

    options = ReplayOptions()
    recording = open_for_replay(["run.bag"], options)           # read and decoded once
    base = resolve_profile(load_planner("dwa").Params, ["profiles/ridgeback_dwa.yaml"])
    with prepare_inputs(recording, base, options) as prepared:  # frames + costmaps, once
        for values in ({"DWAPlannerROS.sim_time": 1.2}, {"DWAPlannerROS.vx_samples": 6}):
            result = run_config(prepared, "dwa", base.with_values(values))
            result.summary["no_valid_share"]

:func:`prepare_inputs` turns the recording into its frames (read a window at a time, as a
replay reads them) and builds each tick's costmap with the profile's costmap parameters. Each
:func:`run_config` then plans them with a fresh planner of the given configuration, and returns
what a fresh :func:`~dwatune.replay.run_replay` of that configuration returns: every column of
``ticks.parquet`` but the timings byte for byte (``costmap_ms`` is the time the costmap took
when it was prepared). A configuration whose :meth:`~dwatune.profiles.Profile.costmap_key`
differs from the prepared one's shares the frames but builds its own costmaps from their scans,
and so does a planner that may reset the costmap (``resets_costmap``, eband's setPlan retry: a
reset changes the costmaps after it); one of another controller frequency (other ticks) is a
fresh replay. All still give the same results as a fresh replay.

A shared run's ``obstacles`` (``obstacles.npz``) are those of every prepared costmap, gathered
once; a run stopped part-way keeps them all.

A recording whose inputs fail part-way (a damaged part, a transform that stops) is prepared up
to the failing tick and keeps the error (:attr:`PreparedInputs.stopped`): each run plans the
ticks before it and then stops with that error, as a fresh replay does.

Memory is bounded: prepared windows are held in memory up to ``memory_mb``, the rest written
to files in a private temporary folder (deleted by :meth:`PreparedInputs.close`, or when the
object is collected). :attr:`PreparedInputs.key` names what was prepared (the recording's
sha256, the costmap parameters, the controller frequency and the options).
"""

from __future__ import annotations

import itertools
import pickle
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from dwatune.costmap import CostmapParams, RecordedCostmaps
from dwatune.engine import (
    BuiltCostmaps,
    CostmapSequence,
    CostmapSource,
    Engine,
    RecordingFrames,
    TickResult,
)
from dwatune.engine.core import TickSink
from dwatune.errors import DwatuneError
from dwatune.planners.base import Planner, build_planner, load_planner
from dwatune.profiles import Profile
from dwatune.recording import Recording
from dwatune.replay.collect import ReplayResult, gather
from dwatune.replay.mosaic import ObstacleMosaic
from dwatune.replay.run import ReplayOptions, recording_frames, scan_costmaps
from dwatune.types import Costmap, Frame

# One prepared tick: its frame, its costmap, and the seconds the costmap took.
_Tick = tuple[Frame, Costmap, float]


@dataclass(frozen=True, slots=True)
class InputsKey:
    """What prepared inputs were made from; equal keys, equal inputs."""

    recording: str
    """sha256 over the recording's files (:attr:`Recording.files`)."""
    costmap: CostmapParams
    controller_frequency: float
    options: ReplayOptions


@dataclass(slots=True)
class PreparedInputs:
    """A recording's frames and costmaps, made once for any number of configurations."""

    recording: Recording
    profile: Profile[Any]
    """The profile the costmaps were made with."""
    options: ReplayOptions
    key: InputsKey
    obstacles: ObstacleMosaic = field(default_factory=ObstacleMosaic)
    """The obstacles the prepared costmaps held (``obstacles.npz``)."""
    stopped: DwatuneError | None = None
    """Why preparing ended before the span's end (the ticks before it are prepared), or None."""
    _memory: list[list[_Tick]] = field(default_factory=list, repr=False)
    _spilled: list[Path] = field(default_factory=list, repr=False)
    _folder: tempfile.TemporaryDirectory[str] | None = field(default=None, repr=False)

    def windows(self) -> Iterator[list[_Tick]]:
        """The prepared ticks, a window at a time, in time order (spilled ones read back)."""
        yield from self._memory
        for path in self._spilled:
            with path.open("rb") as fh:
                window: list[_Tick] = pickle.load(fh)
            yield window

    def frames(self) -> Iterator[Frame]:
        """The prepared frames, in time order; raises :attr:`stopped` after the last."""
        for frame, _, _ in self.ticks():
            yield frame

    def ticks(self) -> Iterator[_Tick]:
        """The prepared ticks (frame, costmap, seconds), in time order; raises :attr:`stopped`
        after the last."""
        for window in self.windows():
            yield from window
        if self.stopped is not None:
            raise self.stopped

    def shares(self, profile: Profile[Any]) -> bool:
        """Whether ``profile`` sees these costmaps: the same ticks, and recorded costmaps or
        the same costmap parameters."""
        return profile.controller_frequency == self.profile.controller_frequency and (
            self.options.costmap == "recorded" or profile.costmap_key() == self.key.costmap
        )

    def close(self) -> None:
        """Drop what was prepared (and its spilled files)."""
        self._memory.clear()
        self._spilled.clear()
        if self._folder is not None:
            self._folder.cleanup()
            self._folder = None

    def __enter__(self) -> PreparedInputs:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def prepare_inputs(
    recording: Recording,
    profile: Profile[Any],
    options: ReplayOptions | None = None,
    memory_mb: float = 512.0,
) -> PreparedInputs:
    """Make the frames and costmaps of ``recording`` for ``profile``'s costmap parameters and
    controller frequency, as a replay with ``options`` would see them (module docstring).

    A :class:`DwatuneError` part-way keeps the ticks prepared before it (module docstring).

    Raises:
        RecordingError: A needed input is missing, the span is empty, or the first tick fails.
    """
    opts = options or ReplayOptions()
    key = InputsKey(recording.files.key, profile.costmap_key(), profile.controller_frequency, opts)
    prepared = PreparedInputs(recording, profile, opts, key)
    costmaps, frames = _sources(recording, profile, opts)
    budget = memory_mb * 1e6
    held = 0.0
    first = True
    count = 0
    windows = frames.windows()
    while prepared.stopped is None:
        ticks: list[_Tick] = []
        try:
            window = next(windows, None)
            if window is None:
                break
            for frame in window:
                if first:
                    costmaps.warm_up(frame)
                    first = False
                costmap, seconds = costmaps.at(frame)
                prepared.obstacles.add_costmap(costmap)
                ticks.append((frame, costmap, seconds))
                count += 1
        except DwatuneError as err:
            if not count:
                raise
            prepared.stopped = err
        size = _nbytes(ticks)
        if held + size <= budget:
            prepared._memory.append(ticks)
            held += size
            continue
        if prepared._folder is None:
            prepared._folder = tempfile.TemporaryDirectory(prefix="dwatune-inputs-")
        path = Path(prepared._folder.name) / f"window_{len(prepared._spilled):05d}.pickle"
        with path.open("wb") as fh:
            pickle.dump(ticks, fh, protocol=pickle.HIGHEST_PROTOCOL)
        prepared._spilled.append(path)
    return prepared


def run_config(
    prepared: PreparedInputs,
    planner: str | type[Planner],
    profile: Profile[Any],
    keep_rollouts: bool = False,
    sinks: Sequence[TickSink] = (),
    progress: Callable[[TickResult], None] | None = None,
    argv: Sequence[str] | None = None,
    warm_up: bool = True,
) -> ReplayResult:
    """Plan the prepared inputs with a fresh ``planner`` configured by ``profile``; the same
    result as a fresh replay of that configuration (module docstring). ``warm_up`` False skips
    the throwaway planner that loads the kernels before the first tick (for a process that has
    run this planner already: only the timings would differ).

    Raises:
        PlannerError: The planner is unknown or cannot be built from ``profile``.
    """
    cls = load_planner(planner) if isinstance(planner, str) else planner
    name = planner if isinstance(planner, str) else cls.name
    rec, opts = prepared.recording, prepared.options
    costmaps: CostmapSource
    frames: Iterable[Frame]
    obstacles = None
    if profile.controller_frequency != prepared.profile.controller_frequency:
        # Other ticks: nothing prepared fits.
        costmaps, frames = _sources(rec, profile, opts)
    elif prepared.shares(profile) and not getattr(cls, "resets_costmap", False):
        # One pass over the prepared ticks feeds both (spilled windows are read once).
        for_frames, for_costmaps = itertools.tee(prepared.ticks())
        costmaps = CostmapSequence((f.time_ns, c, s) for f, c, s in for_costmaps)
        frames = (f for f, _, _ in for_frames)
        obstacles = prepared.obstacles
    else:
        costmaps, frames = _sources(rec, profile, opts)[0], prepared.frames()
    if warm_up:
        engine = Engine.build(cls, profile, costmaps, rec.start_ns, keep_rollouts)
    else:
        config = profile.config()
        built = build_planner(cls, config, keep_rollouts)
        engine = Engine(built, costmaps, profile, rec.start_ns)
    ticks = engine.run_ticks(frames)
    return gather(ticks, rec, name, profile, opts, sinks, progress, argv, obstacles)


def _sources(
    rec: Recording, profile: Profile[Any], opts: ReplayOptions
) -> tuple[CostmapSource, RecordingFrames]:
    """The costmap source and the frames a replay of ``profile`` with ``opts`` has."""
    if opts.costmap == "recorded":
        recorded = RecordedCostmaps(rec)
        return BuiltCostmaps(recorded), recording_frames(rec, profile, opts, recorded)
    return scan_costmaps(profile, rec.odom_frame), recording_frames(rec, profile, opts)


def _nbytes(ticks: list[_Tick]) -> float:
    """Roughly what ``ticks`` hold: their distinct costmaps, scans' beams and plans."""
    seen: set[int] = set()
    total = 0
    for frame, costmap, _ in ticks:
        arrays: list[np.ndarray[Any, Any]] = [costmap.data, *(s.ranges for s in frame.scans)]
        if frame.plan is not None:
            arrays.append(frame.plan.poses)
        for a in arrays:
            if id(a) not in seen:
                seen.add(id(a))
                total += a.nbytes
    return float(total)


__all__ = ["InputsKey", "PreparedInputs", "prepare_inputs", "run_config"]
