"""What ``dwatune scenarios`` does once its options are read: run, print, write, draw."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd
from rich.table import Table

from dwatune.cli._common import print_table, stderr, stdout
from dwatune.errors import UsageError
from dwatune.simulate.scenarios import (
    RunOutcome,
    Scenario,
    find_scenarios,
    findings,
    load_scenario,
    run_scenario,
)

COLUMNS = (
    "scenario", "world", "run", "status", "time_s", "path_length_m", "min_clearance_m",
    "recoveries", "min_cmd_vx", "max_speed", "max_ellipse", "backed_into_wall", "passed",
    "reason",
)  # fmt: skip


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value)


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-." else "_" for c in text).strip("_")


def _run_folder(out: Path, o: RunOutcome) -> Path:
    return out / "runs" / _slug(o.scenario) / _slug(o.world) / _slug(o.run)


def _save_run(out: Path, scenario: Scenario, o: RunOutcome) -> None:
    import numpy as np

    from dwatune.simulate.runfolder import write_run

    if o.result is None or o.map is None:
        return
    run = next(r for r in scenario.runs if r.label == o.run)
    meta = {
        "planner": run.planner, "profiles": [str(p) for p in run.profiles],
        "set": list(run.sets), "start": list(scenario.start), "goal": list(scenario.goal),
        "scenario": scenario.name, "world": o.world, "run": o.run,
    }  # fmt: skip
    goal = np.zeros(3)
    goal[: len(scenario.goal)] = scenario.goal
    write_run(_run_folder(out, o), o.result, o.map, o.footprint, np.asarray(scenario.start),
              goal, meta)  # fmt: skip


def _picture(out: Path, scenario: Scenario, outcomes: Sequence[RunOutcome]) -> Path | None:
    from dwatune.plots.run import plot_runs, save
    from dwatune.simulate.runfolder import read_run

    shown = [o for o in outcomes if o.world == scenario.picture and o.result is not None]
    if not shown:
        shown = [o for o in outcomes if o.result is not None]
        shown = [o for o in shown if o.world == shown[0].world] if shown else []
    if not shown:
        return None
    runs = [read_run(_run_folder(out, o)) for o in shown]
    title = f"{scenario.name} ({shown[0].world}): {scenario.finding}"
    fig = plot_runs(runs, [o.run for o in shown], suptitle=title)
    target = out / f"scenario_{scenario.name}.png"
    save(fig, target)
    return target


HEADS = ("scenario", "world", "run", "outcome", "time s", "path m", "clearance m", "min vx",
         "max speed", "ellipse")  # fmt: skip


def _cells(r: dict[str, Any]) -> list[str]:
    return [
        r["scenario"], r["world"], r["run"], str(r.get("status")), _fmt(r.get("time_s"), 1),
        _fmt(r.get("path_length_m")), _fmt(r.get("min_clearance_m"), 3),
        _fmt(r.get("min_cmd_vx")), _fmt(r.get("max_speed"), 3), _fmt(r.get("max_ellipse"), 3),
    ]  # fmt: skip


def _table(rows: Sequence[dict[str, Any]]) -> Table:
    table = Table(title="runs")
    for h in HEADS:
        table.add_column(h, no_wrap=True)
    for r in rows:
        table.add_row(*_cells(r))
    return table


def markdown(rows: Sequence[dict[str, Any]], lines: Sequence[dict[str, Any]]) -> str:
    """The two tables (runs, findings) as Markdown, as the README shows them."""

    def table(heads: Sequence[str], body: Sequence[Sequence[str]]) -> list[str]:
        out = ["| " + " | ".join(heads) + " |", "| " + " | ".join("---" for _ in heads) + " |"]
        return out + ["| " + " | ".join(cells) + " |" for cells in body]

    runs = table(HEADS, [_cells(r) for r in rows])
    found = table(("scenario", "run", "what it really does"),
                  [(f["scenario"], f["run"], f["finding"]) for f in lines])  # fmt: skip
    return "\n".join([*runs, "", *found])


def _finding_table(lines: Sequence[dict[str, Any]]) -> Table:
    table = Table(title="findings")
    table.add_column("scenario", no_wrap=True)
    table.add_column("run", no_wrap=True)
    table.add_column("what it really does")
    for f in lines:
        table.add_row(f["scenario"], f["run"], f["finding"])
    return table


def run_all(
    folder: Path,
    out: Path,
    worlds: Sequence[str] | None,
    runs: Sequence[str] | None,
    as_markdown: bool = False,
) -> None:
    """Run every scenario under ``folder`` and write ``out``: ``results.csv``,
    ``results.json`` (rows and findings), ``scenario_<name>.png`` and ``runs/``; print the
    tables (as Markdown with ``as_markdown``)."""
    scenarios = [load_scenario(p) for p in find_scenarios(folder)]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        msg = f"{out}: cannot create the output folder ({err.strerror})"
        raise UsageError(msg) from err
    rows: list[dict[str, Any]] = []
    lines: list[dict[str, Any]] = []
    pictures: list[str] = []

    def done(o: RunOutcome) -> None:
        stderr.print(f"{o.scenario} / {o.world} / {o.run}: {o.row.get('status')}", markup=False)

    for sc in scenarios:
        outcomes = run_scenario(sc, worlds or None, runs or None, on_row=done)
        for o in outcomes:
            _save_run(out, sc, o)
        rows += [o.row for o in outcomes]
        lines += findings(sc, outcomes)
        picture = _picture(out, sc, outcomes)
        if picture is not None:
            pictures.append(str(picture))
        # Written after each scenario, so an interrupted run keeps the finished ones.
        frame = pd.DataFrame(rows).reindex(columns=[*COLUMNS, "door_width", "planner"])
        frame.to_csv(out / "results.csv", index=False)
        doc = {"runs": rows, "findings": lines, "pictures": pictures}
        (out / "results.json").write_text(json.dumps(doc, indent=2, default=str) + "\n")
    if as_markdown:
        stdout.print(markdown(rows, lines), soft_wrap=True, markup=False)
    else:
        print_table(_table(rows))
        print_table(_finding_table(lines))
    stdout.print(f"wrote {out / 'results.csv'}, results.json and {len(pictures)} pictures",
                 soft_wrap=True, markup=False)  # fmt: skip
