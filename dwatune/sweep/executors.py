"""Where a sweep's runs execute: local worker processes, or a Dask distributed cluster.

Both call :func:`dwatune.sweep.runner.run_one` and hand each finished row to ``on_row`` in the
calling process, which stores it. A run lost with its worker (the process killed) is run once
more; lost a second time, it becomes an error row.
"""

from __future__ import annotations

import logging
import multiprocessing
from collections import Counter, deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from dwatune.errors import UsageError
from dwatune.sweep.runner import Task, run_one

OnRow = Callable[[Task, dict[str, Any]], None]
LOST_TWICE = "its worker was lost twice during this run (killed, or out of memory)"


def _lost_row(task: Task, why: str) -> dict[str, Any]:
    return {
        "config": task.config,
        "planner": task.planner,
        "recording": task.recording_name,
        **task.values,
        "status": "error",
        "error": why,
        "compute_s": float("nan"),
        "worker": "",
    }


def run_local(tasks: Sequence[Task], jobs: int, on_row: OnRow) -> None:
    """Run ``tasks`` on ``jobs`` spawned processes, at most ``jobs`` in flight (so that a run
    in flight is a run being computed, and a broken pool loses only those)."""
    pending = deque(tasks)
    lost: Counter[str] = Counter()
    context = multiprocessing.get_context("spawn")
    while pending:
        with ProcessPoolExecutor(jobs, mp_context=context) as pool:
            inflight: dict[Future[dict[str, Any]], Task] = {}
            broken = False
            while (pending and not broken) or inflight:
                while pending and not broken and len(inflight) < jobs:
                    task = pending.popleft()
                    try:
                        inflight[pool.submit(run_one, task)] = task
                    except BrokenProcessPool:
                        pending.appendleft(task)
                        broken = True
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for future in done:
                    task = inflight.pop(future)
                    try:
                        row = future.result()
                    except BrokenProcessPool:
                        # A worker died: every run in flight failed with it; a new pool runs
                        # them again (once).
                        broken = True
                        lost[task.run_id] += 1
                        if lost[task.run_id] >= 2:
                            on_row(task, _lost_row(task, LOST_TWICE))
                        else:
                            pending.appendleft(task)
                        continue
                    on_row(task, row)


def run_dask(
    tasks: Sequence[Task], scheduler: str, jobs: int, on_row: OnRow, tag: str = "sweep"
) -> None:
    """Run ``tasks`` on the Dask cluster at ``scheduler`` (``tcp://host:8786``), or on a
    LocalCluster of ``jobs`` single-threaded worker processes for ``local``; ``tag`` makes the
    task keys unique on a shared scheduler.

    The scheduler reschedules a run whose worker died; a LocalCluster allows one such loss per
    run (``distributed.scheduler.allowed-failures`` = 1), then the run is an error row.
    """
    import dask
    from distributed import Client, LocalCluster, as_completed
    from distributed.scheduler import KilledWorker

    # distributed logs every worker's start and stop (and, closing, their lost heartbeats):
    # not the user's business unless it is an error.
    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster: Any = None
    try:
        if scheduler == "local":
            with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
                cluster = LocalCluster(  # type: ignore[no-untyped-call]
                    n_workers=jobs,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                )
            client = Client(cluster)  # type: ignore[no-untyped-call]
        else:
            client = Client(scheduler, timeout="10s")  # type: ignore[no-untyped-call]
    except OSError as err:
        msg = f"--scheduler {scheduler}: cannot reach the Dask scheduler ({err})"
        raise UsageError(msg) from err
    try:
        futures = {
            client.submit(run_one, task, key=f"dwatune-{tag}-{task.run_id}", pure=False): task
            for task in tasks
        }
        for future in as_completed(futures):  # type: ignore[no-untyped-call]
            task = futures.pop(future)
            try:
                row = future.result()
            except KilledWorker:
                row = _lost_row(task, LOST_TWICE)
            on_row(task, row)
            future.release()
    finally:
        client.close()  # type: ignore[no-untyped-call]
        if cluster is not None:
            cluster.close()
