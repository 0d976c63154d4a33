"""``dwatune replay REC...``: recordings through a planner, open loop; results into a folder."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from dwatune.cli import _options as o
from dwatune.cli._common import stderr, stdout, user_errors
from dwatune.cli.tick import PlannerOpt, ProfileOpt, SetOpt
from dwatune.errors import RecordingError
from dwatune.recording.source import group_recordings
from dwatune.replay import ReplayResult, TickResult, collect, prepare_replay
from dwatune.replay.mcap_out import McapSink


def command(
    ctx: typer.Context,
    recordings: o.Recordings,
    planner: PlannerOpt,
    profile: ProfileOpt = None,
    set_: SetOpt = None,
    from_s: Annotated[
        float | None, typer.Option("--from", help="Start, seconds after the recording's start.")
    ] = None,
    to_s: Annotated[
        float | None, typer.Option("--to", help="End, seconds after the recording's start.")
    ] = None,
    plan: Annotated[
        str, typer.Option(help="'recorded' plan, or 'odom-future' (the path the robot drove).")
    ] = "recorded",
    costmap: Annotated[
        str, typer.Option(help="'scans' (built as move_base would) or 'recorded' (its topic).")
    ] = "scans",
    out: Annotated[
        Path, typer.Option(help="Results folder (one subfolder per recording if several).")
    ] = Path("replay"),
    csv: Annotated[bool, typer.Option("--csv", help="Also write ticks.csv.")] = False,
    mcap: Annotated[
        bool, typer.Option("--mcap", help="Also write replay.mcap for Foxglove (all rollouts).")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar, no summary.")] = False,
    distro: o.Distro = None,
    clock: o.ClockOpt = "header",
    odom_topic: o.OdomTopic = None,
    scan_topic: o.ScanTopic = None,
    plan_topic: o.PlanTopic = None,
    cmd_topic: o.CmdTopic = None,
    costmap_topic: o.CostmapTopic = None,
    static_tf: o.StaticTf = None,
    tf_tolerance: o.TfTolerance = 0.2,
) -> None:
    """Ask the planner what it would command at every tick; write ticks, summary and manifest."""
    code = 0
    with user_errors(ctx):
        overrides = o.topic_overrides(
            odom_topic, scan_topic, plan_topic, cmd_topic, costmap=costmap_topic
        )
        read = o.read_options(
            distro=distro,
            clock=clock,
            overrides=overrides,
            static_tf=static_tf,
            tf_tolerance=tf_tolerance,
        )
        options = o.replay_options(
            plan=plan, costmap=costmap, read=read, start_s=from_s, end_s=to_s
        )
        groups = group_recordings(recordings)
        for paths in groups:
            replay = prepare_replay(
                paths, planner, profile or (), set_ or (), options, keep_rollouts=mcap
            )
            folder = out if len(groups) == 1 else out / replay.recording.name
            result = _run(replay, folder, mcap, quiet)
            result.write(folder, csv)
            if not quiet:
                _print_summary(result, folder)
            if result.stopped == "interrupted":
                stderr.print(f"interrupted: the {len(result.ticks)} ticks done are in {folder}")
                code = 130
                break
            if result.stopped is not None:
                msg = (
                    f"{result.stopped} (stopped after {len(result.ticks)} ticks; "
                    f"those are in {folder})"
                )
                raise RecordingError(msg)
    if code:
        raise typer.Exit(code)


def _run(replay: Any, folder: Path, mcap: bool, quiet: bool) -> ReplayResult:
    sinks = []
    if mcap:
        folder.mkdir(parents=True, exist_ok=True)
        target = folder / "replay.mcap"
        target.unlink(missing_ok=True)
        rec = replay.recording
        sinks.append(McapSink(target, rec.odom_frame, rec.base_frame))
    show = not quiet and stdout.is_terminal
    try:
        if not show:
            return collect(replay, sinks, argv=sys.argv)
        rec = replay.recording
        span_s = (rec.end_ns - rec.start_ns) / 1e9
        total = int(span_s * replay.profile.controller_frequency) + 1
        with Progress(
            TextColumn(f"[bold]{rec.name}[/bold] {replay.planner_name}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]:.0f} ticks/s"),
            TimeElapsedColumn(),
            console=stdout,
            transient=True,
        ) as bar:
            task = bar.add_task("replay", total=total, rate=0.0)

            def advance(_: TickResult) -> None:
                bar.advance(task)
                elapsed = bar.tasks[0].elapsed or 0.0
                done = bar.tasks[0].completed
                bar.update(task, rate=done / elapsed if elapsed > 0 else 0.0)

            return collect(replay, sinks, advance, argv=sys.argv)
    finally:
        for sink in sinks:
            sink.close()


def _fmt(value: Any, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _print_summary(result: ReplayResult, folder: Path) -> None:
    s = result.summary
    stdout.print(f"[bold]{s.get('recording')}[/bold] through [bold]{s.get('planner')}[/bold]")
    if not s["ticks"]:
        stdout.print("no ticks")
        return
    share = 100.0 * s["no_valid_share"]
    stdout.print(
        f"ticks {s['ticks']} ({_fmt(s['span_s'][0], 2)} to {_fmt(s['span_s'][1], 2)} s), "
        f"no valid trajectory {s['no_valid_trajectory']} ({share:.1f} %), "
        f"predicted collisions {s['predicted_collisions']}, "
        f"min clearance {_fmt(s['min_clearance_m'])} m"
    )
    rejected = {k: v for k, v in s.get("rejected_samples", {}).items() if v}
    if rejected:
        total = sum(rejected.values())
        why = ", ".join(
            f"{k.replace('_', ' ')} {v} ({100.0 * v / total:.1f} %)"
            for k, v in sorted(rejected.items(), key=lambda kv: -kv[1])
        )
        stdout.print(f"rejected samples {total}: {why}", soft_wrap=True)
    table = Table(show_edge=False, pad_edge=False)
    for col in ("axis", "mean", "std", "min", "max", "rec ticks", "RMSE", "Pearson r"):
        table.add_column(col, justify="left" if col == "axis" else "right")
    for axis, c in s["command"].items():
        a = s["agreement"][axis]
        table.add_row(
            axis,
            *(_fmt(c[k]) for k in ("mean", "std", "min", "max")),
            str(a["ticks"]),
            _fmt(a["rmse"]),
            _fmt(a["pearson"]),
        )
    stdout.print(table)
    stdout.print(
        f"planning {_fmt(s['plan_ms']['mean'], 2)} ms mean, {_fmt(s['plan_ms']['p99'], 2)} ms "
        f"p99; costmap {_fmt(s['costmap_ms']['mean'], 2)} ms mean; results in {folder}"
    )
