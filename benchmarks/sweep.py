"""Sweep throughput: configurations per second on 1 and 2 local workers, the cost of a run
inside a sweep against its planning time, Dask LocalCluster against local processes, peak
memory per worker against the number of configurations, and where a worker's start-up goes.

A grid of ``dwa`` over sim_time x vx_samples on the shipped door recording (``--from``/``--to``
span, default 2 to 14 s: about 240 ticks, a second or more a run on an idle core, as issue 13's
Dask target asks; 2 to 7 s took half a second), each sweep as the CLI runs it: workers started
once the cheap checks pass (they start up while the recording is checked), the sweep planned,
run and the workers closed, all in the wall time. Targets (issue 13): scaling >= 1.8 on 2
cores; a run within 1.2x its planning time; Dask overhead < 10 %; flat memory. Every figure is
the median of ``--repeat`` sweeps; per-run figures give median, p90 and worst; ``compute_s`` is
a run's wall time inside its worker, ``cpu_s`` its worker process's CPU time meanwhile (its
other threads' included). First, one run at a time in turn in a local worker, a worker of the
sweep's LocalCluster and one of distributed's default settings: what a run costs inside each,
free of the other worker's competition. Besides the whole sweep, the steady state (each
worker's runs after its first, which carries the start-up) and the start-up itself (from the
sweep's start to a worker's first row, less that run's own compute time) are printed apart, and
the start-up's phases measured in one fresh worker process. All ratios are of figures measured
in this process, so a loaded machine slows both sides. Run::

    .venv/bin/python benchmarks/sweep.py [--repeat 3] [--from 2 --to 14] [--sim 4 --vx 4]
"""

from __future__ import annotations

import argparse
import itertools
import logging
import multiprocessing
import os
import resource
import statistics
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from dwatune.replay import ReplayOptions
from dwatune.sweep import PlannerChoice, SweepSpec, plan_sweep, read_results, run_sweep
from dwatune.sweep.executors import LOCAL_CLUSTER_CONFIG, DaskWorkers, LocalWorkers, dask_run
from dwatune.sweep.runner import Task, run_one
from dwatune.sweep.session import start_workers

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


class Sweep:
    """One whole sweep as the CLI runs it: its wall time, results and each row's finish time."""

    def __init__(self, sweep_spec: SweepSpec, jobs: int, scheduler: str | None = None) -> None:
        self.finished: list[tuple[float, str, int]] = []
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "s"
            self.t0 = time.perf_counter()
            started: list[Any] = []
            try:
                sweep = plan_sweep(
                    sweep_spec,
                    before_open=lambda: started.append(start_workers(sweep_spec, jobs, scheduler)),
                )
                run_sweep(sweep, out, jobs, scheduler, on_row=self._row, workers=started[0])
            finally:
                for workers in started:
                    workers.close()
            self.wall = time.perf_counter() - self.t0
            self.results = read_results(out)

    def _row(self, row: dict[str, Any]) -> None:
        self.finished.append((time.perf_counter(), str(row["worker"]), int(row["config"])))

    def per_worker(self) -> dict[str, list[tuple[float, int]]]:
        """Each worker's rows in finishing order: (finish time since the start, config)."""
        out: dict[str, list[tuple[float, int]]] = defaultdict(list)
        for t, worker, config in self.finished:
            out[worker].append((t - self.t0, config))
        return out

    def steady_rate(self) -> float:
        """Configurations per second after each worker's first run (the sum of the workers'
        rates from their first row to their last)."""
        rate = 0.0
        for rows in self.per_worker().values():
            if len(rows) > 1:
                rate += (len(rows) - 1) / (rows[-1][0] - rows[0][0])
        return rate

    def start_up(self) -> list[float]:
        """Per worker: seconds from the sweep's start to its first row, less that run's own
        compute time (what the worker spent starting, importing and preparing)."""
        compute = dict(zip(self.results["config"], self.results["compute_s"], strict=True))
        return [rows[0][0] - compute[rows[0][1]] for rows in self.per_worker().values()]

    def ratios(self, steady: bool) -> list[float]:
        """Each run's compute time over its planning time (``steady``: not workers' first)."""
        firsts = {rows[0][1] for rows in self.per_worker().values()}
        r = self.results
        if steady:
            r = r[~r["config"].isin(firsts)]
        planning_s = r["plan_ms_mean"] * r["ticks"] / 1e3
        return (r["compute_s"] / planning_s).tolist()


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def worker_memory(sweep_spec: SweepSpec) -> float:
    """Peak RSS (MB, the largest over 2 fresh Dask workers) after the sweep."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        cluster = LocalCluster(
            n_workers=2, threads_per_worker=1, dashboard_address=None, silence_logs=logging.ERROR
        )
    client = Client(cluster)
    try:
        Sweep(sweep_spec, 2, cluster.scheduler_address)
        return max(client.run(_peak_rss_mb).values())
    finally:
        client.close()
        cluster.close()


def _phases(t0: float, options: ReplayOptions, out: Any) -> None:
    """In a fresh process: seconds of each start-up phase of a worker, sent to ``out``; the
    first is from ``t0`` (the parent's spawn: perf_counter is the system's monotonic clock)
    to here, the interpreter's start and the imports (this module imports the runner)."""
    from dwatune.sweep import runner

    t = [t0, time.perf_counter()]
    task = plan_sweep(spec(1, 1, options)).tasks[0]
    t.append(time.perf_counter())
    runner.planner_class(task.planner)
    t.append(time.perf_counter())
    profile = runner.task_profile(task)
    runner._prepared(task, profile)
    t.append(time.perf_counter())
    runner.warm(task)
    t.append(time.perf_counter())
    first = runner.run_one(task)
    t.append(time.perf_counter())
    second = runner.run_one(task)
    t.append(time.perf_counter())
    planning = first["plan_ms_mean"] * first["ticks"] / 1e3
    out.send([b - a for a, b in itertools.pairwise(t)] + [planning, second["compute_s"]])


def phases(options: ReplayOptions) -> list[float]:
    """The start-up phases of one fresh spawned worker (:func:`_phases`), and its spawn."""
    context = multiprocessing.get_context("spawn")
    parent, child = context.Pipe()
    t0 = time.perf_counter()
    process = context.Process(target=_phases, args=(t0, options, child))
    process.start()
    got: list[float] = parent.recv()
    process.join()
    return [time.perf_counter() - t0, *got]


def one_run_each(options: ReplayOptions, repeat: int) -> dict[str, list[dict[str, Any]]]:
    """The rows of the same runs, one at a time and in turn (so that the machine's load falls
    on all alike), in a local worker process, a worker of the sweep's LocalCluster (its
    settings, ``dask_run``) and a worker of a LocalCluster of distributed's default settings
    (``run_one`` as submitted before): a run's wall and CPU time inside each, its first run
    on each left out."""
    from distributed import Client, LocalCluster

    tasks = plan_sweep(spec(2, 2, options)).tasks
    local = LocalWorkers(1)
    ours = DaskWorkers("local", 1)
    ours.ready()
    had_trim = "MALLOC_TRIM_THRESHOLD_" in os.environ
    # Started last: its nanny puts MALLOC_TRIM_THRESHOLD_ in this process's environment.
    default = LocalCluster(
        n_workers=1, threads_per_worker=1, dashboard_address=None, silence_logs=logging.ERROR
    )
    if not had_trim:
        os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    client = Client(default)
    rows: dict[str, list[dict[str, Any]]] = {"local": [], "dask": [], "dask defaults": []}

    def in_local(task: Task) -> dict[str, Any]:
        got: list[dict[str, Any]] = []
        local.run([task], lambda _, row: got.append(row))
        return got[0]

    try:
        for i in range(repeat + 1):
            for task in tasks:
                for name, row in (
                    ("local", in_local(task)),
                    ("dask", ours.ready().submit(dask_run, task, pure=False).result()),
                    ("dask defaults", client.submit(run_one, task, pure=False).result()),
                ):
                    if i or task is not tasks[0]:
                        rows[name].append(row)
    finally:
        client.close()
        default.close()
        ours.close()
        local.close()
    return rows


def spread(values: list[float]) -> str:
    a = np.asarray(values, dtype=float)
    return f"median {np.median(a):.2f}, p90 {np.percentile(a, 90):.2f}, worst {a.max():.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--from", dest="start", type=float, default=2.0)
    parser.add_argument("--to", dest="end", type=float, default=14.0)
    parser.add_argument("--sim", type=int, default=4, help="sim_time values of the grid")
    parser.add_argument("--vx", type=int, default=4, help="vx_samples values of the grid")
    args = parser.parse_args()
    # distributed logs its workers' heartbeats failing as a cluster closes: not a result.
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    options = ReplayOptions(args.start, args.end)
    grid = spec(args.sim, args.vx, options)
    n = len(plan_sweep(grid).tasks)
    print(f"grid: {n} configurations of dwa over door_ridgeback.bag {args.start:g}-{args.end:g} s")
    load = os.getloadavg()[0]
    print(f"load average at the start {load:.1f} on {os.cpu_count()} cores (shared machine)")
    # Warm the numba cache (compiled once per checkout, loaded by every worker afterwards).
    Sweep(spec(1, 1, options), 1)
    p = phases(options)
    print(
        f"a worker's start-up, one fresh process: spawn to the end {p[0]:.2f} s, spawn and "
        f"imports {p[1]:.2f}, checking the sweep (parent's work) {p[2]:.2f}, planner load "
        f"{p[3]:.2f}, open + prepare the recording {p[4]:.2f}, kernels warmed {p[5]:.2f}, "
        f"first run {p[6]:.2f} (planning {p[8]:.2f}), second run {p[7]:.2f} (compute {p[9]:.2f})"
    )
    each = one_run_each(options, args.repeat)
    local = each["local"]
    print(f"one run at a time, in turn ({len(local)} runs each, the first left out):")
    for name, rows in each.items():
        wall = [r["compute_s"] for r in rows]
        cpu = [r["cpu_s"] for r in rows]
        print(f"  {name:13s}: wall {spread(wall)} s; CPU {spread(cpu)} s")
        if name != "local":
            for what in ("compute_s", "cpu_s"):
                ratio = [r[what] / b[what] for r, b in zip(rows, local, strict=True)]
                print(f"  {'':13s}  {what} / local's {spread(ratio)}")
    cases = (("1 local", 1, None), ("2 local", 2, None), ("2 dask", 2, "local"))
    walls: dict[str, list[float]] = {k: [] for k, _, _ in cases}
    steady: dict[str, list[float]] = {k: [] for k in walls}
    starts: dict[str, list[float]] = {k: [] for k in walls}
    runs: dict[str, list[float]] = {k: [] for k in walls}
    cpus: dict[str, list[float]] = {k: [] for k in walls}
    ratios: list[float] = []
    steady_ratios: list[float] = []
    for _ in range(args.repeat):
        for name, jobs, scheduler in cases:
            s = Sweep(grid, jobs, scheduler)
            walls[name].append(s.wall)
            steady[name].append(s.steady_rate())
            starts[name] += s.start_up()
            runs[name] += s.results["compute_s"].tolist()
            cpus[name] += s.results["cpu_s"].tolist()
            if name == "1 local":
                ratios += s.ratios(steady=False)
                steady_ratios += s.ratios(steady=True)
    rate = {k: n / statistics.median(v) for k, v in walls.items()}
    flow = {k: statistics.median(v) for k, v in steady.items()}
    for k, v in walls.items():
        print(f"{k:8s}: {rate[k]:.3f} configurations/s (sweep wall {spread(v)} s)")
        print(f"          steady state {flow[k]:.3f} configurations/s (after each worker's first)")
        print(f"          start-up per worker {spread(starts[k])} s")
        print(f"          one run's compute_s: {spread(runs[k])} s")
        print(f"          one run's cpu_s: {spread(cpus[k])} s")
    print(
        f"scaling 2 vs 1 local workers: {rate['2 local'] / rate['1 local']:.2f} whole sweep, "
        f"{flow['2 local'] / flow['1 local']:.2f} steady state (target >= 1.8)"
    )
    overhead = statistics.median(walls["2 dask"]) / statistics.median(walls["2 local"]) - 1.0
    steady_overhead = flow["2 local"] / flow["2 dask"] - 1.0
    print(
        f"Dask LocalCluster vs local processes: {100 * overhead:+.1f} % wall, "
        f"{100 * steady_overhead:+.1f} % steady state (target < 10 %)"
    )
    print(f"run inside a sweep / its planning time: {spread(ratios)} (target <= 1.2)")
    print(f"  the same after each worker's first run: {spread(steady_ratios)}")
    for grid_size in ((1, 4), (4, 4)):
        sub = spec(*grid_size, options)
        count = len(plan_sweep(sub).tasks)
        print(f"peak RSS per worker, {count:2d} configurations: {worker_memory(sub):.0f} MB")
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
