"""Sweep throughput: configurations per second on 1 and 2 local workers, the cost of a run
inside a sweep against its planning time, Dask LocalCluster against local processes, and peak
memory per worker against the number of configurations.

A grid of ``dwa`` over sim_time x vx_samples on the shipped door recording (``--from``/``--to``
span, default 2 to 5 s: about 60 ticks a run), through :func:`dwatune.sweep.run_sweep` as the
CLI runs it (workers spawned afresh each sweep, so start-up is in the figures). Targets (issue
13): scaling >= 1.8 on 2 cores; a run within 1.2x its planning time; Dask overhead < 10 %; flat
memory. Every figure is the median of ``--repeat`` sweeps; per-run ratios give median, p90 and
worst. Run::

    .venv/bin/python benchmarks/sweep.py [--repeat 3] [--from 2 --to 5]
"""

from __future__ import annotations

import argparse
import logging
import os
import resource
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from dwatune.replay import ReplayOptions
from dwatune.sweep import PlannerChoice, SweepSpec, plan_sweep, read_results, run_sweep

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / "recordings" / "door_ridgeback.bag"
PROFILE = ROOT / "profiles" / "ridgeback_dwa.yaml"


def spec(n_sim: int, n_vx: int, options: ReplayOptions) -> SweepSpec:
    """A grid of ``n_sim`` x ``n_vx`` configurations over the door recording."""
    sims = ",".join(f"{1.0 + 0.25 * i:g}" for i in range(n_sim))
    vxs = ",".join(str(3 + 2 * i) for i in range(n_vx))
    grid = (f"DWAPlannerROS.sim_time={sims}", f"DWAPlannerROS.vx_samples={vxs}")
    return SweepSpec(
        (PlannerChoice("dwa", (str(PROFILE),)),), ((str(BAG),),), grid, options=options
    )


def timed(sweep_spec: SweepSpec, jobs: int, scheduler: str | None = None) -> tuple[float, Any]:
    """Wall time of one whole sweep into a fresh folder, and its results."""
    sweep = plan_sweep(sweep_spec)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_sweep(sweep, Path(tmp) / "s", jobs=jobs, scheduler=scheduler)
        wall = time.perf_counter() - t0
        return wall, read_results(Path(tmp) / "s")


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def worker_memory(sweep_spec: SweepSpec) -> float:
    """Peak RSS (MB, the largest over 2 fresh Dask workers) after the sweep."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        cluster = LocalCluster(
            n_workers=2, threads_per_worker=1, dashboard_address=None, silence_logs=logging.ERROR
        )
    client = Client(cluster)
    try:
        timed(sweep_spec, 2, cluster.scheduler_address)
        return max(client.run(_peak_rss_mb).values())
    finally:
        client.close()
        cluster.close()


def spread(values: list[float]) -> str:
    a = np.asarray(values, dtype=float)
    return f"median {np.median(a):.2f}, p90 {np.percentile(a, 90):.2f}, worst {a.max():.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--from", dest="start", type=float, default=2.0)
    parser.add_argument("--to", dest="end", type=float, default=5.0)
    args = parser.parse_args()
    # distributed logs its workers' heartbeats failing as a cluster closes: not a result.
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    options = ReplayOptions(args.start, args.end)
    grid = spec(2, 4, options)
    n = len(plan_sweep(grid).tasks)
    print(f"grid: {n} configurations of dwa over door_ridgeback.bag {args.start:g}-{args.end:g} s")
    load = os.getloadavg()[0]
    print(f"load average at the start {load:.1f} on {os.cpu_count()} cores (shared machine)")
    # Warm the numba cache (compiled once per checkout, loaded by every worker afterwards).
    timed(spec(1, 1, options), 1)
    walls: dict[str, list[float]] = {"1 local": [], "2 local": [], "2 dask": []}
    runs: dict[str, list[float]] = {k: [] for k in walls}
    ratios: list[float] = []
    for _ in range(args.repeat):
        for name, jobs, scheduler in (
            ("1 local", 1, None),
            ("2 local", 2, None),
            ("2 dask", 2, "local"),
        ):
            wall, results = timed(grid, jobs, scheduler)
            walls[name].append(wall)
            runs[name] += results["compute_s"].tolist()
            if name == "1 local":
                planning_s = results["plan_ms_mean"] * results["ticks"] / 1e3
                ratios += (results["compute_s"] / planning_s).tolist()
    rate = {k: n / statistics.median(v) for k, v in walls.items()}
    for k, v in walls.items():
        print(f"{k:8s}: {rate[k]:.3f} configurations/s (sweep wall {spread(v)} s)")
        print(f"          one run's compute_s: {spread(runs[k])} s")
    print(f"scaling 2 vs 1 local workers: {rate['2 local'] / rate['1 local']:.2f} (target >= 1.8)")
    overhead = statistics.median(walls["2 dask"]) / statistics.median(walls["2 local"]) - 1.0
    print(f"Dask LocalCluster vs local processes: {100 * overhead:+.1f} % wall (target < 10 %)")
    print(f"run inside a sweep / its planning time: {spread(ratios)} (target <= 1.2)")
    for grid_size in ((1, 4), (4, 4)):
        sub = spec(*grid_size, options)
        count = len(plan_sweep(sub).tasks)
        print(f"peak RSS per worker, {count:2d} configurations: {worker_memory(sub):.0f} MB")
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
