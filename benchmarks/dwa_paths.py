"""dwa's fused findBestPath against its critic-list path, tick by tick, in one process (issue 12).

Every ``dwa`` tick of ``tests/data/cpp-decisions*.npz`` is planned by a fresh ``DWAPlanner``
(built outside the timed region) through the fused kernel (the built-in critic list) and through
the general critic-list path (``fused=False``), the two calls of a tick right after each other
in every round, so that load elsewhere on the machine weighs on both alike. Per file x drive: the
median, p90 and worst per-tick time of each path, the per-tick ratio fused / general, the fused
time against the C++ time stored with the tick (``cpp_us``, see ``benchmarks/oracle_speed.py``),
and whether both paths decide the same on every tick (command, status, cost, every total and
status). Run from the repository root::

    .venv/bin/python benchmarks/dwa_paths.py [--repeat 7] [--clock cpu]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

sys.path.insert(0, str(Path(__file__).resolve().parent))

import oracle_speed

from dwatune.planners.dwa import DWAPlanner
from dwatune.types import Decision


def identical(a: Decision, b: Decision) -> bool:
    """The same command, status, cost and, sample for sample, totals and statuses."""
    if a.status is not b.status or not np.array_equal(a.command, b.command):
        return False
    if not np.array_equal(a.cost, b.cost, equal_nan=True):
        return False
    s, r = a.samples, b.samples
    if s is None or r is None:
        return s is r
    return np.array_equal(s.total, r.total, equal_nan=True) and np.array_equal(s.status, r.status)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="Timed calls per tick and path.")
    parser.add_argument("--clock", choices=oracle_speed.CLOCKS, default="cpu")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    clock = oracle_speed.CLOCKS[args.clock]
    con = Console(width=max(Console().width, 170))
    table = Table(
        title=f"dwa per tick, fused kernel vs critic-list path (median of {args.repeat} calls "
        f"each, {args.clock} clock, both in one process)"
    )
    columns = ("file", "drive", "ticks", "fused us", "fused worst", "list us", "fused/list",
               "p90", "worst", "fused/C++", "p90 ", "worst ", "identical")  # fmt: skip
    for col in columns:
        table.add_column(col, justify="right")
    for name in oracle_speed.FILES:
        ticks = [t for t in oracle_speed.load(name) if t.planner == "dwa"]
        paths = [lambda t: DWAPlanner(t.build().config), lambda t: DWAPlanner(
            t.build().config, fused=False)]  # fmt: skip
        for t in ticks:
            for make in paths:
                make(t).plan(t.inp)  # loads the kernels
        times: list[list[list[float]]] = [[[] for _ in ticks] for _ in paths]
        for _ in range(args.repeat):
            for i, t in enumerate(ticks):
                for k, make in enumerate(paths):
                    planner = make(t)
                    t0 = clock()
                    planner.plan(t.inp)
                    times[k][i].append((clock() - t0) * 1e6)
        us = [[statistics.median(x) for x in per_path] for per_path in times]
        same = [identical(paths[0](t).plan(t.inp), paths[1](t).plan(t.inp)) for t in ticks]
        for drive in ("differential", "holonomic"):
            rows = [i for i, t in enumerate(ticks) if t.drive == drive]

            fused = [us[0][i] for i in rows]
            ratio = [us[0][i] / us[1][i] for i in rows]
            cpp = [us[0][i] / ticks[i].cpp_us for i in rows]
            table.add_row(
                name.removesuffix(".npz"), drive, f"{len(rows)}",
                f"{statistics.median(fused):.0f}", f"{max(fused):.0f}",
                f"{statistics.median(us[1][i] for i in rows):.0f}",
                *(f"{v:.2f}x" for v in (statistics.median(ratio), oracle_speed.p90(ratio),
                                        max(ratio), statistics.median(cpp),
                                        oracle_speed.p90(cpp), max(cpp))),
                f"{sum(same[i] for i in rows)} of {len(rows)}",
            )  # fmt: skip
    con.print(table)


if __name__ == "__main__":
    main()
