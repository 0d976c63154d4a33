"""``dwatune ticks REC``: the tick stream a planner would be fed, to check a recording lines up."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from dwatune.cli import _options as o
from dwatune.cli._common import print_table, stdout, user_errors
from dwatune.errors import UsageError

if TYPE_CHECKING:
    import pandas as pd

    from dwatune.recording.load import PlanSource


def command(
    ctx: typer.Context,
    recording: o.Recordings,
    frequency: Annotated[float, typer.Option(help="Controller frequency, Hz.")] = 20.0,
    plan: Annotated[
        str, typer.Option(help="'recorded', 'odom-future' (the path driven) or 'none'.")
    ] = "recorded",
    from_s: Annotated[
        float | None, typer.Option("--from", help="Start, seconds after the recording's start.")
    ] = None,
    to_s: Annotated[
        float | None, typer.Option("--to", help="End, seconds after the recording's start.")
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="Write every tick to this .parquet or .csv file.")
    ] = None,
    rows: Annotated[int, typer.Option(min=0, help="How many ticks to print.")] = 10,
    no_scans: Annotated[bool, typer.Option("--no-scans", help="Do not require scans.")] = False,
    distro: o.Distro = None,
    clock: o.ClockOpt = "header",
    odom_topic: o.OdomTopic = None,
    scan_topic: o.ScanTopic = None,
    plan_topic: o.PlanTopic = None,
    cmd_topic: o.CmdTopic = None,
    goal_topic: o.GoalTopic = None,
    static_tf: o.StaticTf = None,
    tf_tolerance: o.TfTolerance = 0.2,
) -> None:
    """Resample a recording at the controller frequency and show what each tick holds."""
    from dwatune.recording import open_recording
    from dwatune.recording.source import group_recordings
    from dwatune.recording.table import ticks_table

    with user_errors(ctx):
        _check_values(plan, clock, out, from_s, to_s)
        groups = group_recordings(recording)
        if len(groups) != 1:
            msg = f"ticks reads one recording at a time, got {len(groups)}"
            raise UsageError(msg)
        overrides = o.topic_overrides(odom_topic, scan_topic, plan_topic, cmd_topic, goal_topic)
        options = o.read_options(
            distro=distro,
            clock=clock,
            overrides=overrides,
            static_tf=static_tf,
            tf_tolerance=tf_tolerance,
        )
        rec = open_recording(groups[0], options)
        origin = rec.start_ns
        plan_source: PlanSource = plan  # type: ignore[assignment]
        frames = rec.ticks(
            frequency,
            plan=plan_source,
            require_scans=not no_scans,
            start_ns=None if from_s is None else origin + round(from_s * 1e9),
            end_ns=None if to_s is None else origin + round(to_s * 1e9),
        )
        table = ticks_table(frames, origin)
        if out is not None:
            _write(table, out)
    _print(rec.name, table, rows, out)


def _check_values(
    plan: str, clock: str, out: Path | None, from_s: float | None, to_s: float | None
) -> None:
    """Reject bad option values before the recording is read."""
    if plan not in ("recorded", "odom-future", "none"):
        msg = f"--plan {plan!r}: expected 'recorded', 'odom-future' or 'none'"
        raise UsageError(msg)
    if clock not in ("header", "receive"):
        msg = f"--clock {clock!r}: expected 'header' or 'receive'"
        raise UsageError(msg)
    if out is not None and out.suffix not in (".parquet", ".csv"):
        msg = f"--out {out}: expected a .parquet or .csv file name"
        raise UsageError(msg)
    for name, value in (("--from", from_s), ("--to", to_s)):
        if value is not None and not (math.isfinite(value) and 0 <= value <= 1e9):
            msg = f"{name} {value}: expected seconds after the recording's start (0 to 1e9)"
            raise UsageError(msg)
    o.check_span(from_s, to_s)


def _write(table: pd.DataFrame, out: Path) -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.suffix == ".csv":
            table.to_csv(out, index=False)
        else:
            table.to_parquet(out, index=False)
    except OSError as err:
        msg = f"--out {out}: cannot write it: {err.strerror or err}"
        raise UsageError(msg) from err


def _print(name: str, table: pd.DataFrame, rows: int, out: Path | None) -> None:
    span = f"{table.t_s.iloc[0]:.3f} to {table.t_s.iloc[-1]:.3f} s" if len(table) else "empty"
    with_cmd = int(table.cmd_vx.notna().sum())
    stdout.print(
        f"[bold]{name}[/bold]: {len(table)} ticks, {span}, {with_cmd} with a recorded command"
    )
    # (column, header) pairs, kept narrow so that a tick fits an 80-column terminal
    shown = [
        ("t_s", "t s"), ("x", "x"), ("y", "y"), ("yaw", "yaw"), ("vx", "vx"), ("vy", "vy"),
        ("omega", "ω"), ("cmd_vx", "cmd vx"), ("cmd_vy", "cmd vy"), ("cmd_omega", "cmd ω"),
        ("scan_points", "hits"), ("plan_points", "plan"),
    ]  # fmt: skip
    view = Table(show_edge=False, pad_edge=False, padding=(0, 1, 0, 0))
    for _, header in shown:
        view.add_column(header, justify="right", no_wrap=True)
    head = table.head(rows)
    cells = [
        head[c].map(str) if head[c].dtype.kind == "i" else head[c].map("{:.2f}".format)
        for c, _ in shown
    ]
    for row in zip(*cells, strict=True):
        view.add_row(*row)
    print_table(view)
    if out is not None:
        stdout.print(f"wrote {out}")
