"""Simulated seconds per wall second of ``dwatune simulate`` on one BARN world, and where the
time goes (scan casting, local costmap, local planning, navfn).

The robot is BARN's Jackal (``profiles/sim/jackal.yaml``) with the benchmark's costmap files,
driven by ``--planner`` (default ``dwa`` with its defaults, no planner file, but for
``max_vel_y = min_vel_y = 0``, as a differential robot sets them) for ``--seconds``
simulated seconds (the run stops earlier if it ends), best and median of ``--repeat``, twice:
with the benchmark's ``move_base_params.yaml`` (navfn replanned at 20 Hz) and with move_base's
default ``planner_frequency`` of 0 (a plan at the start and on failures). The first run of
each is a warm-up that compiles the kernels. The aim: at least 50 times real time on one
core. Run::

    .venv/bin/python benchmarks/simulate.py [--world 0] [--seconds 20] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent)]

from dwatune.simulate.run import run_simulation  # noqa: E402
from dwatune.simulate.world import load_map  # noqa: E402

BARN = Path("/work/shared/benchmarks/barn")
PARTS = ("scan", "costmap", "planning", "global_planner")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--barn", type=Path, default=BARN)
    parser.add_argument("--world", type=int, default=0)
    parser.add_argument("--planner", default="dwa")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scenarios = yaml.safe_load((args.barn / "scenarios.yaml").read_text())["worlds"]
    sc = scenarios[args.world]
    world = load_map(args.barn / sc["map"])
    params = args.barn / "params"
    common = [params / f"{n}_params.yaml" for n in ("costmap_common", "local_costmap")]
    jackal = HERE.parent / "profiles" / "sim" / "jackal.yaml"
    setups = {
        "BARN move_base (planner_frequency 20)": [*common, params / "move_base_params.yaml"],
        "move_base defaults (planner_frequency 0)": common,
    }
    print(f"{sc['name']}, {args.planner}, {args.seconds:g} simulated s, best of {args.repeat}")
    sets = (
        ["DWAPlannerROS.max_vel_y=0", "DWAPlannerROS.min_vel_y=0"] if args.planner == "dwa" else []
    )
    for label, files in setups.items():
        rates, shares = [], []
        for i in range(args.repeat + 1):
            result = run_simulation(
                world, sc["start"], sc["goal"], args.planner, [*files, jackal], sets,
                timeout_s=args.seconds, reference_length_m=sc["path_length"],
            )  # fmt: skip
            if i == 0:
                continue  # warm-up: numba compiles or loads the kernels
            t = result.timings
            rates.append(result.outcome.time_s / t["total"])
            shares.append({p: t[p] / t["total"] for p in PARTS})
        o = result.outcome
        best = max(rates)
        share = shares[rates.index(best)]
        print(f"\n{label}: {o.status} at {o.time_s:.2f} s, {o.path_length_m:.2f} m ({o.reason})")
        print(f"  simulated s per wall s: best {best:.1f}, median {statistics.median(rates):.1f},")
        print(f"  worst {min(rates):.1f}; target 50")
        parts = ", ".join(f"{p} {100 * share[p]:.0f}%" for p in PARTS)
        rest = 100 * (1.0 - sum(share.values()))
        print(f"  time shares (best run): {parts}, the rest {rest:.0f}%")


if __name__ == "__main__":
    main()
