"""``dwatune bench barn``: the BARN benchmark's worlds in closed loop, its table and a CSV."""

from __future__ import annotations

import csv
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from dwatune.cli._common import Command, Group, stdout, user_errors
from dwatune.errors import UsageError

app = typer.Typer(name="bench", help="Closed-loop benchmarks.", no_args_is_help=True, cls=Group)


@app.command("barn", cls=Command)
def barn(
    ctx: typer.Context,
    folder: Annotated[Path, typer.Argument(help="A folder in BARN's layout (scenarios.yaml).")],
    planner: Annotated[str, typer.Option(help="Local planner name (`dwatune planners`).")],
    profile: Annotated[
        list[Path], typer.Option(help="move_base parameter files, merged in order (repeatable).")
    ],
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="Override KEY=VALUE (repeatable).")
    ] = None,
    worlds: Annotated[str, typer.Option(help="Worlds by position: START:STOP[:STEP].")] = "0:",
    runs: Annotated[int, typer.Option(help="Runs per world.")] = 1,
    jobs: Annotated[int, typer.Option(help="Local processes.")] = 1,
    csv_out: Annotated[
        Path | None, typer.Option("--csv", help="Per-world CSV (default bench_barn.csv).")
    ] = None,
) -> None:
    """Run every chosen world under the benchmark's rules (within 1 m of the goal, no
    collision, 100 s); print its table and write a per-world CSV."""
    from dwatune.simulate import barn as bench

    with user_errors(ctx):
        if runs < 1 or jobs < 1:
            msg = f"--runs and --jobs must be at least 1, got {runs} and {jobs}"
            raise UsageError(msg)
        for p in profile:
            if not p.is_file():
                raise UsageError(f"profile {p} does not exist")
        chosen = bench.select(bench.load_scenarios(folder), worlds)
        todo = bench.jobs_for(folder, chosen, planner, profile, set_ or [], runs)
        out = csv_out or Path("bench_barn.csv")
        rows: list[dict[str, Any]] = []
        wall = time.perf_counter()
        with out.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=bench.CSV_COLUMNS)
            writer.writeheader()

            def on_row(row: dict[str, Any]) -> None:
                rows.append(row)
                writer.writerow(row)
                f.flush()
                stdout.print(
                    f"{row['world']} run {row['run']}: {row['status']} {row['time_s']:.2f} s",
                    soft_wrap=True, markup=False,
                )  # fmt: skip

            bench.run_jobs(todo, jobs, on_row)
    s = bench.summary(rows)
    lines = [
        f"runs            {int(s['runs'])} ({len(chosen)} worlds x {runs})",
        f"success rate    {s['success_rate']:.3f}",
        f"collision rate  {s['collision_rate']:.3f}",
        f"timeout rate    {s['timeout_rate']:.3f}",
        f"error rate      {s['error_rate']:.3f}",
        f"mean time       {s['mean_time_s']:.2f} s (successful runs)",
        f"mean score      {s['mean_score']:.4f}",
        f"wall time       {time.perf_counter() - wall:.1f} s on {jobs} processes",
        f"per-world CSV   {out}",
    ]
    for line in lines:
        stdout.print(line, soft_wrap=True, markup=False)
