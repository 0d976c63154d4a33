"""``replay``: a recording through a planner, open loop, tick by tick (product.md section 5).

From Python::

    from dwatune.replay import run_replay
    result = run_replay(["run.bag"], "dwa", profiles=["profiles/ridgeback_dwa.yaml"])
    result.ticks      # pandas DataFrame, one row per tick
    result.summary    # the summary dict also written as summary.json
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from dwatune.replay.collect import ReplayResult, collect, gather
from dwatune.replay.prepared import PreparedInputs, prepare_inputs, run_config
from dwatune.replay.results import read_run
from dwatune.replay.run import (
    Replay,
    ReplayOptions,
    TickResult,
    TickSink,
    open_for_replay,
    prepare_replay,
)


def run_replay(
    paths: Sequence[Path | str],
    planner: str,
    profiles: Sequence[Path | str] = (),
    sets: Sequence[str] = (),
    options: ReplayOptions | None = None,
) -> ReplayResult:
    """Replay ``paths`` through ``planner`` and return the results (nothing is written).

    Raises the DwatuneError that stopped it when no tick could be planned at all.
    """
    replay = prepare_replay(
        [Path(p) for p in paths], planner, [Path(p) for p in profiles], sets, options
    )
    return collect(replay)


__all__ = [
    "PreparedInputs",
    "Replay",
    "ReplayOptions",
    "ReplayResult",
    "TickResult",
    "TickSink",
    "collect",
    "gather",
    "open_for_replay",
    "prepare_inputs",
    "prepare_replay",
    "read_run",
    "run_config",
    "run_replay",
]
