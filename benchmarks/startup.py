"""Start-up of the command line: wall time of whole ``dwatune`` processes, against a baseline.

Each case (``--help``, ``info`` on each shipped recording, or the recordings given) runs as a
fresh ``python -m dwatune ...`` process, ``--repeat`` times, the interpreter's wall time taken
by the parent. With ``--baseline DIR`` (a source tree of another revision, e.g. ``git archive
main | tar -x -C /tmp/base``) every run of this tree is paired with one of the baseline, in
alternating order, so that a loaded machine slows both alike; the table gives median, p90 and
worst of each and the ratio of the medians. Both import dwatune through ``PYTHONPATH``; an
installed (non-editable) dwatune is the user's case, an editable one adds its finder (~70 ms).
Run::

    .venv/bin/python benchmarks/startup.py [--baseline DIR] [--repeat 8] [REC ...]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("door_ridgeback.bag", "door_ridgeback.mcap", "door_ridgeback_ros2")


def _run(tree: Path, args: list[str]) -> float:
    """Wall seconds of one ``python -m dwatune ARGS`` importing dwatune from ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "dwatune", *args],
        env=env,
        cwd=tree,  # -m puts the working folder first on sys.path
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        check=True,
    )
    return time.perf_counter() - start


def _stats(values: list[float]) -> tuple[float, float, float]:
    """Median, p90 (nearest rank) and worst."""
    ordered = sorted(values)
    p90 = ordered[min(len(ordered) - 1, round(0.9 * (len(ordered) - 1)))]
    return statistics.median(ordered), p90, ordered[-1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("recordings", nargs="*", type=Path)
    parser.add_argument("--baseline", type=Path, help="source tree to compare against")
    parser.add_argument("--repeat", type=int, default=8)
    args = parser.parse_args()
    recordings = args.recordings or [ROOT / "recordings" / name for name in SHIPPED]
    cases = [["--help"]] + [["info", str(r)] for r in recordings]
    trees = [ROOT] + ([args.baseline.resolve()] if args.baseline else [])
    times: dict[tuple[int, int], list[float]] = {}
    for k in range(args.repeat):
        for c, case in enumerate(cases):
            order = trees if k % 2 == 0 else trees[::-1]
            for tree in order:
                times.setdefault((c, trees.index(tree)), []).append(_run(tree, case))
    table = Table(title=f"wall s over {args.repeat} runs (load {os.getloadavg()[0]:.1f} now)")
    for col in ("command", "median", "p90", "worst"):
        table.add_column(col, justify="left" if col == "command" else "right")
    if args.baseline:
        for col in ("base median", "base p90", "base worst", "median ratio"):
            table.add_column(col, justify="right")
    for c, case in enumerate(cases):
        name = " ".join(Path(a).name if "/" in a else a for a in case)
        mine = _stats(times[(c, 0)])
        row = [name, *(f"{v:.3f}" for v in mine)]
        if args.baseline:
            base = _stats(times[(c, 1)])
            row += [*(f"{v:.3f}" for v in base), f"{mine[0] / base[0]:.2f}"]
        table.add_row(*row)
    Console(width=200).print(table)


if __name__ == "__main__":
    main()
