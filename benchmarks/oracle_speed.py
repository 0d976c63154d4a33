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
escape), ``moving`` or ``at rest`` (the odometry).

``--against REF`` also times the library as it is at git revision REF (its ``dwatune/`` exported
into a temporary folder as the package ``dwatune_ref``, kept for the next run so its numba cache
survives), each tick's two calls right after each other in every round (the order alternating),
so that load elsewhere on the machine weighs on both alike; it prints the per-tick ratio this
checkout / REF (median, p90, worst), REF's own ratio to the C++ and whether the two decide
alike (status, command and every sample's status). Run from the repository
root::

    .venv/bin/python benchmarks/oracle_speed.py [--repeat 7] [--slowest 12] [--file F] [--clock C]
        [--planner P] [--against REF]
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

# after the repository root joins sys.path
from dwatune.types import Decision, DecisionStatus, PlannerInput, SampleStatus  # noqa: E402

DATA = ROOT / "tests" / "data"
FILES = ("cpp-decisions.npz", "cpp-decisions-params.npz")
RIDGEBACK = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]
FREQUENCY = 20.0
PLANNER_NAMES = ("trajectory", "dwa")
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


def _params(api: Any, params_cls: type[Any], overrides: dict[str, Any], whole: bool) -> Any:
    if not whole:
        return replace(params_cls(), **overrides)
    # the random-parameter sets use the ROS names, deprecated aliases included
    return api.resolve_profile(params_cls, inline={params_cls.NAMESPACE: overrides}).params


def _api(root: str) -> Any:
    """The classes :func:`load` needs, from the package ``root`` (``dwatune`` or a copy)."""

    def mod(name: str) -> ModuleType:
        return importlib.import_module(f"{root}.{name}")

    return SimpleNamespace(
        Footprint=mod("footprint").Footprint,
        PlannerConfig=mod("planners.base").PlannerConfig,
        resolve_profile=mod("profiles").resolve_profile,
        Costmap=mod("types").Costmap,
        PlannerInput=mod("types").PlannerInput,
        planners={
            "tp": ("trajectory", mod("planners.trajectory").TrajectoryPlanner,
                   mod("planners.trajectory.params").TrajectoryParams),
            "dwa": ("dwa", mod("planners.dwa").DWAPlanner, mod("planners.dwa.params").DWAParams),
        },
    )  # fmt: skip


def load(name: str, root: str = "dwatune") -> list[Tick]:
    """Every tick of ``tests/data/NAME``, planned by the package ``root``."""
    api = _api(root)
    archive = np.load(DATA / name)
    grids = archive["grids"]
    meta = json.loads(str(archive["meta"]))
    footprint = api.Footprint.build(RIDGEBACK, padding=0.01)
    whole = name != FILES[0]
    ticks = []
    for i, m in enumerate(meta):
        label, cls, params_cls = api.planners[m["planner"]]
        params = _params(api, params_cls, m["params"], whole)
        config = api.PlannerConfig(params, footprint, FREQUENCY)
        costmap = api.Costmap(np.ascontiguousarray(grids[i]), m["res"], -3.0, -3.0)
        inp = api.PlannerInput(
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


def reference_package(ref: str) -> str:
    """Import ``dwatune/`` as it is at git revision ``ref`` as the package ``dwatune_ref``.

    Exported once per commit into the temporary folder (every ``dwatune`` in its sources
    renamed) and kept there, so its numba kernels compile on the first run only.
    """
    sha = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--verify", f"{ref}^{{commit}}"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    if sha.returncode != 0:
        sys.exit(f"error: --against {ref}: not a git revision of {ROOT}")
    base = Path(tempfile.gettempdir()) / f"dwatune-ref-{sha.stdout.strip()[:12]}"
    done = base / "exported"
    if not done.exists():
        tar = subprocess.run(
            ["git", "-C", str(ROOT), "archive", "--format=tar", sha.stdout.strip(), "dwatune"],
            capture_output=True, check=True,
        )  # fmt: skip
        with tarfile.open(fileobj=io.BytesIO(tar.stdout)) as archive:
            archive.extractall(base, filter="data")
        (base / "dwatune").rename(base / "dwatune_ref")
        for path in (base / "dwatune_ref").rglob("*.py"):
            path.write_text(re.sub(r"\bdwatune\b", "dwatune_ref", path.read_text()))
        done.touch()
    sys.path.insert(0, str(base))
    return "dwatune_ref"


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


def time_pairs(
    ticks: list[Tick], ref_ticks: list[Tick], repeat: int, clock: Callable[[], float]
) -> tuple[list[float], list[float]]:
    """:func:`time_ticks` of both lists (the same ticks), each tick's two calls back to back."""
    for t in (*ticks, *ref_ticks):
        t.build().plan(t.inp)
    times: tuple[list[list[float]], list[list[float]]] = ([[] for _ in ticks], [[] for _ in ticks])
    for r in range(repeat):
        for i, pair in enumerate(zip(ticks, ref_ticks, strict=True)):
            for side in (0, 1) if (r + i) % 2 == 0 else (1, 0):
                t = pair[side]
                planner = t.build()
                t0 = clock()
                planner.plan(t.inp)
                times[side][i].append((clock() - t0) * 1e6)
    return [statistics.median(x) for x in times[0]], [statistics.median(x) for x in times[1]]


def alike(a: Any, b: Any) -> bool:
    """Two decisions with the same status, command and sample statuses (a value each)."""
    if str(a.status.value) != str(b.status.value) or not np.array_equal(a.command, b.command):
        return False
    if (a.samples is None) != (b.samples is None):
        return False
    return a.samples is None or np.array_equal(a.samples.status, b.samples.status)


def p90(values: list[float]) -> float:
    """The 90th percentile (linear interpolation)."""
    return float(np.percentile(values, 90))


def mark(value: float, target: float) -> str:
    """``value`` as a ratio, green when within ``target``."""
    colour = "green" if value <= target else "red"
    return f"[{colour}]{value:.2f}x[/{colour}]"


def print_against(
    con: Console, name: str, ref: str, ticks: list[Tick], ref_ticks: list[Tick], us: list[float],
    ref_us: list[float],
) -> None:  # fmt: skip
    """The table of per-tick ratios this checkout / ``ref`` (see the module docstring)."""
    table = Table(title=f"{name}: this checkout / {ref} per tick, timed in one process")
    for col in ("planner", "drive", "ticks", "median", "p90", "worst", "best", "us median",
                f"{ref} us median", f"{ref} / C++ median, p90, worst", "decide alike"):  # fmt: skip
        table.add_column(col, justify="right")
    for planner in dict.fromkeys(t.planner for t in ticks):
        for drive in ("differential", "holonomic"):
            rows = [i for i, t in enumerate(ticks) if (t.planner, t.drive) == (planner, drive)]
            if not rows:
                continue
            ratios = [us[i] / ref_us[i] for i in rows]
            cpp = [ref_us[i] / ticks[i].cpp_us for i in rows]
            agree = sum(
                alike(ticks[i].build().plan(ticks[i].inp),
                      ref_ticks[i].build().plan(ref_ticks[i].inp))
                for i in rows
            )  # fmt: skip
            table.add_row(
                planner, drive, f"{len(rows)}", f"{statistics.median(ratios):.2f}x",
                f"{p90(ratios):.2f}x", f"{max(ratios):.2f}x", f"{min(ratios):.2f}x",
                f"{statistics.median(us[i] for i in rows):.0f}",
                f"{statistics.median(ref_us[i] for i in rows):.0f}",
                f"{statistics.median(cpp):.2f}x, {p90(cpp):.2f}x, {max(cpp):.2f}x",
                f"{agree} of {len(rows)}",
            )  # fmt: skip
    con.print(table)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="Timed calls per tick (median).")
    parser.add_argument("--slowest", type=int, default=12, help="Slowest ticks listed per file.")
    parser.add_argument("--file", choices=FILES, action="append", help="Only this file.")
    parser.add_argument("--clock", choices=CLOCKS, default="cpu", help="What times a call.")
    parser.add_argument("--planner", choices=PLANNER_NAMES, action="append", help="Only this.")
    parser.add_argument("--against", metavar="REF", help="Also time git revision REF, A/B.")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    con = Console(width=max(Console().width, 150))
    planners = args.planner or PLANNER_NAMES
    ref_root = reference_package(args.against) if args.against else None
    start = time.perf_counter()
    for name in args.file or FILES:
        ticks = [t for t in load(name) if t.planner in planners]
        if ref_root is None:
            us = time_ticks(ticks, args.repeat, CLOCKS[args.clock])
        else:
            ref_ticks = [t for t in load(name, ref_root) if t.planner in planners]
            us, ref_us = time_pairs(ticks, ref_ticks, args.repeat, CLOCKS[args.clock])
            print_against(con, name, args.against, ticks, ref_ticks, us, ref_us)
        decisions = [t.build().plan(t.inp) for t in ticks]
        table = Table(
            title=f"{name}: dwatune / C++ per tick (median of {args.repeat} calls each, "
            f"{args.clock} clock)"
        )
        for col in ("planner", "drive", "ticks", "median", "p90", "worst", "dwatune us median",
                    "C++ us median", "same decision"):  # fmt: skip
            table.add_column(col, justify="right")
        for planner in planners:
            for drive in ("differential", "holonomic"):
                rows = [i for i, t in enumerate(ticks) if (t.planner, t.drive) == (planner, drive)]
                if not rows:
                    continue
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
