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
stretches the first), as median, p10 (the p90 of the time) and worst over the repeats; the
non-planner rate leaves the local planner's time out of the count (the planners have
benchmarks of their own). The time shares are the median run's: scan casting, local costmap,
local planning, navfn, the ticks' frames from the published messages, the engine's row (its
obstacle distances and rollout check) and the rest (the supervisor, the base's integration,
the messages, the trace). First, the parts against their plain baselines in this process:
navfn alone, one plan from the world's start to its goal (median, p90 and worst of
``--plans``) against the plain reference of its potential (tests/reference/simulate.py); one
scan of the Jackal's laser from the start (the jump caster against the cell-by-cell
cast_grid); a tick's clearance figures on the local costmap at the start (the band of rows
the engine makes against the whole distance transform); and a tick's two tf lookups (walked
on floats against a TfBuffer over the same transforms). Run::

    .venv/bin/python benchmarks/simulate.py [--world 0] [--seconds 20] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent)]

from dwatune.costmap import LocalCostmap  # noqa: E402
from dwatune.costmap.clearance import ObstacleDistance, constant_velocity_rollout  # noqa: E402
from dwatune.planners.base import load_planner  # noqa: E402
from dwatune.profiles import Profile, resolve_profile  # noqa: E402
from dwatune.simulate.config import LaserSpec  # noqa: E402
from dwatune.simulate.navfn import make_plan, navfn_costs  # noqa: E402
from dwatune.simulate.raycast import GridCaster, cast_grid  # noqa: E402
from dwatune.simulate.record import MAP, Published  # noqa: E402
from dwatune.simulate.robot import Base, BaseSpec  # noqa: E402
from dwatune.simulate.run import cast_scan, global_costmap, run_simulation  # noqa: E402
from dwatune.simulate.world import OccupancyMap, load_map  # noqa: E402
from tests.reference import simulate as ref  # noqa: E402

BARN = Path("/work/shared/benchmarks/barn")
PARTS = ("scan", "costmap", "planning", "global_planner", "frame", "row")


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
    prof = resolve_profile(load_planner("dwa").Params, [*common, jackal], [])
    distance_figures(world, sc, prof, args.plans)
    tf_figures(args.plans)
    print(f"{sc['name']}, {args.planner}, {args.seconds:g} simulated s, {args.repeat} runs")
    sets = (
        ["DWAPlannerROS.max_vel_y=0", "DWAPlannerROS.min_vel_y=0"] if args.planner == "dwa" else []
    )
    for label, files in setups.items():
        rates, cpu_rates, rest_rates, shares = [], [], [], []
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
            rest_rates.append(sim / (cpu * (1.0 - share["planning"])))
        o = result.outcome
        print(f"\n{label}: {o.status} at {o.time_s:.2f} s, {o.path_length_m:.2f} m ({o.reason})")
        print(f"  simulated s per wall s: {_spread(rates)}")
        print(f"  simulated s per CPU s: {_spread(cpu_rates)}; target 50")
        ms = sorted(1e3 / r for r in rest_rates)
        print(
            f"  without the local planner: {_spread(rest_rates)} x real time, "
            f"{statistics.median(ms):.1f} ms CPU per simulated s (median)"
        )
        k = cpu_rates.index(sorted(cpu_rates)[len(cpu_rates) // 2])
        parts = ", ".join(f"{p} {100 * shares[k][p]:.0f}%" for p in PARTS)
        rest = 100 * (1.0 - sum(shares[k].values()))
        print(f"  time shares (median run): {parts}, the rest {rest:.0f}%")


def _spread(rates: list[float]) -> str:
    """Median, p10 and worst of ``rates`` (the p90 and worst of the time they stand for)."""
    r = sorted(rates)
    return (
        f"median {statistics.median(r):.1f}, p10 {r[int(0.1 * (len(r) - 1))]:.1f}, worst {r[0]:.1f}"
    )


def _times_ms(call: Callable[[], object], n: int) -> list[float]:
    """``n`` wall times (ms) of ``call`` after one warm-up, sorted."""
    call()
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        call()
        times.append(1e3 * (time.perf_counter() - t0))
    return sorted(times)


def _figures(name: str, times: list[float]) -> str:
    p90 = times[int(0.9 * (len(times) - 1))]
    return (
        f"{name} (ms): median {statistics.median(times):.3f}, p90 {p90:.3f}, worst {times[-1]:.3f}"
    )


def distance_figures(
    world: OccupancyMap, sc: dict[str, list[float]], prof: Profile[Any], n: int
) -> None:
    """Print a tick's clearance figures (a 1.7 s rollout at 0.5 m/s and the pose) on the local
    costmap made from one scan at the world's start: the band of rows against the whole
    distance transform."""
    start = np.asarray(sc["start"], dtype=np.float64)
    base = Base(BaseSpec(), start, np.random.default_rng(0))
    laser = LaserSpec(beams=720, range_max=30.0)
    pub = Published(laser)
    pub.odometry(0, start, np.zeros(3))
    pub.scan_ranges(0, cast_scan(world, laser, base))
    assert pub.scan is not None
    costmap = LocalCostmap(prof.costmap, prof.footprint).update(start, [pub.scan], 0)
    rollout = constant_velocity_rollout(start, np.array([0.5, 0.0, 0.3]), 1.7, 0.05)
    fp = prof.footprint

    def band() -> None:
        d = ObstacleDistance(costmap)
        d.along(fp, rollout)
        d.along(fp, start[None, :])

    def whole() -> None:
        d = ObstacleDistance(costmap)
        d.metres  # noqa: B018 (the whole transform first, as before)
        d.along(fp, rollout)
        d.along(fp, start[None, :])

    shape = costmap.data.shape
    figures = {}
    for name, call in (("band of rows", band), ("whole transform", whole)):
        times = _times_ms(call, n)
        figures[name] = statistics.median(times)
        print(f"clearance on {shape[1]} x {shape[0]} cells, " + _figures(name, times))
    ratio = figures["whole transform"] / figures["band of rows"]
    print(f"  the band takes 1/{ratio:.1f} of the whole transform's time\n")


def tf_figures(n: int) -> None:
    """Print a tick's two lookups (the laser and the map in odom) from the published
    transforms: walked on floats against a TfBuffer built over them (as before)."""
    pub = Published(LaserSpec(pose=(0.1, 0.0, 0.2)))
    for k in range(3):
        t = 1_000_000_000 + k * 50_000_000
        pub.odometry(t, np.array([0.01 * k, 0.002 * k, 0.03 * k]), np.zeros(3))
        pub.map_to_odom(t, np.array([1.0, 2.0, 0.5 + 1e-9 * k]))

    def walked() -> None:
        pub.lookup(pub.laser.frame_id, t)
        pub.lookup(MAP, t)

    def buffer() -> None:
        tf = pub.tf()
        tf.lookup("odom", pub.laser.frame_id, t)
        pub.tf().lookup("odom", MAP, t)

    figures = {}
    for name, call in (("walked", walked), ("TfBuffer", buffer)):
        times = _times_ms(call, n)
        figures[name] = statistics.median(times)
        print("two tf lookups, " + _figures(name, times))
    print(f"  walking takes 1/{figures['TfBuffer'] / figures['walked']:.1f} of the buffer's time\n")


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
