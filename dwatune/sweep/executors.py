"""Where a sweep's runs execute: local worker processes, or a Dask distributed cluster.

Both call :func:`dwatune.sweep.runner.run_one` and hand each finished row to ``on_row`` in the
calling process, which stores it. Both start before the sweep is checked (:func:`start`), so
that the workers' start-up (process spawn, imports, a first recording prepared from the
``warm`` hints) overlaps the checking; and both send a worker the runs of the recordings it has
prepared first (:class:`Assigner`). A run lost with its worker (the process killed) is run once
more; lost a second time, it becomes an error row.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import multiprocessing
import os
import sys
import threading
from collections import Counter, deque
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

from dwatune.errors import UsageError
from dwatune.sweep import runner
from dwatune.sweep.runner import KEEP_PREPARED, Task

OnRow = Callable[[Task, dict[str, Any]], None]
LOST_TWICE = "its worker was lost twice during this run (killed, or out of memory)"
Key = tuple[tuple[str, ...], str]


def _lost_row(task: Task, why: str) -> dict[str, Any]:
    return {
        "config": task.config,
        "planner": task.planner,
        "recording": task.recording_name,
        **task.values,
        "status": "error",
        "error": why,
        "compute_s": float("nan"),
        "prepare_s": float("nan"),
        "cpu_s": float("nan"),
        "worker": "",
    }


class Assigner:
    """The runs not yet sent, by prepared inputs; :meth:`next_for` picks a worker's next run:
    one on inputs it holds, else inputs no worker holds, else those most runs are left of per
    holder (so a recording is prepared on a second worker only when that saves time)."""

    def __init__(self, tasks: Sequence[Task]) -> None:
        self.left: dict[Key, deque[Task]] = {}
        for task in tasks:
            self.left.setdefault(task.inputs_key, deque()).append(task)
        self.holds: dict[Any, list[Key]] = {}

    def again(self, task: Task) -> None:
        """Send ``task`` again (first among its inputs' runs)."""
        self.left.setdefault(task.inputs_key, deque()).appendleft(task)

    def held(self, worker: Any, key: Key) -> None:
        """``worker`` has (or is preparing) ``key``'s inputs; it keeps the latest few."""
        keys = [k for k in self.holds.get(worker, []) if k != key]
        self.holds[worker] = [*keys, key][-KEEP_PREPARED:]

    def forget(self, worker: Any) -> None:
        """``worker`` is gone."""
        self.holds.pop(worker, None)

    def next_for(self, worker: Any) -> Task | None:
        """The run ``worker`` should do next (None when none is left)."""
        mine = [k for k in reversed(self.holds.get(worker, [])) if self.left.get(k)]
        if mine:
            key = mine[0]
        else:
            open_ = [k for k, runs in self.left.items() if runs]
            if not open_:
                return None
            holders = Counter(k for keys in self.holds.values() for k in keys)
            key = min(open_, key=lambda k: (holders[k] > 0, -len(self.left[k]) / (holders[k] + 1)))
        self.held(worker, key)
        return self.left[key].popleft()


def _worker_main(conn: Connection, inherited: Sequence[Connection] = ()) -> None:
    """A local worker: run what the parent sends until it closes the pipe. ``("warm", task)``
    prepares a run's inputs, ``("run", task)`` sends back its row. ``inherited`` are the
    parent's ends of the workers' pipes a forked worker holds copies of: closed, so that the
    parent's closing (or death) ends every worker."""
    for other in inherited:
        other.close()
    try:
        while True:
            kind, task = conn.recv()
            if kind == "warm":
                runner.warm(task)
            else:
                conn.send(runner.run_one(task))
    except (EOFError, OSError, KeyboardInterrupt):
        return  # the parent is gone, or the user pressed Ctrl-C


def _start_method() -> str:
    """``fork`` where it exists and this process runs no other thread (a forked worker starts
    with the modules imported here, and no other thread can hold a lock it inherits), else
    ``spawn`` (a fresh interpreter that imports what it needs)."""
    if threading.active_count() == 1 and "fork" in multiprocessing.get_all_start_methods():
        return "fork"
    return "spawn"


class LocalWorkers:
    """``jobs`` worker processes, started at once (:func:`_start_method`), worker i preparing
    ``hints[i]``'s inputs first; each has one run at a time, so that a run in flight is a run
    being computed and a killed worker loses only its own."""

    def __init__(self, jobs: int, hints: Sequence[Task] = ()) -> None:
        self._context: Any = multiprocessing.get_context(_start_method())
        self._workers: dict[int, tuple[Any, Connection]] = {}
        self._serial = 0
        self._hints: dict[int, Task] = {}
        for i in range(jobs):
            wid = self._spawn()
            if i < len(hints) and self._send(wid, ("warm", hints[i])):
                self._hints[wid] = hints[i]

    def _send(self, wid: int, message: tuple[str, Task]) -> bool:
        """Send ``message`` to worker ``wid``; False when it is dead (it is then replaced)."""
        conn = self._workers[wid][1]
        try:
            conn.send(message)
        except OSError:
            self._bury(wid)
            return False
        return True

    def _bury(self, wid: int) -> int:
        """Forget dead worker ``wid``; a fresh one takes its place (its id returned)."""
        process, conn = self._workers.pop(wid)
        conn.close()
        process.join(timeout=1)
        if process.is_alive():  # alive with a broken pipe: of no use
            process.terminate()
            process.join()
        return self._spawn()

    def _spawn(self) -> int:
        parent, child = self._context.Pipe()
        inherited = []
        if self._context.get_start_method() == "fork":
            inherited = [parent, *(conn for _, conn in self._workers.values())]
        process = self._context.Process(target=_worker_main, args=(child, inherited), daemon=True)
        process.start()
        child.close()
        self._serial += 1
        self._workers[self._serial] = (process, parent)
        return self._serial

    def run(self, tasks: Sequence[Task], on_row: OnRow, tag: str = "sweep") -> None:
        """Run ``tasks``, calling ``on_row`` with each row (``tag`` is for Dask's keys)."""
        assigner = Assigner(tasks)
        for wid, hint in self._hints.items():
            assigner.held(wid, hint.inputs_key)
        busy: dict[int, Task] = {}
        lost: Counter[str] = Counter()

        def feed(wid: int) -> None:
            while (task := assigner.next_for(wid)) is not None:
                if self._send(wid, ("run", task)):
                    busy[wid] = task
                    return
                assigner.forget(wid)
                assigner.again(task)
                wid = self._serial  # the fresh worker that replaced it

        def collect(wid: int) -> None:
            task = busy.pop(wid)
            conn = self._workers[wid][1]
            try:
                row = conn.recv() if conn.poll() else None
            except (EOFError, OSError):
                row = None
            if row is not None:
                on_row(task, row)
                return
            # The worker died with this run: a fresh worker takes its place.
            assigner.forget(wid)
            self._bury(wid)
            lost[task.run_id] += 1
            if lost[task.run_id] >= 2:
                on_row(task, _lost_row(task, LOST_TWICE))
            else:
                assigner.again(task)

        for wid in list(self._workers):
            feed(wid)
        while busy:
            waits: dict[Any, int] = {}
            for wid in busy:
                process, conn = self._workers[wid]
                waits[conn] = waits[process.sentinel] = wid
            for ready in wait(list(waits)):
                if waits[ready] in busy:  # not both its pipe and its death in one wait
                    collect(waits[ready])
            for wid in [w for w in self._workers if w not in busy]:
                feed(wid)

    def close(self) -> None:
        """Stop every worker: closing its pipe ends an idle one at once; one still busy (the
        sweep failed its checks, or was interrupted) is terminated."""
        for _, conn in self._workers.values():
            conn.close()
        for process, _ in self._workers.values():
            process.join(timeout=0.2)
            if process.is_alive():
                process.terminate()
                process.join()
        self._workers.clear()


#: The Dask settings of the LocalCluster of ``--scheduler local``, so that a run in one of its
#: workers costs what it costs in a local worker process.
LOCAL_CLUSTER_CONFIG: dict[str, Any] = {
    "distributed.scheduler.allowed-failures": 1,
    # The nanny would set MALLOC_TRIM_THRESHOLD_ in its workers' environment (and its own):
    # see _allocate_as_local.
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    # Diagnostics no one reads here: the statistical profiler samples the run's stack 100
    # times a second, and the tick, system and memory monitors wake the worker's event loop
    # about 60 times a second, each taking the GIL from the run (together ~15 % of its CPU).
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
    # Workers forked from a server that imported what they need once (_start_forkserver), not
    # fresh interpreters that each import distributed and dwatune (~3.5 s of CPU a worker).
    "distributed.worker.multiprocessing-method": (
        "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    ),
}

#: What the fork server of a LocalCluster imports before it forks any worker.
_PRELOAD = ("distributed", "dwatune.sweep.executors")


def _start_forkserver() -> None:
    """Start multiprocessing's fork server with :data:`_PRELOAD` imported, so that every worker
    a LocalCluster's nanny starts (a killed one's replacement too) begins with them. Started
    here, before distributed asks for it, because distributed would preload its own list
    (without dwatune); a server already running in this process is used as it is."""
    if LOCAL_CLUSTER_CONFIG["distributed.worker.multiprocessing-method"] != "forkserver":
        return
    from multiprocessing import forkserver

    multiprocessing.get_context("forkserver").set_forkserver_preload(list(_PRELOAD))
    forkserver.ensure_running()


# mallopt's parameters (glibc's malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


@functools.cache
def _allocate_as_local() -> None:
    """Have malloc in this (Dask worker) process keep freed memory for reuse as it does by
    default. A Dask nanny starts its workers with MALLOC_TRIM_THRESHOLD_ set, which fixes
    glibc's mmap threshold at 128 kB: every large array a run allocates is then a fresh mmap
    whose pages are faulted in anew (22,000 page faults, a third more CPU, a run). The values
    are the ones glibc's dynamic thresholds grow to."""
    if "MALLOC_TRIM_THRESHOLD_" not in os.environ or not sys.platform.startswith("linux"):
        return
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # a libc without mallopt (musl)
        return
    mallopt(_M_MMAP_THRESHOLD, 32 << 20)
    mallopt(_M_TRIM_THRESHOLD, 64 << 20)


def dask_warm(task: Task) -> float:
    """:func:`runner.warm` in a Dask worker."""
    _allocate_as_local()
    return runner.warm(task)


def dask_run(task: Task) -> dict[str, Any]:
    """:func:`runner.run_one` in a Dask worker."""
    _allocate_as_local()
    return runner.run_one(task)


class DaskWorkers:
    """A client of the Dask cluster at ``scheduler`` (``tcp://host:8786``), or of a
    LocalCluster of ``jobs`` single-threaded worker processes for ``local``, connected in a
    background thread (so that the sweep is checked meanwhile); ``tag`` makes the task keys
    unique on a shared scheduler.

    The scheduler reschedules a run whose worker died; a LocalCluster allows one such loss per
    run (``distributed.scheduler.allowed-failures`` = 1), then the run is an error row.
    """

    def __init__(self, scheduler: str, jobs: int, hints: Sequence[Task] = ()) -> None:
        self.scheduler = scheduler
        self.jobs = jobs
        self.hints = tuple(hints)
        self._warmed: dict[Key, str] = {}
        self._warming: list[Any] = []  # the warm-up futures, kept so that they are not dropped
        self.cluster: Any = None
        self.client: Any = None
        self._config: Any = None  # the dask.config.set of a LocalCluster, undone by close()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._connect, daemon=True)
        self._thread.start()

    def _connect(self) -> None:
        try:
            if self.scheduler == "local":
                _start_forkserver()  # its imports meanwhile this process imports distributed
            import dask
            from distributed import Client, LocalCluster

            # distributed logs every worker's start and stop (and, closing, their lost
            # heartbeats): not the user's business unless it is an error.
            logging.getLogger("distributed").setLevel(logging.ERROR)
            if self.scheduler == "local":
                # Set for as long as the cluster lives: a nanny restarts a killed worker with
                # the configuration of that moment, not of the cluster's start.
                self._config = dask.config.set(LOCAL_CLUSTER_CONFIG)
                self.cluster = LocalCluster(  # type: ignore[no-untyped-call]
                    n_workers=self.jobs,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                )
                self.client = Client(self.cluster)  # type: ignore[no-untyped-call]
            else:
                self.client = Client(self.scheduler, timeout="10s")  # type: ignore[no-untyped-call]
            # Unpickling dask_warm() imports the runner on each worker.
            self._warm()
        except BaseException as err:  # reported in the calling thread by ready()
            self._error = err

    def _warm(self) -> None:
        """Have worker i prepare ``hints[i]``'s inputs (before its first run arrives)."""
        addresses = sorted(self.client.scheduler_info()["workers"])
        for address, hint in zip(addresses, self.hints, strict=False):
            future = self.client.submit(dask_warm, hint, workers=[address], pure=False, priority=10)
            self._warming.append(future)
            self._warmed.setdefault(hint.inputs_key, address)

    def ready(self) -> Any:
        """The connected client. Raises UsageError when the scheduler cannot be reached."""
        self._thread.join()
        if isinstance(self._error, OSError):
            msg = f"--scheduler {self.scheduler}: cannot reach the Dask scheduler ({self._error})"
            raise UsageError(msg) from self._error
        if self._error is not None:
            raise self._error
        return self.client

    def run(self, tasks: Sequence[Task], on_row: OnRow, tag: str = "sweep") -> None:
        """Run ``tasks``; ``on_row`` with each row. When there are at least as many recordings
        as workers, each recording's runs prefer the worker warmed with it (loosely: an idle
        worker may still take them)."""
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        client = self.ready()
        addresses = sorted(client.scheduler_info()["workers"])
        prefer: dict[Key, str] = {}
        keys = list(dict.fromkeys(t.inputs_key for t in tasks))
        if addresses and len(keys) >= len(addresses):
            for i, key in enumerate(keys):
                prefer[key] = self._warmed.get(key, addresses[i % len(addresses)])
        # Runs of one recording together, so that a worker keeps the recording it holds.
        ordered = sorted(tasks, key=lambda t: keys.index(t.inputs_key))
        futures = {}
        for task in ordered:
            where = prefer.get(task.inputs_key)
            future = client.submit(
                dask_run,
                task,
                key=f"dwatune-{tag}-{task.run_id}",
                pure=False,
                workers=[where] if where else None,
                allow_other_workers=bool(where),
            )
            futures[future] = task
        for future in as_completed(futures):  # type: ignore[no-untyped-call]
            task = futures.pop(future)
            try:
                row = future.result()
            except KilledWorker:
                row = _lost_row(task, LOST_TWICE)
            on_row(task, row)
            future.release()

    def close(self) -> None:
        """Close the client (and the LocalCluster this started)."""
        self._thread.join()
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self._config is not None:
            self._config.__exit__(None, None, None)
            self._config = None


Workers = LocalWorkers | DaskWorkers


def start(jobs: int, scheduler: str | None = None, hints: Sequence[Task] = ()) -> Workers:
    """Start the workers of a sweep (:class:`DaskWorkers` for a ``scheduler``, else
    :class:`LocalWorkers`), worker i warmed with ``hints[i]``; they start up while the caller
    goes on."""
    if scheduler:
        return DaskWorkers(scheduler, jobs, hints)
    return LocalWorkers(jobs, hints)
