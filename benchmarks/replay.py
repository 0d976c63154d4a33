"""End-to-end replay throughput: ticks per second, where the time goes, and peak memory.

Generates the synthetic robot of ``read.py`` (an ellipse in a walled room: /odom 50 Hz, /scan
15 Hz x 1080 beams, /tf 50 Hz, /plan 1 Hz x 200 poses, /cmd_vel 20 Hz) for 10 and 40 minutes,
and replays each through ``dwa`` with its default parameters (3 x 10 x 20 samples, the default
round footprint of radius 0.46 m; ``--profile`` to use a profile file instead) at 20 Hz, each
in its own process (one core: numba and BLAS limited to one thread) so that peak RSS is that
replay's alone. Prints ticks/s (by the wall clock, and by the process's CPU time, which a loaded
machine does not inflate as much), multiples of real time, the share of the wall time spent
opening and decoding the recording and resampling it, updating the costmap, and planning, and
the peak RSS. The aim: at least 500 ticks/s (25x real time) and flat memory.

Then, in another process, the sweep's way through the same recording: its frames and costmaps
prepared once (``prepare_inputs``), then configurations planned over them (``run_config``).
Printed: what a configuration after the first costs, against a lone replay and against its own
planning time alone (the aim: within 1.2x of the planning time). Run::

    /work/venv/bin/python benchmarks/replay.py [--minutes 10 40] [--planner dwa] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from dwatune.cli._common import stdout

HERE = Path(__file__).resolve().parent


def child(path: Path, planner: str, profile: Path | None) -> dict[str, float]:
    """Replay ``path`` in this process; return the timings and peak RSS."""
    from dwatune.replay import prepare_replay

    start, cpu_start = time.perf_counter(), time.process_time()
    replay = prepare_replay([path], planner, [] if profile is None else [profile])
    opened = time.perf_counter()
    ticks = costmap_ms = plan_ms = 0.0
    for tick in replay.ticks():
        ticks += 1
        costmap_ms += tick.row["costmap_ms"]
        plan_ms += tick.row["plan_ms"]
    end = time.perf_counter()
    return {
        "ticks": ticks,
        "cpu_s": time.process_time() - cpu_start,
        "open_s": opened - start,
        "loop_s": end - opened,
        "costmap_s": costmap_ms / 1e3,
        "plan_s": plan_ms / 1e3,
        "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


CONFIGS = ({"DWAPlannerROS.sim_time": 1.5}, {"DWAPlannerROS.sim_time": 2.0},
           {"DWAPlannerROS.vx_samples": 4})  # fmt: skip


def configs_child(path: Path, planner: str, profile: Path | None) -> dict[str, float]:
    """Prepare ``path``'s inputs once and plan :data:`CONFIGS` over them; return the timings
    (only dwa's namespace is varied, so other planners run their profile unchanged)."""
    from dwatune.planners.base import load_planner
    from dwatune.profiles import resolve_profile
    from dwatune.replay import ReplayOptions, open_for_replay, prepare_inputs, run_config

    options = ReplayOptions()
    start = time.perf_counter()
    rec = open_for_replay([path], options)
    base = resolve_profile(load_planner(planner).Params, [] if profile is None else [profile])
    opened = time.perf_counter()
    out: dict[str, float] = {"open_s": opened - start}
    with prepare_inputs(rec, base, options) as prepared:
        out["prepare_s"] = time.perf_counter() - opened
        walls, plans = [], []
        for values in CONFIGS:
            variant = base.with_values(values) if planner == "dwa" else base
            t0 = time.perf_counter()
            result = run_config(prepared, planner, variant)
            walls.append(time.perf_counter() - t0)
            plans.append(float(result.ticks["plan_ms"].sum()) / 1e3)
    # The first configuration also compiles nothing (prepare_inputs warmed up), but is kept
    # apart: "after the first" is what a sweep pays per configuration.
    out["first_s"], out["first_plan_s"] = walls[0], plans[0]
    out["later_s"] = sorted(walls[1:])[len(walls[1:]) // 2]
    out["later_plan_s"] = sorted(plans[1:])[len(plans[1:]) // 2]
    out["ticks"] = float(len(result.ticks))
    return out


def generate(folder: Path, minutes: float, con: Console) -> Path:
    """The synthetic recording of ``minutes`` (reused if ``folder`` already holds it)."""
    sys.path.insert(0, str(HERE))
    from read import write

    path = folder / f"replay_bench_{minutes:g}min.mcap"
    if not path.exists():
        start = time.perf_counter()
        write(path, "mcap", minutes * 60.0)
        con.print(f"generated {path.name} in {time.perf_counter() - start:.0f} s (not measured)")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, nargs="+", default=[10.0, 40.0])
    parser.add_argument("--planner", default="dwa")
    parser.add_argument("--profile", type=Path, default=None)
    parser.add_argument("--keep", type=Path, default=None, help="Folder to keep recordings in.")
    parser.add_argument("--child", type=Path, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--configs", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    profile = args.profile
    if args.child is not None:
        run = configs_child if args.configs else child
        print(json.dumps(run(args.child, args.planner, profile)))
        return
    con = stdout  # the CLI's console: whole lines in a pipe, the terminal's width on one
    folder = args.keep or Path(tempfile.mkdtemp(prefix="dwatune-bench-"))
    folder.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1"}  # fmt: skip
    setting = "defaults" if profile is None else profile.name
    table = Table(title=f"replay through {args.planner} ({setting}) at 20 Hz")
    for col in ("recording", "ticks", "ticks/s", "ticks/CPU s", "x real time", "open+decode",
                "ticks+rows", "costmap", "planning", "peak RSS MB"):  # fmt: skip
        table.add_column(col, justify="right")
    sweeps = []
    for minutes in args.minutes:
        path = generate(folder, minutes, con)
        # A first run in its own process compiles (or loads) the numba cache; not measured.
        cmd = [sys.executable, __file__, "--planner", args.planner]
        if profile is not None:
            cmd += ["--profile", str(profile)]
        subprocess.run([*cmd, "--child", str(generate(folder, 0.2, con))], env=env, check=True,
                       capture_output=True)  # fmt: skip
        out = subprocess.run([*cmd, "--child", str(path)], env=env, check=True,
                             capture_output=True, text=True)  # fmt: skip
        r = json.loads(out.stdout)
        out = subprocess.run([*cmd, "--configs", "--child", str(path)], env=env, check=True,
                             capture_output=True, text=True)  # fmt: skip
        sweeps.append((minutes, r, json.loads(out.stdout)))
        total = r["open_s"] + r["loop_s"]
        rest = r["loop_s"] - r["costmap_s"] - r["plan_s"]
        rate = r["ticks"] / total
        table.add_row(
            f"{minutes:g} min",
            f"{r['ticks']:.0f}",
            f"{rate:.0f}",
            f"{r['ticks'] / r['cpu_s']:.0f}",
            f"{rate / 20.0:.1f}",
            f"{100 * r['open_s'] / total:.0f} %",
            f"{100 * rest / total:.0f} %",
            f"{100 * r['costmap_s'] / total:.0f} %",
            f"{100 * r['plan_s'] / total:.0f} %",
            f"{r['rss_mb']:.0f}",
        )
    con.print(table)
    sweep = Table(title="a configuration after the first, over inputs prepared once")
    for col in ("recording", "prepare s", "config s", "its planning s", "x planning",
                "lone replay loop s", "x lone replay"):  # fmt: skip
        sweep.add_column(col, justify="right")
    for minutes, lone, c in sweeps:
        sweep.add_row(
            f"{minutes:g} min",
            f"{c['prepare_s']:.2f}",
            f"{c['later_s']:.2f}",
            f"{c['later_plan_s']:.2f}",
            f"{c['later_s'] / c['later_plan_s']:.2f}",
            f"{lone['loop_s']:.2f}",
            f"{c['later_s'] / lone['loop_s']:.2f}",
        )
    con.print(sweep)
    con.print("x planning: the configuration's wall time over its planning time alone (aim: "
              "at most 1.2); the median of the configurations after the first.")  # fmt: skip
    con.print("ticks+rows: resampling the recording into ticks, moving scans and plans into odom, "
              "and building each tick's result row (clearance included).")  # fmt: skip
    con.print("ticks/CPU s: ticks over the replay's process CPU time (open included), which other "
              "processes on a loaded machine do not inflate as they do the wall time.")  # fmt: skip


if __name__ == "__main__":
    main()
