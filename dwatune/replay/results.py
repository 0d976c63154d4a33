"""Run folders: what a replay writes, and reading it back for plots and reports.

A folder holds ``ticks.parquet`` (one row per tick; ``ticks.csv`` on request), ``summary.json``
and ``manifest.json`` (dwatune version, command line, resolved profile, recordings and their
sha256). Everything downstream reads these files; nothing re-runs the replay.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from dwatune import __version__
from dwatune.errors import UsageError
from dwatune.profiles import Profile
from dwatune.recording.identity import RecordingFiles

TICKS = "ticks.parquet"
SUMMARY = "summary.json"
MANIFEST = "manifest.json"


@dataclass(frozen=True, slots=True)
class RunFiles:
    """A run folder read back."""

    path: Path
    ticks: pd.DataFrame
    summary: dict[str, Any]
    manifest: dict[str, Any]


def profile_dict(profile: Profile[Any]) -> dict[str, Any]:
    """The resolved profile: every parameter's value and where it came from."""
    return {e.name: {"value": e.value, "source": e.source, "unit": e.unit} for e in profile.entries}


def build_manifest(
    files: RecordingFiles,
    planner: str,
    profile: Profile[Any],
    options: dict[str, Any],
    argv: Sequence[str] | None = None,
) -> dict[str, Any]:
    """The manifest of a run: enough to know exactly what produced it."""
    return {
        "dwatune_version": __version__,
        "command_line": list(sys.argv if argv is None else argv),
        "planner": planner,
        "options": options,
        "profile": profile_dict(profile),
        "profile_warnings": list(profile.warnings),
        "recordings": [f.as_dict() for f in files.files],
    }


def _json(path: Path, data: dict[str, Any]) -> None:
    path.write_text(json.dumps(data, indent=2, default=str) + "\n")


def write_run(
    out: Path,
    ticks: pd.DataFrame,
    summary: dict[str, Any],
    manifest: dict[str, Any],
    csv: bool = False,
) -> list[Path]:
    """Write a run folder (created if needed); return the files written.

    Raises UsageError when the folder cannot be written.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
        written = [out / TICKS, out / SUMMARY, out / MANIFEST]
        ticks.to_parquet(out / TICKS, index=False)
        _json(out / SUMMARY, summary)
        _json(out / MANIFEST, manifest)
        if csv:
            ticks.to_csv(out / "ticks.csv", index=False)
            written.append(out / "ticks.csv")
    except OSError as err:
        msg = f"cannot write results to {out}: {err.strerror or err}"
        raise UsageError(msg) from err
    return written


def read_run(path: Path) -> RunFiles:
    """Read a run folder back. Raises UsageError naming the missing or unreadable file."""
    if not path.is_dir():
        what = "is a file" if path.exists() else "does not exist"
        msg = f"{path} {what}: expected a folder written by `dwatune replay --out`"
        raise UsageError(msg)
    missing = [name for name in (TICKS, SUMMARY, MANIFEST) if not (path / name).is_file()]
    if missing:
        msg = (
            f"{path} is not a replay folder (written by `dwatune replay --out`): "
            f"{', '.join(missing)} missing"
        )
        raise UsageError(msg)
    try:
        ticks = pd.read_parquet(path / TICKS)
        summary = json.loads((path / SUMMARY).read_text())
        manifest = json.loads((path / MANIFEST).read_text())
    except (OSError, ValueError) as err:
        msg = f"cannot read the replay folder {path}: {err}"
        raise UsageError(msg) from err
    return RunFiles(path, ticks, summary, manifest)
