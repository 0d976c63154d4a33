"""``dwatune info REC...``: what each recording holds and what a replay of it would use."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table
from rich.tree import Tree

from dwatune.cli import _options as o
from dwatune.cli._common import print_table, stdout, user_errors

if TYPE_CHECKING:
    from dwatune.recording import RecordingInfo


def command(
    ctx: typer.Context,
    recordings: o.Recordings,
    json_out: Annotated[
        bool, typer.Option("--json", help="Print a JSON list, one object per recording.")
    ] = False,
    distro: o.Distro = None,
    odom_topic: o.OdomTopic = None,
    scan_topic: o.ScanTopic = None,
    plan_topic: o.PlanTopic = None,
    cmd_topic: o.CmdTopic = None,
    goal_topic: o.GoalTopic = None,
    map_topic: o.MapTopic = None,
    costmap_topic: o.CostmapTopic = None,
) -> None:
    """Show format, duration, clock, topics (type, count, rate, decodes), roles and tf frames."""
    from dwatune.recording import describe
    from dwatune.recording.source import group_recordings

    overrides = o.topic_overrides(
        odom_topic, scan_topic, plan_topic, cmd_topic, goal_topic, map_topic, costmap_topic
    )
    with user_errors(ctx):
        infos = [
            describe(paths, distro=distro, overrides=overrides)
            for paths in group_recordings(recordings)
        ]
    if json_out:
        typer.echo(json.dumps([i.as_dict() for i in infos], indent=2))
        return
    for info in infos:
        _print(info)


def _print(info: RecordingInfo) -> None:
    files = (
        info.path if len(info.files) == 1 else f"{info.path} (+{len(info.files) - 1} split parts)"
    )
    stdout.print(f"[bold]{files}[/bold]")
    stdout.print(
        f"  format {info.format}, {info.size_bytes / 1e6:.2f} MB, {info.messages} messages, "
        f"types from the {info.definitions}"
    )
    stdout.print(f"  start {info.start_utc} ({info.start_ns} ns), duration {info.duration_s:.3f} s")
    clock = info.clock
    stdout.print(
        f"  clock: {clock['default']} stamps; "
        f"stamp - receive = {clock['stamp_minus_receive_s']:.3f} s "
        f"({clock['note']})"
    )
    table = Table(show_edge=False, pad_edge=False)
    for col in ("topic", "type", "count", "rate Hz", "decodes", "role", "frame", "stamp-recv s"):
        numeric = col in ("count", "rate Hz", "stamp-recv s")
        table.add_column(col, justify="right" if numeric else "left", no_wrap=True)
    reasons: list[str] = []
    for t in info.topics:
        if not t.decodes:
            reasons.append(f"{t.name}: {t.why_not}")
        table.add_row(
            t.name,
            t.type.replace("/msg/", "/"),
            str(t.count),
            f"{t.rate_hz:.2f}" if t.rate_hz is not None else "-",
            "yes" if t.decodes else f"[red]no ({len(reasons)})[/red]",
            ", ".join(t.roles),
            t.frame_id or "",
            f"{t.stamp_minus_receive_s:.3f}" if t.stamp_minus_receive_s is not None else "",
        )
    print_table(table)
    for i, reason in enumerate(reasons, 1):
        stdout.print(f"  ({i}) {reason}; skipped")
    stdout.print(_tf_tree(info.tf_frames) if info.tf_frames else "  tf frames: none")
    for hint in info.replay:
        stdout.print(f"  - {hint}")
    stdout.print()


def _tf_tree(frames: dict[str, dict[str, Any]]) -> Tree:
    """The tf frames as a tree under their roots, static edges marked."""
    children: dict[str, list[str]] = {}
    for child, f in frames.items():
        children.setdefault(f["parent"], []).append(child)
    tree = Tree("tf frames", guide_style="dim")

    def grow(node: Tree, frame: str, seen: set[str]) -> None:
        for child in sorted(children.get(frame, [])):
            if child in seen:
                continue
            static = " [dim](static)[/dim]" if frames[child]["static"] else ""
            others = frames[child].get("other_parents")
            also = f" [yellow](also under {', '.join(others)}: ignored)[/yellow]" if others else ""
            grow(node.add(f"{child}{static}{also}"), child, seen | {child})

    for root in sorted(set(children) - set(frames)):
        grow(tree.add(root), root, {root})
    return tree
