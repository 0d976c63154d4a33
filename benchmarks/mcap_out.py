"""Cost of writing replay.mcap: ``McapSink.add`` per tick, direct CDR against rosbags objects.

Generates ``--seconds`` of the synthetic robot of ``read.py`` (an ellipse in a walled room),
replays it through ``dwa`` keeping every rollout (``--profile`` for a profile file instead of
the defaults), then in this process writes every tick's messages into a fresh replay.mcap,
best of ``--repeat``, with dwatune's ``McapSink`` (the samples and the local plan written as CDR
bytes directly) and with the reference sink of ``tests/reference/markers.py`` (the same
messages built as rosbags objects and serialised by rosbags), and checks that both files hold
the same messages. Also prints where the direct path's time goes. The aim: well under 2 ms a
tick with every rollout. Run::

    /work/venv/bin/python benchmarks/mcap_out.py [--seconds 10] [--repeat 3] [--profile FILE]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from rich.table import Table

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent)]

from read import write  # noqa: E402

from dwatune.cli._common import stdout  # noqa: E402
from dwatune.replay import TickResult, prepare_replay  # noqa: E402
from dwatune.replay.mcap_out import McapSink  # noqa: E402
from dwatune.types import SampleStatus  # noqa: E402
from tests.reference.markers import ReferenceSink  # noqa: E402


def timed(sink_cls: type[McapSink], path: Path, ticks: list[TickResult]) -> float:
    """Seconds to add every tick to a fresh sink at ``path`` and close it."""
    start = time.perf_counter()
    with sink_cls(path, "odom", "base_link") as sink:
        for tick in ticks:
            sink.add(tick)
    return time.perf_counter() - start


def best(sink_cls: type[McapSink], folder: Path, ticks: list[TickResult], repeat: int) -> float:
    """The best of ``repeat`` runs of :func:`timed`, in ms per tick."""
    runs = []
    for k in range(repeat):
        runs.append(timed(sink_cls, folder / f"{sink_cls.__name__}-{k}.mcap", ticks))
    return 1e3 * min(runs) / len(ticks)


def messages(path: Path) -> list[tuple[str, int, bytes]]:
    """Every message of an MCAP file: topic, log time and bytes."""
    with path.open("rb") as fh:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(fh).iter_messages()]


def breakdown(folder: Path, ticks: list[TickResult]) -> dict[str, float]:
    """ms per tick inside the direct sink's steps, each including its share of the MCAP
    writer's own time (chunking, zstd compression, CRC), which is also given on its own."""
    spent: dict[str, float] = {}
    with McapSink(folder / "breakdown.mcap", "odom", "base_link") as sink:
        inner = sink.writer._sink  # the container writer: chunking, zstd, CRC
        assert inner is not None
        steps: list[tuple[Any, str, str]] = [
            (sink, "_markers", "samples (MarkerArray)"),
            (sink, "_local_plan", "local plan (Path)"),
            (sink, "_costmap", "costmap (OccupancyGrid)"),
            (sink.writer, "twist_stamped", "cmd_vel (TwistStamped)"),
            (sink.writer, "tf", "tf (TFMessage)"),
            (inner, "write", "  of which the MCAP writer (all topics)"),
        ]
        for obj, name, label in steps:
            setattr(obj, name, _clocked(getattr(obj, name), label, spent))
        start = time.perf_counter()
        for tick in ticks:
            sink.add(tick)
        spent["whole add"] = time.perf_counter() - start
    order = [label for *_, label in steps[:-1]] + ["whole add", steps[-1][2]]
    return {label: 1e3 * spent.get(label, 0.0) / len(ticks) for label in order}


def _clocked(func: Callable[..., Any], label: str, spent: dict[str, float]) -> Callable[..., Any]:
    def run(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return func(*args, **kwargs)
        finally:
            spent[label] = spent.get(label, 0.0) + time.perf_counter() - start

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--profile", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="dwatune-bench-mcap-") as tmp:
        same = measure(Path(tmp), args)
    if not same:
        sys.exit(1)


def measure(folder: Path, args: argparse.Namespace) -> bool:
    """Run and print the measurements in ``folder``; True if both sinks wrote the same."""
    con = stdout  # the CLI's console: whole lines in a pipe, the terminal's width on one
    path = folder / "robot.mcap"
    write(path, "mcap", args.seconds)
    profiles = [] if args.profile is None else [args.profile]
    ticks = list(prepare_replay([path], "dwa", profiles, keep_rollouts=True).ticks())
    samples = [t.decision.samples for t in ticks if t.decision.samples is not None]
    rollouts = np.mean([len(s.rollouts or ()) for s in samples])
    kept = np.mean([s.count(SampleStatus.KEPT) for s in samples])
    plan_ms = np.mean([t.row["plan_ms"] for t in ticks])
    con.print(f"{len(ticks)} dwa ticks, {rollouts:.0f} rollouts a tick ({kept:.0f} kept), "
              f"planning {plan_ms:.2f} ms a tick")  # fmt: skip
    timed(McapSink, folder / "warm-new.mcap", ticks[:5])
    timed(ReferenceSink, folder / "warm-old.mcap", ticks[:5])
    new = best(McapSink, folder, ticks, args.repeat)
    old = best(ReferenceSink, folder, ticks, max(1, args.repeat // 3))
    same = messages(folder / "McapSink-0.mcap") == messages(folder / "ReferenceSink-0.mcap")
    table = Table(title="McapSink.add, ms per tick (best of runs)")
    for col in ("path", "ms/tick", "x planning"):
        table.add_column(col, justify="right")
    table.add_row("direct CDR (McapSink)", f"{new:.3f}", f"{new / plan_ms:.2f}")
    table.add_row("rosbags objects (reference)", f"{old:.3f}", f"{old / plan_ms:.2f}")
    con.print(table)
    con.print(f"speed-up {old / new:.1f}x; messages identical: {'yes' if same else 'NO'}")
    parts = Table(title="direct path: where a tick's time goes (ms, one run)")
    parts.add_column("step")
    parts.add_column("ms/tick", justify="right")
    for label, ms in breakdown(folder, ticks).items():
        parts.add_row(label, f"{ms:.3f}")
    con.print(parts)
    return same


if __name__ == "__main__":
    main()
