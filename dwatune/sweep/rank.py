"""The end of a sweep, from its results alone: ranking by an objective, Pareto fronts, and how
much each swept key moves each metric (sensitivity)."""

from __future__ import annotations

import ast
import difflib
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from dwatune.errors import UsageError

_FUNCS = {"abs": np.abs, "sqrt": np.sqrt, "log": np.log, "exp": np.exp}
_NODES = (
    ast.Expression,
    ast.BinOp,
    ast.UnaryOp,
    ast.Name,
    ast.Load,
    ast.Constant,
    ast.Call,
    ast.operator,
    ast.unaryop,
)
#: Metrics the sensitivity table and the Pareto fronts use.
SENSITIVITY_METRICS = (
    "predicted_collisions",
    "no_valid_share",
    "agreement_rmse",
    "min_clearance_m",
    "plan_ms_mean",
)
PARETO_PAIRS = (
    ("predicted_collisions", "agreement_rmse"),
    ("predicted_collisions", "plan_ms_mean"),
)


def parse_objective(text: str, metrics: Sequence[str]) -> list[str]:
    """The objective's terms (comma-separated expressions over metric names, each lower is
    better, compared in order). Raises UsageError naming an unknown metric (and the nearest)."""
    terms = [t.strip() for t in text.split(",") if t.strip()]
    if not terms:
        raise UsageError("--objective is empty: give expressions over metric names")
    for term in terms:
        try:
            tree = ast.parse(term, mode="eval")
        except SyntaxError:
            example = "predicted_collisions + 10 * no_valid_share"
            msg = f"--objective {term!r}: not an expression (e.g. {example})"
            raise UsageError(msg) from None
        for node in ast.walk(tree):
            if not isinstance(node, _NODES) or (
                isinstance(node, ast.Call)
                and not (isinstance(node.func, ast.Name) and node.func.id in _FUNCS)
            ):
                msg = f"--objective {term!r}: only arithmetic and {', '.join(_FUNCS)} are allowed"
                raise UsageError(msg)
            if isinstance(node, ast.Name) and node.id not in _FUNCS and node.id not in metrics:
                near = difflib.get_close_matches(node.id, list(metrics), n=1)
                hint = f" (did you mean {near[0]}?)" if near else ""
                msg = f"--objective {term!r}: no metric {node.id!r}{hint}"
                raise UsageError(msg)
    return terms


def evaluate(term: str, rows: pd.DataFrame) -> np.ndarray:
    """``term`` per row; a run that failed, or lacks a value, is the worst (+inf)."""
    names = {n.id for n in ast.walk(ast.parse(term, mode="eval")) if isinstance(n, ast.Name)}
    env: dict[str, Any] = dict(_FUNCS)
    for name in names - set(_FUNCS):
        env[name] = pd.to_numeric(rows[name], errors="coerce").to_numpy(dtype=float)
    with np.errstate(all="ignore"):
        value = np.broadcast_to(
            np.asarray(
                eval(compile(term, "<objective>", "eval"), {"__builtins__": {}}, env), float
            ),
            (len(rows),),
        ).copy()
    value[~np.isfinite(value) | (rows["status"] != "ok").to_numpy()] = math.inf
    return value


def rank(results: pd.DataFrame, terms: Sequence[str], keys: Sequence[str]) -> pd.DataFrame:
    """One row per configuration, best first: each term's mean and worst over recordings.

    Ranked by the terms' means in order (then the worst cases, then the configuration id).
    """
    table = results.copy()
    cols = []
    for i, term in enumerate(terms):
        table[f"_t{i}"] = evaluate(term, table)
        cols.append(f"_t{i}")
    table["_ok"] = table["status"] == "ok"
    group = table.groupby("config", sort=True)
    first = group.first()
    out = pd.DataFrame(index=first.index)
    out["planner"] = first["planner"]
    for key in keys:
        if key in first:
            out[key] = first[key]
    for i, term in enumerate(terms):
        out[f"{term} (mean)"] = group[cols[i]].mean()
        out[f"{term} (worst)"] = group[cols[i]].max()
    out["ok"] = group["_ok"].sum().astype(int)
    out["runs"] = group.size()
    order = [f"{t} (mean)" for t in terms] + [f"{t} (worst)" for t in terms]
    out = out.reset_index().sort_values([*order, "config"], kind="stable")
    out.insert(0, "rank", range(1, len(out) + 1))
    return out.reset_index(drop=True)


def pareto_front(points: np.ndarray) -> np.ndarray:
    """Indices of the points (rows, every column lower is better) no other point dominates,
    in the order of the first column then the second."""
    n = points.shape[0]
    keep = []
    for i in range(n):
        if not np.all(np.isfinite(points[i])):
            continue
        others = np.delete(points, i, axis=0)
        dominated = np.any(np.all(others <= points[i], axis=1) & np.any(others < points[i], axis=1))
        if not dominated:
            keep.append(i)
    idx = np.array(keep, dtype=np.intp)
    return idx[np.lexsort(points[idx].T[::-1])] if idx.size else idx


def config_means(results: pd.DataFrame, metrics: Sequence[str]) -> pd.DataFrame:
    """Each configuration's mean of ``metrics`` over its recordings (failed runs left out; a
    configuration with a failed run is dropped)."""
    ok = results.groupby("config")["status"].apply(lambda s: bool((s == "ok").all()))
    good = results[results["config"].isin(ok[ok].index)]
    present = [m for m in metrics if m in good]
    numeric = good[present].apply(pd.to_numeric, errors="coerce")
    means: pd.DataFrame = numeric.groupby(good["config"]).mean()
    return means


def pareto(results: pd.DataFrame, x: str, y: str) -> pd.DataFrame:
    """The configurations on the front of ``x`` against ``y`` (means over recordings)."""
    means = config_means(results, (x, y))
    if x not in means or y not in means:
        return pd.DataFrame(columns=["config", x, y])
    front = pareto_front(means[[x, y]].to_numpy(dtype=float))
    return means.iloc[front].reset_index()


def sensitivity(
    results: pd.DataFrame,
    keys: Sequence[str],
    random: bool,
    metrics: Sequence[str] = SENSITIVITY_METRICS,
) -> pd.DataFrame:
    """For each swept key (rows) and metric (columns): how much the metric moves with it.

    Grids: the main effect, the spread (max - min) of the metric's means per value of the key.
    Random sweeps (and keys of non-numeric values): Spearman's rank correlation over the runs.
    Only successful runs count.
    """
    ok = results[results["status"] == "ok"]
    table = pd.DataFrame(index=list(keys), columns=list(metrics), dtype=float)
    for key in keys:
        if key not in ok:
            continue
        values = ok[key]
        for metric in metrics:
            if metric not in ok:
                continue
            y = pd.to_numeric(ok[metric], errors="coerce")
            usable = values.notna() & y.notna()
            if random and pd.api.types.is_numeric_dtype(values):
                x = values[usable].astype(float)
                if x.nunique() > 1 and y[usable].nunique() > 1:
                    from scipy.stats import spearmanr

                    table.loc[key, metric] = float(spearmanr(x, y[usable]).statistic)
            else:
                means = y[usable].groupby(values[usable]).mean()
                table.loc[key, metric] = (
                    float(means.max() - means.min()) if len(means) else math.nan
                )
    return table
