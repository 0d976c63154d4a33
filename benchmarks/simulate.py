"""Simulated seconds per wall second of ``dwatune simulate`` on one BARN world, and where the
time goes (scan casting, local costmap, local planning, navfn).

The robot is BARN's Jackal (``profiles/sim/jackal.yaml``) with the benchmark's costmap files,
driven by ``--planner`` (default ``dwa`` with its defaults, no planner file, but for
``max_vel_y = min_vel_y = 0``, as a differential robot sets them) for ``--seconds``
simulated seconds (the run stops earlier if it ends), best and median of ``--repeat``, twice:
with the benchmark's ``move_base_params.yaml`` (navfn replanned at 20 Hz) and with move_base's
default ``planner_frequency`` of 0 (a plan at the start and on failures). The first run of
each is a warm-up that compiles the kernels. The aim: at least 50 times real time on one
core. Rates are given per wall second and per CPU second of the process (a loaded machine
stretches the first); the non-planner rate leaves the local planner's time out of the count
(the planners have benchmarks of their own). First, navfn alone: one plan from the world's
start to its goal (median, p90 and worst of ``--plans``) against the plain reference of its
potential (tests/reference/simulate.py), and one scan of the Jackal's laser from the start
(the jump caster against the cell-by-cell cast_grid). Run::

    .venv/bin/python benchmarks/simulate.py [--world 0] [--seconds 20] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent)]

from dwatune.planners.base import load_planner  # noqa: E402
from dwatune.profiles import resolve_profile  # noqa: E402
from dwatune.simulate.config import LaserSpec  # noqa: E402
from dwatune.simulate.navfn import make_plan, navfn_costs  # noqa: E402
from dwatune.simulate.raycast import GridCaster, cast_grid  # noqa: E402
from dwatune.simulate.run import global_costmap, run_simulation  # noqa: E402
from dwatune.simulate.world import OccupancyMap, load_map  # noqa: E402
from tests.reference import simulate as ref  # noqa: E402

BARN = Path("/work/shared/benchmarks/barn")
PARTS = ("scan", "costmap", "planning", "global_planner")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--barn", type=Path, default=BARN)
    parser.add_argument("--world", type=int, default=0)
    parser.add_argument("--planner", default="dwa")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--plans", type=int, default=30)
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
    navfn_figures(world, sc, [*common, jackal], args.plans)
    scan_figures(world, sc, args.plans)
    print(f"{sc['name']}, {args.planner}, {args.seconds:g} simulated s, best of {args.repeat}")
    sets = (
        ["DWAPlannerROS.max_vel_y=0", "DWAPlannerROS.min_vel_y=0"] if args.planner == "dwa" else []
    )
    for label, files in setups.items():
        rates, cpu_rates, rest_rates, shares, rest_ms = [], [], [], [], []
        for i in range(args.repeat + 1):
            c0 = time.process_time()
            result = run_simulation(
                world, sc["start"], sc["goal"], args.planner, [*files, jackal], sets,
                timeout_s=args.seconds, reference_length_m=sc["path_length"],
            )  # fmt: skip
            cpu = time.process_time() - c0
            if i == 0:
                continue  # warm-up: numba compiles or loads the kernels
            t, sim = result.timings, result.outcome.time_s
            rates.append(sim / t["total"])
            cpu_rates.append(sim / cpu)
            share = {p: t[p] / t["total"] for p in PARTS}
            shares.append(share)
            # The planner's share of the wall time, taken out of the CPU time.
            rest_cpu = cpu * (1.0 - share["planning"])
            rest_rates.append(sim / rest_cpu)
            rest_ms.append(1e3 * rest_cpu / sim)
        o = result.outcome
        best = max(cpu_rates)
        k = cpu_rates.index(best)
        print(f"\n{label}: {o.status} at {o.time_s:.2f} s, {o.path_length_m:.2f} m ({o.reason})")
        print(
            f"  simulated s per wall s: best {max(rates):.1f},"
            f" median {statistics.median(rates):.1f}"
        )
        print(
            f"  simulated s per CPU s: best {best:.1f}, median {statistics.median(cpu_rates):.1f},"
        )
        print(f"  worst {min(cpu_rates):.1f}; target 50")
        print(
            f"  without the local planner: {min(rest_ms):.1f} ms CPU per simulated s, "
            f"{max(rest_rates):.1f} x real time (median {statistics.median(rest_rates):.1f})"
        )
        parts = ", ".join(f"{p} {100 * shares[k][p]:.0f}%" for p in PARTS)
        rest = 100 * (1.0 - sum(shares[k].values()))
        print(f"  time shares (best run): {parts}, the rest {rest:.0f}%")


def scan_figures(world: OccupancyMap, sc: dict[str, list[float]], n: int) -> None:
    """Print one scan's wall time from the world's start: the jump caster against cast_grid."""
    laser = LaserSpec()
    angles = laser.angle_min + laser.angle_increment * np.arange(laser.beams)
    origin = world.to_grid(np.asarray(sc["start"], dtype=np.float64))
    caster = GridCaster(world.occupied, world.resolution)
    occ = world.occupied
    figures = {}
    for name, cast in (
        ("jump caster", lambda: caster.cast(origin, angles, laser.range_max)),
        ("cast_grid", lambda: cast_grid(occ, world.resolution, origin, angles, laser.range_max)),
    ):
        cast()
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            cast()
            times.append(1e3 * (time.perf_counter() - t0))
        times.sort()
        figures[name] = statistics.median(times)
        print(
            f"{laser.beams} beams of {laser.range_max:g} m, {name} (ms): median "
            f"{figures[name]:.3f}, p90 {times[int(0.9 * (len(times) - 1))]:.3f}, "
            f"worst {times[-1]:.3f}"
        )
    ratio = figures["cast_grid"] / figures["jump caster"]
    print(f"  the jump caster takes 1/{ratio:.1f} of cast_grid's time\n")


def navfn_figures(
    world: OccupancyMap, sc: dict[str, list[float]], files: list[Path], n: int
) -> None:
    """Print one navfn plan's wall time on ``world`` against the reference potential's."""
    prof = resolve_profile(load_planner("dwa").Params, files, [])
    gcm = global_costmap(world, prof)
    costs = navfn_costs(gcm.data)
    start = world.to_grid(np.asarray(sc["start"], dtype=np.float64))
    goal = world.to_grid(np.array([*sc["goal"][:2], 0.0]))
    make_plan(gcm, start, goal, costs=costs)  # warm-up
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        make_plan(gcm, start, goal, costs=costs)
        times.append(1e3 * (time.perf_counter() - t0))
    s, g = gcm.world_to_cell(*start[:2]), gcm.world_to_cell(*goal[:2])
    assert s is not None
    assert g is not None
    t0 = time.perf_counter()
    ref.navfn_potential(costs, s, g)
    reference = 1e3 * (time.perf_counter() - t0)
    times.sort()
    median, p90 = statistics.median(times), times[int(0.9 * (len(times) - 1))]
    print(f"navfn on {gcm.data.shape[1]} x {gcm.data.shape[0]} cells, {n} plans (ms):")
    print(f"  median {median:.2f}, p90 {p90:.2f}, worst {times[-1]:.2f};")
    print(f"  reference potential {reference:.0f} ms ({reference / median:.0f} x the median)\n")


if __name__ == "__main__":
    main()
