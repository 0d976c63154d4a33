"""Running a checked sweep into its folder: the runs not yet finished, on the chosen executor."""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dwatune.errors import UsageError
from dwatune.sweep.executors import Workers, start
from dwatune.sweep.plan import Sweep, SweepSpec
from dwatune.sweep.runner import Task
from dwatune.sweep.store import Store

#: How often (s) ``results.parquet`` is rewritten from the parts while runs finish.
MERGE_EVERY_S = 5.0


@dataclass(frozen=True, slots=True)
class Outcome:
    """What one invocation did: runs finished now, of them failed, and skipped as done."""

    ran: int
    failed: int
    skipped: int
    seconds: float


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def pending_tasks(sweep: Sweep, done: set[str]) -> list[Task]:
    """The sweep's runs not in ``done`` (run ids), in order."""
    return [t for t in sweep.tasks if t.run_id not in done]


def _spread(firsts: list[Task], jobs: int) -> list[Task]:
    """``jobs`` warm-up hints: the recordings in turn."""
    return [firsts[i % len(firsts)] for i in range(jobs)] if firsts else []


def spec_hints(spec: SweepSpec, jobs: int) -> list[Task]:
    """What ``jobs`` workers can prepare before ``spec`` is checked: its recordings in turn,
    with the first planner's base profile (unchecked: a worker keeps an error for the runs)."""
    if not spec.planners:
        return []
    p = spec.planners[0]
    firsts = [
        Task(-1, p.name, p.profiles, spec.sets, paths, "", spec.options)
        for paths in spec.recordings
    ]
    return _spread(firsts, jobs)


def start_workers(
    spec: SweepSpec, jobs: int | None = None, scheduler: str | None = None
) -> Workers:
    """Start the workers a sweep of ``spec`` will run on, before it is checked (``plan_sweep``)
    so that their start-up overlaps the checks; pass them to :func:`run_sweep`, and close them.
    Raises UsageError for fewer than one job."""
    workers = _jobs(jobs)
    return start(workers, scheduler, spec_hints(spec, workers))


def _jobs(jobs: int | None) -> int:
    workers = jobs or default_jobs()
    if workers < 1:
        msg = f"--jobs {jobs}: expected at least 1"
        raise UsageError(msg)
    return workers


def run_sweep(
    sweep: Sweep,
    out: Path,
    jobs: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    keep_ticks: bool = False,
    workers: Workers | None = None,
) -> Outcome:
    """Run every run of ``sweep`` not yet in ``out`` (``resume``) and store each as it finishes.

    ``scheduler`` is a Dask address or ``local`` (a LocalCluster of ``jobs`` workers); else
    ``jobs`` local processes. ``on_start(pending, skipped)`` is called once before the first run,
    ``on_row`` with each stored row; ``keep_ticks`` keeps each run's per-tick table too. A run
    interrupted by Ctrl-C in its worker is not stored (``--resume`` runs it again). ``workers``
    started by :func:`start_workers` are used (and left open), else this starts its own (and
    closes them). Raises UsageError for a folder of another sweep.
    """
    count = _jobs(jobs)
    store = Store(out)
    done = store.create(sweep.manifest, resume)
    tasks = pending_tasks(sweep, done)
    if keep_ticks:
        tasks = [dataclasses.replace(t, keep_ticks=True) for t in tasks]
    if on_start is not None:
        on_start(len(tasks), len(sweep.tasks) - len(tasks))
    t0 = time.perf_counter()
    ran = failed = 0

    def keep(task: Task, row: dict[str, Any]) -> None:
        nonlocal ran, failed
        if row.get("status") == "interrupted":
            return
        store.add(task.run_id, row)
        ran += 1
        failed += row.get("status") != "ok"
        store.merge(MERGE_EVERY_S)
        if on_row is not None:
            on_row(row)

    own = None
    try:
        if tasks:
            if workers is None:
                firsts: dict[Any, Task] = {}
                for t in tasks:
                    firsts.setdefault(t.inputs_key, t)
                count = count if scheduler else min(count, len(tasks))
                workers = own = start(count, scheduler, _spread(list(firsts.values()), count))
            workers.run(tasks, keep, tag=store.session)
    finally:
        if own is not None:
            own.close()
        store.merge()
    return Outcome(ran, failed, len(sweep.tasks) - len(tasks), time.perf_counter() - t0)
