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
from dwatune.sweep.executors import run_dask, run_local
from dwatune.sweep.plan import Sweep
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


def run_sweep(
    sweep: Sweep,
    out: Path,
    jobs: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    keep_ticks: bool = False,
) -> Outcome:
    """Run every run of ``sweep`` not yet in ``out`` (``resume``) and store each as it finishes.

    ``scheduler`` is a Dask address or ``local`` (a LocalCluster of ``jobs`` workers); else
    ``jobs`` local processes. ``on_start(pending, skipped)`` is called once before the first run,
    ``on_row`` with each stored row; ``keep_ticks`` keeps each run's per-tick table too. A run
    interrupted by Ctrl-C in its worker is not stored (``--resume`` runs it again). Raises
    UsageError for a folder of another sweep.
    """
    workers = jobs or default_jobs()
    if workers < 1:
        msg = f"--jobs {jobs}: expected at least 1"
        raise UsageError(msg)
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

    try:
        if not tasks:
            pass
        elif scheduler:
            run_dask(tasks, scheduler, workers, keep, tag=store.session)
        else:
            run_local(tasks, min(workers, len(tasks)), keep)
    finally:
        store.merge()
    return Outcome(ran, failed, len(sweep.tasks) - len(tasks), time.perf_counter() - t0)
