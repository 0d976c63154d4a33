"""The sweep's report as plain text: what ``sweep`` prints at its end and ``sweep-report`` again.

Plain fixed-width tables, never wrapped or cut to a terminal's width.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any

import pandas as pd

from dwatune.sweep.plan import DEFAULT_OBJECTIVE
from dwatune.sweep.rank import (
    PARETO_PAIRS,
    SENSITIVITY_METRICS,
    pareto,
    parse_objective,
    rank,
    sensitivity,
)


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.4g}"
    return str(value)


def text_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Columns padded to their widest cell; numbers right-aligned."""
    cells = [[_cell(v) for v in row] for row in rows]
    widths = [max([len(h), *(len(r[i]) for r in cells)]) for i, h in enumerate(headers)]
    numeric = [
        all(isinstance(row[i], numbers.Real) and not isinstance(row[i], bool) for row in rows)
        for i in range(len(headers))
    ]

    def line(values: Sequence[str]) -> str:
        parts = [
            v.rjust(w) if num else v.ljust(w)
            for v, w, num in zip(values, widths, numeric, strict=True)
        ]
        return "  ".join(parts).rstrip()

    return "\n".join([line(headers), line(["-" * w for w in widths]), *(line(r) for r in cells)])


def short_names(keys: Sequence[str]) -> dict[str, str]:
    """Each key by its last part (``sim_time``) where that is unique, else in full."""
    tails = [k.rsplit(".", 1)[-1] for k in keys]
    return {k: t if tails.count(t) == 1 else k for k, t in zip(keys, tails, strict=True)}


def means_over(manifest: dict[str, Any]) -> str:
    """What a sweep's runs differ in besides the configuration: "worlds" or "recordings"."""
    return "worlds" if manifest.get("definition", {}).get("scenarios") else "recordings"


def _records(frame: pd.DataFrame, cols: Sequence[str]) -> list[list[Any]]:
    return [[row[c] for c in cols] for row in frame[list(cols)].to_dict("records")]


def report(results: pd.DataFrame, manifest: dict[str, Any], top: int = 10) -> str:
    """The ranked table, the Pareto fronts and the sensitivity table of a sweep's results."""
    if results.empty:
        return "no finished runs yet"
    definition = manifest.get("definition", {})
    keys = [a["key"] for a in manifest.get("axes", [])]
    names = short_names(keys)
    metrics = [c for c in results.columns if c not in ("planner", "recording", "status", "error")]
    terms = parse_objective(definition.get("objective") or DEFAULT_OBJECTIVE, metrics)
    ok = int((results["status"] == "ok").sum())
    over = means_over(manifest)
    out = [
        f"{len(results)} runs ({ok} ok, {len(results) - ok} failed) of "
        f"{manifest.get('runs', len(results))}, {results['config'].nunique()} configurations "
        f"over {results['recording'].nunique()} {over}"
    ]
    ranked = rank(results, terms, keys)
    shown = ranked.head(top)
    cols = ["rank", "config", "planner", *[k for k in keys if k in shown]]
    cols += [c for c in shown.columns if c.endswith(("(mean)", "(worst)"))] + ["ok", "runs"]
    headers = [names.get(c, c) for c in cols]
    out += ["", f"best configurations (objective: {', '.join(terms)}; lower is better)"]
    out.append(text_table(headers, _records(shown, cols)))
    # A scenario sweep's manifest names its own metrics (dwatune.sweep.scenarios).
    shown_metrics = manifest.get("sensitivity_metrics", SENSITIVITY_METRICS)
    for x, y in manifest.get("pareto_pairs", PARETO_PAIRS):
        front = pareto(results, x, y)
        if front.empty:
            continue
        out += ["", f"Pareto front: {x} against {y} (means over {over})"]
        front = front.merge(ranked[["config", *[k for k in keys if k in ranked]]], on="config")
        fcols = ["config", *[k for k in keys if k in front], x, y]
        out.append(text_table([names.get(c, c) for c in fcols], _records(front, fcols)))
    if keys:
        random = definition.get("random") is not None
        table = sensitivity(results, keys, random, shown_metrics)
        how = (
            "Spearman rank correlation" if random else "main effect: spread of the per-value means"
        )
        out += ["", f"sensitivity ({how})"]
        rows = [[names[k], *(table.loc[k, m] for m in shown_metrics)] for k in keys]
        out.append(text_table(["key", *shown_metrics], rows))
    failed = results[results["status"] != "ok"]
    if len(failed):
        out += ["", "failed runs"]
        out.append(
            text_table(
                ["config", "recording", "error"], _records(failed, ["config", "recording", "error"])
            )
        )
    return "\n".join(out)
