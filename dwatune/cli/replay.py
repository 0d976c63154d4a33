"""``dwatune replay REC...``: recordings through a planner, open loop; results into a folder."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from dwatune.cli import _options as o
from dwatune.cli._common import print_table, stderr, stdout, user_errors
from dwatune.cli.tick import PlannerOpt, ProfileOpt, SetOpt

if TYPE_CHECKING:
    from dwatune.replay import Replay, ReplayResult

COMPILING = "compiling the planner kernels (first run only)"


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
    future_horizon: o.FutureHorizon = None,
    cmd_hold: o.CmdHold = None,
    velocity_from: o.VelocityFrom = "odometry",
) -> None:
    """Ask the planner what it would command at every tick; write ticks, summary and manifest."""
    from dwatune._jit import cache_cold
    from dwatune.errors import RecordingError
    from dwatune.recording.source import group_recordings
    from dwatune.replay import prepare_replay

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
            plan=plan,
            costmap=costmap,
            read=read,
            start_s=from_s,
            end_s=to_s,
            future_horizon_m=future_horizon,
            cmd_hold_s=cmd_hold,
            velocity_from=velocity_from,
        )
        groups = group_recordings(recordings)
        for paths in groups:
            replay = prepare_replay(
                paths, planner, profile or (), set_ or (), options, keep_rollouts=mcap
            )
            folder = out if len(groups) == 1 else out / replay.recording.name
            # The profile is the same for every recording: its warnings are said once.
            for warning in replay.profile.warnings if paths is groups[0] else ():
                stderr.print(f"[yellow]warning:[/yellow] {escape(warning)}")
            if cache_cold():
                stderr.print(COMPILING)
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


def _run(replay: Replay, folder: Path, mcap: bool, quiet: bool) -> ReplayResult:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    from dwatune.replay import TickResult, collect
    from dwatune.replay.mcap_out import McapSink

    sinks: list[McapSink] = []
    if mcap:
        folder.mkdir(parents=True, exist_ok=True)
        target = folder / "replay.mcap"
        target.unlink(missing_ok=True)
        rec = replay.recording
        sinks.append(McapSink(target, rec.odom_frame, rec.base_frame))
    # The bar goes where log records go, so that they are printed above it, not into it.
    show = not quiet and stderr.is_terminal
    try:
        if not show:
            return collect(replay, sinks, argv=sys.argv)
        rec = replay.recording
        opts = replay.options
        span_s = (rec.end_ns - rec.start_ns) / 1e9
        span_s = min(span_s, opts.end_s or span_s) - min(span_s, opts.start_s or 0.0)
        total = int(max(span_s, 0.0) * replay.profile.controller_frequency) + 1
        with Progress(
            TextColumn(f"[bold]{rec.name}[/bold] {replay.planner_name}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]:.0f} ticks/s"),
            TimeElapsedColumn(),
            console=stderr,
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
        f"footprint overlaps {s.get('footprint_overlaps', 0)}, "
        f"recorded pose in collision {s['actual_collisions']}, "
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
    if s.get("costmap_resets"):
        resets = s["costmap_resets"]
        stdout.print(f"costmap resets {resets} (eband's setPlan retry, on a cleared costmap)")
    stdout.print(
        f"recorded command on {s.get('recorded_command_ticks', 0)} of {s['ticks']} ticks "
        f"(each held {result.manifest['options'].get('cmd_hold_s', 0)} s)"
    )
    for note in s.get("notes", []):
        stdout.print(f"note: {note}")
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
    print_table(table)
    if s.get("profile_note"):
        stdout.print(f"[yellow]{escape(s['profile_note'])}[/yellow]")
    stdout.print(
        f"planning {_fmt(s['plan_ms']['mean'], 2)} ms mean, {_fmt(s['plan_ms']['p99'], 2)} ms "
        f"p99; costmap {_fmt(s['costmap_ms']['mean'], 2)} ms mean; results in {folder}"
    )
