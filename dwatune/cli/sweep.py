"""``dwatune sweep``, ``sweep-report`` and ``plot-sweep``: many configurations over recordings,
their ranking and sensitivity, and their figures (product.md section 7).

The heavy parts (the replay, pandas, Dask, matplotlib) are imported inside the commands, so
that ``dwatune --help`` stays light.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dwatune.cli._common import stdout, user_errors
from dwatune.errors import UsageError

if TYPE_CHECKING:
    from dwatune.sweep.executors import Workers
    from dwatune.sweep.plan import Sweep, SweepSpec

FORMATS = (".png", ".svg", ".pdf")
Folder = Annotated[Path, typer.Argument(help="A folder written by `dwatune sweep --out`.")]


def _planners(values: list[str], profiles: list[str]) -> list[tuple[str, list[str]]]:
    """``NAME`` (with the common ``--profile`` files) or ``NAME=PROFILE[,PROFILE]``."""
    out = []
    for value in values:
        name, sep, files = value.partition("=")
        own = [f for f in files.split(",") if f] if sep else profiles
        out.append((name.strip(), own))
    return out


def _spec(
    config: Path | None,
    recordings: list[Path],
    planner: list[str],
    profile: list[Path],
    set_: list[str],
    grid: list[str],
    given: dict[str, Any],
) -> SweepSpec:
    """The sweep's spec: the ``--config`` file's values, then the command line's over them."""
    from dwatune.cli import _options as o
    from dwatune.recording import ReadOptions
    from dwatune.recording.source import group_recordings
    from dwatune.sweep.plan import DEFAULT_OBJECTIVE, PlannerChoice, SweepSpec, load_config

    doc = load_config(config) if config is not None else {}
    profiles = [str(p) for p in profile] or [str(p) for p in doc.get("profiles", [])]
    if planner:
        chosen = _planners(planner, profiles)
    else:
        chosen = [(p["name"], p["profiles"] or profiles) for p in doc.get("planners", [])]
    paths = [str(p) for p in recordings] or doc.get("recordings", [])
    groups = group_recordings([Path(p) for p in paths]) if paths else []

    def pick(key: str, default: Any) -> Any:
        value = given.get(key)
        return value if value is not None else doc.get(key, default)

    options = o.replay_options(
        plan=pick("plan", "recorded"),
        costmap=pick("costmap", "scans"),
        read=ReadOptions(),
        start_s=pick("from", None),
        end_s=pick("to", None),
    )
    return SweepSpec(
        planners=tuple(PlannerChoice(n, tuple(f)) for n, f in chosen),
        recordings=tuple(tuple(str(p) for p in g) for g in groups),
        grid=tuple(grid or doc.get("grid", [])),
        zip=bool(given.get("zip") or doc.get("zip", False)),
        random=pick("random", None),
        seed=int(pick("seed", 0)),
        sets=tuple(set_ or [str(s) for s in doc.get("set", [])]),
        objective=pick("objective", DEFAULT_OBJECTIVE),
        options=options,
        scenarios=tuple(str(s) for s in pick("scenarios", [])),
    )


def _plan_line(sweep: Sweep, pending: int, skipped: int, where: str) -> str:
    shared = "each recording's tick frames and costmaps prepared once per worker"
    per = "planning per configuration"
    what = "recordings"
    if sweep.spec.scenarios:
        shared, per, what = (
            "the simulator and planners loaded once per worker",
            "every run",
            "worlds",
        )
        per += " simulated in closed loop"
    elif sweep.costmap_swept:
        per += " (a local_costmap key is swept: costmaps once per costmap setting)"
    done = f", {skipped} already done" if skipped else ""
    return (
        f"sweep: {len(sweep.configs)} configurations x {len(sweep.recording_names)} {what} = "
        f"{len(sweep.tasks)} runs{done}; {pending} to run on {where}; shared: {shared}; {per}"
    )


def command(
    ctx: typer.Context,
    recordings: Annotated[
        list[Path] | None,
        typer.Argument(
            help="Recordings (.bag, ROS 2 bag folder, .mcap); or recordings: in --config.",
            show_default=False,
        ),
    ] = None,
    planner: Annotated[
        list[str] | None,
        typer.Option(
            "--planner",
            help="Planner NAME, or NAME=PROFILE[,PROFILE] with its own profiles; "
            "repeat to compare planners.",
        ),
    ] = None,
    profile: Annotated[
        list[Path] | None,
        typer.Option(
            "--profile", help="Profile file of every planner without its own; repeat to merge."
        ),
    ] = None,
    grid: Annotated[
        list[str] | None,
        typer.Option(
            "--grid",
            help="KEY=SPEC: a list 1,2,3, a range 1.0:3.0:0.5, log:0.01:1:5; with --random "
            "uniform:a:b, loguniform:a:b, int:a:b, choice:x,y.",
        ),
    ] = None,
    zip_: Annotated[
        bool, typer.Option("--zip", help="Pair the grids' values instead of multiplying them.")
    ] = False,
    random: Annotated[
        int | None, typer.Option("--random", help="Draw N configurations (Latin hypercube).")
    ] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Seed of --random (default 0).")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Fixed override KEY=VALUE of every configuration."),
    ] = None,
    objective: Annotated[
        str | None,
        typer.Option(
            "--objective",
            help="Comma-separated expressions over metric names, lower is better, "
            "compared in order.",
        ),
    ] = None,
    jobs: Annotated[
        int | None, typer.Option("--jobs", help="Worker processes (default: all cores).")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            envvar="DWATUNE_SCHEDULER",
            help="Dask scheduler tcp://host:8786, or 'local' for a LocalCluster of --jobs workers.",
        ),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Finish the sweep in --out: run only what is not done.")
    ] = False,
    out: Annotated[Path, typer.Option("--out", help="The sweep's folder.")] = Path("sweep"),
    config: Annotated[
        Path | None, typer.Option("--config", help="The sweep from a YAML file.")
    ] = None,
    from_s: Annotated[
        float | None, typer.Option("--from", help="Start, seconds after each recording's start.")
    ] = None,
    to_s: Annotated[
        float | None, typer.Option("--to", help="End, seconds after each recording's start.")
    ] = None,
    plan: Annotated[str | None, typer.Option(help="'recorded' plan, or 'odom-future'.")] = None,
    costmap: Annotated[str | None, typer.Option(help="'scans' or 'recorded'.")] = None,
    top: Annotated[int, typer.Option("--top", help="Configurations in the ranked table.")] = 10,
    keep_ticks: Annotated[
        bool, typer.Option("--keep-ticks", help="Keep each run's per-tick table in DIR/ticks/.")
    ] = False,
    scenarios: Annotated[
        list[str] | None,
        typer.Option(
            "--scenarios",
            help="Map scenarios instead of recordings: barn:DIR[:WORLDS] (a BARN-layout folder, "
            "worlds by position as bench barn --worlds); each run simulated in closed loop.",
        ),
    ] = None,
) -> None:
    """Run every configuration over every recording; rank them and say which keys matter."""
    with user_errors(ctx):
        from dwatune.sweep.plan import plan_sweep
        from dwatune.sweep.rank import parse_objective
        from dwatune.sweep.session import start_workers

        given: dict[str, Any] = {
            "zip": zip_,
            "random": random,
            "seed": seed,
            "objective": objective,
        }
        given.update({"from": from_s, "to": to_s, "plan": plan, "costmap": costmap})
        given["scenarios"] = scenarios
        spec = _spec(
            config, recordings or [], planner or [], profile or [], set_ or [], grid or [], given
        )
        # Started once the cheap checks passed: the workers start up (and prepare the
        # recordings) while the recordings are checked.
        started: list[Workers] = []
        try:
            sweep = plan_sweep(
                spec, before_open=lambda: started.append(start_workers(spec, jobs, scheduler))
            )
            parse_objective(sweep.spec.objective, _metric_names(sweep))
            _run(sweep, out, jobs, scheduler, resume, keep_ticks, started[0])
        finally:
            for workers in started:
                workers.close()
        _print_report(out, top)


def _metric_names(sweep: Sweep) -> list[str]:
    """Names an objective may use: the columns every run's row has."""
    from dwatune.sweep import scenarios
    from dwatune.sweep.runner import METRICS

    metrics = scenarios.METRICS if sweep.spec.scenarios else METRICS
    return [*metrics, *(a.key for a in sweep.axes)]


def _run(
    sweep: Sweep,
    out: Path,
    jobs: int | None,
    scheduler: str | None,
    resume: bool,
    keep_ticks: bool,
    workers: Workers,
) -> None:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from dwatune.sweep.session import default_jobs, run_sweep

    count = jobs or default_jobs()
    where = f"Dask {scheduler}" if scheduler else f"{count} local processes"
    if scheduler == "local":
        where = f"a Dask LocalCluster of {count} workers"
    show = stdout.is_terminal
    state = {"failed": 0, "t0": time.perf_counter()}
    bar = Progress(
        TextColumn("[bold]sweep[/bold]"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} failed, {task.fields[rate]:.2f} runs/s"),
        TimeRemainingColumn(),
        console=stdout,
        transient=True,
        disable=not show,
    )
    task_id: list[Any] = []

    def start(pending: int, skipped: int) -> None:
        stdout.print(_plan_line(sweep, pending, skipped, where), soft_wrap=True, highlight=False)
        task_id.append(bar.add_task("sweep", total=pending, failed=0, rate=0.0))

    def advance(row: dict[str, Any]) -> None:
        state["failed"] += row.get("status") != "ok"
        elapsed = time.perf_counter() - state["t0"]
        done = bar.tasks[0].completed + 1
        bar.update(task_id[0], advance=1, failed=state["failed"], rate=done / elapsed)

    try:
        with bar:
            outcome = run_sweep(
                sweep, out, jobs, scheduler, resume, advance, start, keep_ticks, workers
            )
    except KeyboardInterrupt:
        stdout.print(f"interrupted: the finished runs are in {out}; --resume runs the rest")
        raise typer.Exit(130) from None
    rate = outcome.ran / outcome.seconds if outcome.seconds > 0 else 0.0
    stdout.print(
        f"sweep: {outcome.ran} runs done ({outcome.failed} failed, {outcome.skipped} skipped as "
        f"done) in {outcome.seconds:.1f} s, {rate:.2f} runs/s; "
        f"results in {out / 'results.parquet'}",
        soft_wrap=True,
        highlight=False,
    )


def _print_report(folder: Path, top: int) -> None:
    from dwatune.sweep.report import report
    from dwatune.sweep.store import read_manifest, read_results

    typer.echo("")
    typer.echo(report(read_results(folder), read_manifest(folder), top))


def report_command(
    ctx: typer.Context,
    folder: Folder,
    top: Annotated[int, typer.Option("--top", help="Configurations in the ranked table.")] = 10,
) -> None:
    """Print a sweep's ranked table, Pareto fronts and sensitivity table again, from its files."""
    with user_errors(ctx):
        _print_report(folder, top)


def plot_command(
    ctx: typer.Context,
    folder: Folder,
    x: Annotated[
        str | None, typer.Option("--x", help="Swept key along x (short name or full).")
    ] = None,
    y: Annotated[str | None, typer.Option("--y", help="Second swept key: a heatmap.")] = None,
    metric: Annotated[
        str | None,
        typer.Option(
            "--metric",
            help="Metric column to draw (default: the sweep's first, predicted_collisions for "
            "recordings, barn_score for map scenarios).",
        ),
    ] = None,
    pareto: Annotated[
        bool, typer.Option("--pareto", help="Draw the Pareto front of --x METRIC against --metric.")
    ] = False,
    out: Annotated[
        Path | None, typer.Option(help="Figure file (.png, .svg, .pdf); default DIR/sweep.png.")
    ] = None,
) -> None:
    """Draw a metric against one or two swept keys (or a Pareto front), from the sweep's files."""
    with user_errors(ctx):
        from dwatune.plots.sweep import plot_pareto, plot_sweep, save
        from dwatune.sweep.plan import DEFAULT_OBJECTIVE
        from dwatune.sweep.rank import SENSITIVITY_METRICS, parse_objective, rank
        from dwatune.sweep.report import means_over, short_names
        from dwatune.sweep.store import read_manifest, read_results

        target = out or folder / "sweep.png"
        if target.suffix.lower() not in FORMATS:
            msg = f"--out {target}: expected a {', '.join(FORMATS)} file"
            raise UsageError(msg)
        results = read_results(folder)
        manifest = read_manifest(folder)
        if results.empty:
            msg = f"{folder}: the sweep has no finished runs to draw"
            raise UsageError(msg)
        keys = [a["key"] for a in manifest.get("axes", [])]
        full = {short: key for key, short in short_names(keys).items()}
        metric = metric or manifest.get("sensitivity_metrics", SENSITIVITY_METRICS)[0]
        if x is None:
            raise UsageError("--x KEY: which swept key to draw along x (or a metric with --pareto)")
        over = means_over(manifest)
        if pareto:
            fig = plot_pareto(results, full.get(x, x), metric, over)
        else:
            metrics = [
                c for c in results.columns if c not in ("planner", "recording", "status", "error")
            ]
            objective = manifest.get("definition", {}).get("objective") or DEFAULT_OBJECTIVE
            terms = parse_objective(objective, metrics)
            best = int(rank(results, terms, keys).iloc[0]["config"])
            fig = plot_sweep(
                results, full.get(x, x), metric, full.get(y, y) if y else None, best, over
            )
        try:
            save(fig, target)
        except OSError as err:
            msg = f"cannot write {target}: {err.strerror or err}"
            raise UsageError(msg) from err
    stdout.print(f"wrote {target}")
