"""Golden digests of replay results: every ``ticks.parquet`` column but the timings, hashed.

The digests in ``tests/data/golden_ticks.json`` were made by main's replay loop as it was before
the tick engine (``dwatune.engine``) replaced it (this generator run against main at a5934bb);
``tests/test_engine_golden.py`` checks that every shipped recording through every planner still
gives them. One column changed meaning on purpose: ``samples_collision_free`` no longer counts
skipped samples (``rejected_skipped``, never rolled out); :func:`digests` adds them back, so the
check is still exact against the loop before. Regenerate (only when a change of results is
intended, and say so in the commit) with::

    .venv/bin/python -m tests.golden
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
RECORDINGS = ROOT / "recordings"
SHIPPED = ("door_ridgeback.bag", "door_ridgeback_ros2", "door_ridgeback.mcap")
PLANNERS = ("trajectory", "dwa", "eband", "revisited-dwa")
GOLDEN = Path(__file__).resolve().parent / "data" / "golden_ticks.json"
TIMINGS = frozenset({"costmap_ms", "plan_ms"})


def column_digest(column: pd.Series) -> str:
    """sha256 of a column's dtype and values (numbers as their bytes, the rest as text)."""
    digest = hashlib.sha256(str(column.dtype).encode())
    values = column.to_numpy()
    if values.dtype.kind in "biuf":
        digest.update(np.ascontiguousarray(values).tobytes())
    else:
        digest.update("\0".join(map(str, values)).encode())
    return digest.hexdigest()


def digests(ticks: pd.DataFrame) -> dict[str, str]:
    """Every column's digest but the timings', by name (row count folded into each), with
    ``samples_collision_free`` as the loop before the engine counted it (module docstring)."""
    if "rejected_skipped" in ticks:
        ticks = ticks.assign(
            samples_collision_free=ticks["samples_collision_free"] + ticks["rejected_skipped"]
        )
    return {c: column_digest(ticks[c]) for c in ticks.columns if c not in TIMINGS}


def profile(planner: str) -> Path:
    """The Ridgeback profile shipped for ``planner``."""
    return ROOT / "profiles" / f"ridgeback_{planner}.yaml"


def main() -> None:
    from dwatune.replay import run_replay

    out: dict[str, dict[str, dict[str, str]]] = {}
    for name in SHIPPED:
        for planner in PLANNERS:
            result = run_replay([RECORDINGS / name], planner, [profile(planner)])
            out.setdefault(name, {})[planner] = digests(result.ticks)
    GOLDEN.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
