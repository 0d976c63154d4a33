"""Planning time tick by tick against the original C++ planners, on the oracle's ticks (issue 12).

Every tick of ``tests/data/cpp-decisions*.npz`` (see their READMEs) runs through the library as
the oracle tests run it: ``trajectory`` or ``dwa``, the tick's parameters (the ``.cfg``
defaults plus its overrides; the random-parameter file's sets resolved as a move_base profile
resolves them), the Ridgeback footprint padded by 0.01 m, 20 Hz. Each timed call is one
``plan()`` of a fresh planner built outside the timed region (the transform, pruning and
findBestPath the C++ timing covered), after one untimed call per tick that loads the numba
kernels; a tick's time is the median of ``--repeat`` calls, taken in rounds over all ticks so a
burst of load elsewhere spreads over many ticks. Calls are timed by the thread's CPU clock
(``--clock cpu``, the default): on a shared machine the wall clock also counts the time other
processes hold the core, which the C++ timing on its own core did not. The ratio is that time
over the C++ time stored with the tick (``cpp_us``: the median findBestPath call of the unmodified
noetic planners on a 2-core machine of this class; idle for ``cpp-decisions.npz``, busy for the
random-parameter file, so the two files are reported apart).

Per file x planner x drive: the median, p90 and worst ratio (targets: worst <= 0.5, median <=
0.25) and whether every decision equals the C++ one (command to 1e-4, same validity). Then the
slowest ticks by ratio with what kind of tick they are: ``no valid trajectory``,
``all-collision`` (a command, but no sample of the sampling window was legal: TrajectoryPlanner's
escape), ``moving`` or ``at rest`` (the odometry). Run from the repository root::

    .venv/bin/python benchmarks/oracle_speed.py [--repeat 7] [--slowest 12] [--file F] [--clock C]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dwatune.footprint import Footprint  # noqa: E402 - after the repository root joins sys.path
from dwatune.planners.base import PlannerConfig  # noqa: E402
from dwatune.planners.dwa import DWAPlanner  # noqa: E402
from dwatune.planners.dwa.params import DWAParams  # noqa: E402
from dwatune.planners.trajectory import TrajectoryPlanner  # noqa: E402
from dwatune.planners.trajectory.params import TrajectoryParams  # noqa: E402
from dwatune.profiles import resolve_profile  # noqa: E402
from dwatune.types import Costmap, Decision, DecisionStatus, PlannerInput, SampleStatus  # noqa: E402

DATA = ROOT / "tests" / "data"
FILES = ("cpp-decisions.npz", "cpp-decisions-params.npz")
RIDGEBACK = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]
FREQUENCY = 20.0
PLANNERS: dict[str, tuple[str, type[Any], type[Any]]] = {
    "tp": ("trajectory", TrajectoryPlanner, TrajectoryParams),
    "dwa": ("dwa", DWAPlanner, DWAParams),
}
CLOCKS: dict[str, Callable[[], float]] = {"cpu": time.thread_time, "wall": time.perf_counter}
TARGET_WORST = 0.5
TARGET_MEDIAN = 0.25


@dataclass(frozen=True, slots=True)
class Tick:
    """One oracle tick, ready to plan: a planner factory, its input and the C++ outcome."""

    file: str
    index: int
    planner: str
    drive: str
    build: Callable[[], Any]
    inp: PlannerInput
    cpp: tuple[float, float, float]
    cpp_valid: bool
    cpp_us: float

    @property
    def moving(self) -> bool:
        """Whether the odometry is non-zero."""
        return bool(np.any(self.inp.velocity != 0.0))


def _plan(planner: str, points: list[list[float]]) -> np.ndarray:
    """The oracle's [x, y] plans as the oracle tests give them: trajectory gets each segment's
    bearing as the yaw (the goal yaw is unused on these ticks), dwa zeros."""
    xy = np.array(points, dtype=np.float64)
    if planner == "dwa":
        return np.column_stack([xy, np.zeros(len(xy))])
    seg = np.diff(xy, axis=0)
    yaw = np.arctan2(seg[:, 1], seg[:, 0])
    return np.column_stack([xy, np.append(yaw, yaw[-1])])


def _params(params_cls: type[Any], overrides: dict[str, Any], whole: bool) -> Any:
    if not whole:
        return replace(params_cls(), **overrides)
    # the random-parameter sets use the ROS names, deprecated aliases included
    return resolve_profile(params_cls, inline={params_cls.NAMESPACE: overrides}).params


def load(name: str) -> list[Tick]:
    """Every tick of ``tests/data/NAME``."""
    archive = np.load(DATA / name)
    grids = archive["grids"]
    meta = json.loads(str(archive["meta"]))
    footprint = Footprint.build(RIDGEBACK, padding=0.01)
    whole = name != FILES[0]
    ticks = []
    for i, m in enumerate(meta):
        label, cls, params_cls = PLANNERS[m["planner"]]
        config = PlannerConfig(_params(params_cls, m["params"], whole), footprint, FREQUENCY)
        costmap = Costmap(np.ascontiguousarray(grids[i]), m["res"], -3.0, -3.0)
        inp = PlannerInput(
            costmap,
            np.array(m["pose"], dtype=np.float64),
            np.array(m["vel"], dtype=np.float64),
            _plan(m["planner"], m["plan"]),
        )
        ticks.append(
            Tick(
                name,
                i,
                label,
                "holonomic" if m["holonomic"] else "differential",
                lambda cls=cls, config=config: cls(config),
                inp,
                tuple(m["cpp"]),
                bool(m["cpp_valid"]),
                float(m["cpp_us"]),
            )
        )
    return ticks


def same(tick: Tick, d: Decision) -> bool:
    """The C++ decision: the command to 1e-4 and the same validity."""
    if tick.cpp_valid != (d.status is DecisionStatus.OK):
        return False
    return bool(np.all(np.abs(d.command - np.array(tick.cpp)) <= 1e-4))


def kind(tick: Tick, d: Decision) -> str:
    """What kind of tick this is (see the module docstring)."""
    if d.status is not DecisionStatus.OK:
        return "no valid trajectory"
    s = d.samples
    if d.mode == "escape" or (s is not None and not np.any(s.status == SampleStatus.KEPT)):
        return "all-collision"
    return "moving" if tick.moving else "at rest"


def time_ticks(ticks: list[Tick], repeat: int, clock: Callable[[], float]) -> list[float]:
    """The median of ``repeat`` plan() calls per tick timed by ``clock``, in microseconds."""
    for t in ticks:
        t.build().plan(t.inp)  # loads the kernels (compiled at the first run)
    times: list[list[float]] = [[] for _ in ticks]
    for _ in range(repeat):
        for i, t in enumerate(ticks):
            planner = t.build()
            t0 = clock()
            planner.plan(t.inp)
            times[i].append((clock() - t0) * 1e6)
    return [statistics.median(x) for x in times]


def p90(values: list[float]) -> float:
    """The 90th percentile (linear interpolation)."""
    return float(np.percentile(values, 90))


def mark(value: float, target: float) -> str:
    """``value`` as a ratio, green when within ``target``."""
    colour = "green" if value <= target else "red"
    return f"[{colour}]{value:.2f}x[/{colour}]"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="Timed calls per tick (median).")
    parser.add_argument("--slowest", type=int, default=12, help="Slowest ticks listed per file.")
    parser.add_argument("--file", choices=FILES, action="append", help="Only this file.")
    parser.add_argument("--clock", choices=CLOCKS, default="cpu", help="What times a call.")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    con = Console(width=max(Console().width, 150))
    start = time.perf_counter()
    for name in args.file or FILES:
        ticks = load(name)
        us = time_ticks(ticks, args.repeat, CLOCKS[args.clock])
        decisions = [t.build().plan(t.inp) for t in ticks]
        table = Table(
            title=f"{name}: dwatune / C++ per tick (median of {args.repeat} calls each, "
            f"{args.clock} clock)"
        )
        for col in ("planner", "drive", "ticks", "median", "p90", "worst", "dwatune us median",
                    "C++ us median", "same decision"):  # fmt: skip
            table.add_column(col, justify="right")
        for planner in ("trajectory", "dwa"):
            for drive in ("differential", "holonomic"):
                rows = [i for i, t in enumerate(ticks) if (t.planner, t.drive) == (planner, drive)]
                ratios = [us[i] / ticks[i].cpp_us for i in rows]
                agree = sum(same(ticks[i], decisions[i]) for i in rows)
                table.add_row(
                    planner, drive, f"{len(rows)}",
                    mark(statistics.median(ratios), TARGET_MEDIAN), mark(p90(ratios), 1.0),
                    mark(max(ratios), TARGET_WORST),
                    f"{statistics.median(us[i] for i in rows):.0f}",
                    f"{statistics.median(ticks[i].cpp_us for i in rows):.0f}",
                    f"{agree} of {len(rows)}",
                )  # fmt: skip
        con.print(table)
        slow = Table(title=f"{name}: the {args.slowest} slowest ticks against the C++")
        for col in ("tick", "planner", "drive", "kind", "dwatune us", "C++ us", "ratio"):
            slow.add_column(col, justify="right")
        order = sorted(range(len(ticks)), key=lambda i: us[i] / ticks[i].cpp_us, reverse=True)
        for i in order[: args.slowest]:
            t = ticks[i]
            slow.add_row(
                f"{t.index}", t.planner, t.drive, kind(t, decisions[i]), f"{us[i]:.0f}",
                f"{t.cpp_us:.0f}", f"{us[i] / t.cpp_us:.2f}x",
            )  # fmt: skip
        con.print(slow)
        kinds: dict[str, list[float]] = {}
        for i, t in enumerate(ticks):
            kinds.setdefault(f"{t.planner} {kind(t, decisions[i])}", []).append(us[i] / t.cpp_us)
        con.print(
            "by kind (ticks: median / worst ratio): "
            + "; ".join(
                f"{k} ({len(v)}: {statistics.median(v):.2f}x / {max(v):.2f}x)"
                for k, v in sorted(kinds.items())
            )
        )
    con.print(
        f"targets: every tick <= {TARGET_WORST}x the C++, median <= {TARGET_MEDIAN}x; p90 is "
        f"green within 1x. total run {time.perf_counter() - start:.0f} s"
    )


if __name__ == "__main__":
    main()
