"""A sweep's folder: one part file per finished run, merged into ``results.parquet``.

Each finished run is written as ``runs/<run>.json`` (to a temporary name, then renamed, so a
part is whole or absent: a sweep killed at any moment loses no finished row and leaves none
half-written). ``results.parquet`` is the parts merged, sorted by configuration and recording,
rewritten as runs finish and at the end; :func:`read_results` merges the parts itself, so it is
never behind. ``log.jsonl`` has one line per finished run (session, worker, status): the record
of what ran, and where. ``manifest.json`` holds the sweep's definition and fingerprint. With
``--keep-ticks``, ``ticks/<run>.parquet`` is each run's per-tick table (as ``replay`` writes).
"""

from __future__ import annotations

import json
import math
import os
import time
import uuid
from pathlib import Path
from typing import Any

import pandas as pd

from dwatune.errors import UsageError
from dwatune.sweep.runner import TICKS

MANIFEST = "manifest.json"
RESULTS = "results.parquet"
RUNS = "runs"
LOG = "log.jsonl"
TICK_TABLES = "ticks"
#: Columns that measure time, not behaviour: they differ between two runs of one sweep.
TIMING = (
    "compute_s",
    "prepare_s",
    "cpu_s",
    "plan_ms_mean",
    "plan_ms_p99",
    "costmap_ms_mean",
    "costmap_ms_p99",
)
#: Columns that are not results (where a run happened): in the log, not in the results.
_LOG_ONLY = ("worker",)


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class Store:
    """The folder of one sweep; ``session`` tells this invocation's log lines apart."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.runs = folder / RUNS
        self.session = uuid.uuid4().hex[:12]
        self._merged_at = 0.0

    def create(self, manifest: dict[str, Any], resume: bool) -> set[str]:
        """Start (or with ``resume`` continue) the sweep; return the runs already finished.

        Raises UsageError when the folder holds another sweep (or a sweep and no ``resume``).
        """
        existing = self.manifest()
        if existing is not None:
            if not resume:
                msg = (
                    f"{self.folder} already holds a sweep; add --resume to finish it, "
                    "or choose another --out"
                )
                raise UsageError(msg)
            if existing.get("fingerprint") != manifest["fingerprint"]:
                msg = (
                    f"--resume {self.folder}: that folder holds another sweep (its definition or "
                    "recordings differ from this one's); choose another --out"
                )
                raise UsageError(msg)
        elif resume and self.folder.exists() and any(self.folder.iterdir()):
            msg = f"--resume {self.folder}: no {MANIFEST} there, so it is not a sweep folder"
            raise UsageError(msg)
        try:
            self.runs.mkdir(parents=True, exist_ok=True)
            if existing is None:
                _atomic_write(self.folder / MANIFEST, json.dumps(manifest, indent=2) + "\n")
        except OSError as err:
            msg = f"cannot write the sweep folder {self.folder}: {err.strerror or err}"
            raise UsageError(msg) from err
        return {p.stem for p in self.runs.glob("*.json")}

    def manifest(self) -> dict[str, Any] | None:
        """The folder's manifest, or None when there is none."""
        path = self.folder / MANIFEST
        if not path.exists():
            return None
        try:
            data: dict[str, Any] = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            msg = f"cannot read {path}: {err}"
            raise UsageError(msg) from err
        return data

    def add(self, run_id: str, row: dict[str, Any]) -> None:
        """Keep one finished run: its per-tick table if it has one, its part file, then its
        log line (so a part file means everything of its run is there)."""
        ticks = row.pop(TICKS, None)
        if ticks is not None:
            (self.folder / TICK_TABLES).mkdir(exist_ok=True)
            target = self.folder / TICK_TABLES / f"{run_id}.parquet"
            tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex}.tmp")
            ticks.to_parquet(tmp, index=False)
            os.replace(tmp, target)
        result = {k: _json_safe(v) for k, v in row.items() if k not in _LOG_ONLY}
        _atomic_write(self.runs / f"{run_id}.json", json.dumps(result) + "\n")
        line = {
            "session": self.session,
            "run": run_id,
            "status": row.get("status"),
            "worker": row.get("worker"),
            "compute_s": row.get("compute_s"),
        }
        with (self.folder / LOG).open("a") as fh:
            fh.write(json.dumps(line) + "\n")

    def merge(self, every_s: float = 0.0) -> None:
        """Rewrite ``results.parquet`` from the parts (at most once per ``every_s``)."""
        now = time.monotonic()
        if every_s and now - self._merged_at < every_s:
            return
        self._merged_at = now
        table = read_results(self.folder)
        tmp = self.folder / f".{RESULTS}.{uuid.uuid4().hex}.tmp"
        table.to_parquet(tmp, index=False)
        os.replace(tmp, self.folder / RESULTS)


def read_results(folder: Path) -> pd.DataFrame:
    """Every finished run of the sweep in ``folder``, one row each, sorted by configuration
    and recording. Raises UsageError when ``folder`` is not a sweep folder."""
    if not (folder / MANIFEST).exists():
        msg = f"{folder} is not a sweep folder: {MANIFEST} is missing"
        raise UsageError(msg)
    rows = []
    for part in sorted((folder / RUNS).glob("*.json")):
        try:
            rows.append(json.loads(part.read_text()))
        except (OSError, ValueError) as err:
            msg = f"cannot read the sweep result {part}: {err}"
            raise UsageError(msg) from err
    rows.sort(key=lambda r: (r["config"], r["recording"]))
    return pd.DataFrame(rows)


def read_ticks(folder: Path, config: int, recording_index: int = 0) -> pd.DataFrame:
    """The per-tick table a ``--keep-ticks`` sweep kept for one run. Raises UsageError when
    the sweep did not keep it."""
    path = folder / TICK_TABLES / f"c{config:05d}-r{recording_index:03d}.parquet"
    if not path.exists():
        msg = f"{path} is missing: run the sweep with --keep-ticks to keep per-tick tables"
        raise UsageError(msg)
    return pd.read_parquet(path)


def read_manifest(folder: Path) -> dict[str, Any]:
    """The manifest of the sweep in ``folder``. Raises UsageError when there is none."""
    data = Store(folder).manifest()
    if data is None:
        msg = f"{folder} is not a sweep folder: {MANIFEST} is missing"
        raise UsageError(msg)
    return data


def read_log(folder: Path) -> list[dict[str, Any]]:
    """The log lines of the sweep in ``folder`` (one per finished run, in finishing order)."""
    path = folder / LOG
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
