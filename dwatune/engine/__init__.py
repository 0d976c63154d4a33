"""The tick engine that replay (and later sweep and simulate) drive.

A tick is a :class:`~dwatune.types.Frame` (the robot's pose, velocity, scans and plan at one
controller tick), its costmap from a :class:`CostmapSource`, the planner's decision and the
result row. :class:`Engine` joins them: ``engine.step(frame)`` plans one tick and returns its
:class:`TickResult`; ``engine.run_ticks(frames, sinks)`` steps through any iterable of frames
(a recording's :class:`RecordingFrames`, or a simulator's own), handing each result to the
sinks. Costmaps come built from scans or recorded (:class:`BuiltCostmaps`) or made before
(:class:`CostmapSequence`); :mod:`dwatune.replay.prepared` uses the latter to plan one
recording's inputs with many configurations.
"""

from dwatune.engine.core import Engine, TickResult, TickSink
from dwatune.engine.costmaps import BuiltCostmaps, CostmapSequence, CostmapSource
from dwatune.engine.frames import RecordingFrames
from dwatune.engine.rows import REASONS, REJECTIONS, tick_row

__all__ = [
    "REASONS",
    "REJECTIONS",
    "BuiltCostmaps",
    "CostmapSequence",
    "CostmapSource",
    "Engine",
    "RecordingFrames",
    "TickResult",
    "TickSink",
    "tick_row",
]
