"""``dwatune bench barn``: the BARN benchmark's worlds in closed loop, its table and a CSV.

A sweep of one configuration over the chosen worlds (:mod:`dwatune.sweep.scenarios`): the
sweep's workers run the worlds, its folder keeps every finished run (``--out``, ``--resume``).
"""

from __future__ import annotations

import csv
import tempfile
import time
from contextlib import ExitStack
from pathlib import Path
from typing import Annotated, Any, cast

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
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", help="Keep the runs in this sweep folder (default: a temporary one)."
        ),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Finish the bench in --out: run only what is not done.")
    ] = False,
) -> None:
    """Run every chosen world under the benchmark's rules (within 1 m of the goal, no
    collision, 100 s); print its table and write a per-world CSV."""
    from dwatune.simulate import barn as bench
    from dwatune.sweep import PlannerChoice, SweepSpec, plan_sweep, read_results, run_sweep

    with user_errors(ctx), ExitStack() as stack:
        if runs < 1 or jobs < 1:
            msg = f"--runs and --jobs must be at least 1, got {runs} and {jobs}"
            raise UsageError(msg)
        if resume and out is None:
            raise UsageError("--resume needs the --out folder of the bench to finish")
        for p in profile:
            if not p.is_file():
                raise UsageError(f"profile {p} does not exist")
        spec = SweepSpec(
            planners=(PlannerChoice(planner, tuple(str(p) for p in profile)),),
            recordings=(),
            grid=(),
            sets=tuple(set_ or []),
            scenarios=(f"barn:{folder}:{worlds}",),
            scenario_runs=runs,
        )
        sweep = plan_sweep(spec)
        of = {t.recording_name: t.scenario for t in sweep.tasks if t.scenario is not None}
        order = {name: i for i, name in enumerate(of)}
        folder_out = out or Path(stack.enter_context(tempfile.TemporaryDirectory())) / "sweep"
        target = csv_out or Path("bench_barn.csv")
        wall = time.perf_counter()
        # Written as runs end (an interrupted bench keeps them), rewritten in world order at
        # the end from the sweep's folder (which holds the runs of an earlier --resume too).
        with target.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=bench.CSV_COLUMNS, extrasaction="ignore")
            writer.writeheader()

            def on_row(row: dict[str, Any]) -> None:
                line = bench.csv_row(row, of[row["recording"]])
                writer.writerow(line)
                f.flush()
                stdout.print(
                    f"{line['world']} run {line['run']}: {line['status']} {line['time_s']:.2f} s",
                    soft_wrap=True, markup=False,
                )  # fmt: skip

            run_sweep(sweep, folder_out, jobs, resume=resume, on_row=on_row)
        records = cast(list[dict[str, Any]], read_results(folder_out).to_dict("records"))
        results = sorted(records, key=lambda r: order[r["recording"]])
        rows = [bench.csv_row(r, of[r["recording"]]) for r in results]
        with target.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=bench.CSV_COLUMNS, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)
    s = bench.summary(rows)
    lines = [
        f"runs            {int(s['runs'])} ({len(of) // runs} worlds x {runs})",
        f"success rate    {s['success_rate']:.3f}",
        f"collision rate  {s['collision_rate']:.3f}",
        f"timeout rate    {s['timeout_rate']:.3f}",
        f"error rate      {s['error_rate']:.3f}",
        f"mean time       {s['mean_time_s']:.2f} s (successful runs)",
        f"mean score      {s['mean_score']:.4f}",
        f"wall time       {time.perf_counter() - wall:.1f} s on {jobs} processes",
        f"per-world CSV   {target}",
    ]
    if out is not None:
        lines.append(f"sweep folder    {out} (dwatune sweep-report {out})")
    for line in lines:
        stdout.print(line, soft_wrap=True, markup=False)
