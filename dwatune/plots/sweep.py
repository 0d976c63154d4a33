"""``plot-sweep``: a metric against one swept key (line, per-recording spread) or two (heatmap,
mean over recordings, cells annotated), the best configuration marked; or a Pareto front.

Drawn from a sweep folder's results alone.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from dwatune.errors import UsageError
from dwatune.sweep.rank import config_means, pareto


def _column(results: pd.DataFrame, name: str, what: str) -> None:
    if name not in results:
        known = ", ".join(c for c in results.columns if c not in ("status", "error"))
        msg = f"{what} {name}: not a column of the results (they have {known})"
        raise UsageError(msg)


def heatmap_table(results: pd.DataFrame, x: str, y: str, metric: str) -> pd.DataFrame:
    """The metric's mean over every successful run at each (y, x) cell: rows y, columns x."""
    ok = results[results["status"] == "ok"]
    values = pd.to_numeric(ok[metric], errors="coerce")
    return values.groupby([ok[y], ok[x]]).mean().unstack(x).sort_index().sort_index(axis=1)


def plot_sweep(
    results: pd.DataFrame,
    x: str,
    metric: str,
    y: str | None = None,
    best: int | None = None,
    over: str = "recordings",
) -> Figure:
    """The figure: a heatmap of ``metric`` over ``x`` and ``y``, or ``metric`` against ``x``
    with each recording's curve and the mean. ``best`` (a configuration id) is marked; ``over``
    names what the means are over ("worlds" for a scenario sweep).

    Raises UsageError for a key or metric that is not a column of ``results``.
    """
    for name, what in ((x, "--x"), (metric, "--metric"), *(((y, "--y"),) if y else ())):
        _column(results, name, what)
    # A Figure outside pyplot: nothing global holds it, so a figure that is not saved is freed.
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.subplots()
    chosen = results[results["config"] == best].iloc[0] if best is not None else None
    if y is not None:
        table = heatmap_table(results, x, y, metric)
        image = ax.imshow(
            table.to_numpy(dtype=float), origin="lower", aspect="auto", cmap="viridis"
        )
        ax.set_xticks(
            range(table.shape[1]),
            [f"{v:g}" if isinstance(v, float) else str(v) for v in table.columns],
        )
        ax.set_yticks(
            range(table.shape[0]),
            [f"{v:g}" if isinstance(v, float) else str(v) for v in table.index],
        )
        for (i, j), value in np.ndenumerate(table.to_numpy(dtype=float)):
            if np.isfinite(value):
                # Dark text on the bright end of viridis, light text elsewhere.
                ink = "k" if float(np.asarray(image.norm(value))) > 0.6 else "w"
                ax.text(j, i, f"{value:.3g}", ha="center", va="center", color=ink, fontsize=9)
        fig.colorbar(image, ax=ax, label=f"{metric} (mean over {over})")
        if chosen is not None and chosen[x] in table.columns and chosen[y] in table.index:
            j = list(table.columns).index(chosen[x])
            i = list(table.index).index(chosen[y])
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2.5))
            ax.plot([], [], "s", mfc="none", mec="red", label=f"best: configuration {best}")
            ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.12))
        ax.set_ylabel(y)
    else:
        ok = results[results["status"] == "ok"]
        values = pd.to_numeric(ok[metric], errors="coerce")
        for name, part in ok.groupby("recording"):
            series = pd.to_numeric(part[metric], errors="coerce").groupby(part[x]).mean()
            ax.plot(series.index, series.to_numpy(), "o-", alpha=0.5, lw=1, label=str(name))
        mean = values.groupby(ok[x]).mean()
        ax.plot(mean.index, mean.to_numpy(), "k-", lw=2.5, label=f"mean over {over}")
        if chosen is not None:
            ax.axvline(chosen[x], color="red", ls="--", label=f"best: configuration {best}")
        ax.legend(fontsize=8)
        ax.set_ylabel(metric)
    ax.set_xlabel(x)
    by = " and ".join(k.rsplit(".", 1)[-1] for k in (x, y) if k)
    ax.set_title(f"{metric} by {by}")
    return fig


def plot_pareto(results: pd.DataFrame, x: str, y: str, over: str = "recordings") -> Figure:
    """Every configuration's means (over ``over``) of ``x`` against ``y``, the Pareto front
    drawn and labelled."""
    for name in (x, y):
        _column(results, name, "--pareto")
    means = config_means(results, (x, y))
    front = pareto(results, x, y)
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.subplots()
    ax.scatter(means[x], means[y], color="0.6", s=18, label="configurations")
    ax.plot(front[x], front[y], "o-", color="tab:red", label="Pareto front")
    for _, row in front.iterrows():
        ax.annotate(
            f"{int(row['config'])}", (row[x], row[y]), textcoords="offset points", xytext=(4, 4)
        )
    ax.set_xlabel(f"{x} (mean over {over})")
    ax.set_ylabel(f"{y} (mean over {over})")
    ax.legend()
    return fig


def save(fig: Figure, target: Path) -> None:
    """Write ``fig`` to ``target``."""
    fig.savefig(target, dpi=110)
