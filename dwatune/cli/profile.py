"""``dwatune profile show``: every resolved parameter, its value, unit and where it came from."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from dwatune.cli._common import Command, Group, print_table, stderr, stdout, user_errors

if TYPE_CHECKING:
    from dwatune.profiles import Profile, ResolvedParam

app = typer.Typer(
    name="profile",
    help="Parameter profiles in move_base layout: see what a set of files resolves to.",
    no_args_is_help=True,
    cls=Group,
)

PlannerOpt = Annotated[
    str, typer.Option("--planner", help="Planner name (see `dwatune planners`) or module:Class.")
]
ProfileOpt = Annotated[
    list[Path] | None,
    typer.Option("--profile", help="Parameter file in move_base layout; repeat to merge in order."),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override one key, e.g. DWAPlannerROS.sim_time=2.0; repeatable."),
]


@app.command("show", cls=Command)
def show(
    ctx: typer.Context,
    planner: PlannerOpt,
    profile: ProfileOpt = None,
    set_: SetOpt = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the profile as JSON.")] = False,
) -> None:
    """Print every resolved parameter (planner, local costmap, footprint, control rate)."""
    from dwatune.profiles import on_defaults, params_class, resolve_profile

    with user_errors(ctx):
        resolved = resolve_profile(params_class(planner), profile or [], set_ or [])
    for warning in resolved.warnings:
        # Showing the defaults is what `profile show` without --profile is for.
        if warning != on_defaults(resolved):
            stderr.print(f"[yellow]warning:[/yellow] {escape(warning)}")
    if json_out:
        typer.echo(json.dumps({"planner": planner, **resolved.as_dict()}, indent=2))
    else:
        _print(planner, resolved)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, str):
        return repr(value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _source(e: ResolvedParam) -> str:
    if e.source == "default":
        return "[dim]default[/dim]"
    source = e.source
    if source.startswith("file "):
        source = Path(source[5:]).name
    space, _, short = e.name.rpartition(".")
    written = e.key.removeprefix(space + ".")
    extra = f" as {written}" if e.key and written != short else ""
    return escape(source + extra)


def _table(title: str, entries: list[ResolvedParam]) -> Table:
    table = Table(title=title, title_justify="left", show_edge=False, pad_edge=False)
    width = max((len(e.name.split(".", 1)[-1]) for e in entries), default=9)
    table.add_column("parameter", min_width=width, no_wrap=True)
    # Values and sources wrap between words (a footprint's vertices), never inside one.
    table.add_column("value", justify="right")
    table.add_column("unit", no_wrap=True)
    table.add_column("source")
    table.add_column("note")
    for e in entries:
        note = f"[yellow]{escape(e.note)}[/yellow]" if e.note else ""
        name = e.name.split(".", 1)[-1]
        table.add_row(name, escape(_value(e.value)), e.unit, _source(e), note)
    return table


def _print(planner: str, resolved: Profile[Any]) -> None:
    ns = str(getattr(type(resolved.params), "NAMESPACE", ""))
    planner_entries = [e for e in resolved.entries if e.name.startswith(ns + ".")]
    costmap_entries = [e for e in resolved.entries if e.name.startswith("local_costmap.")]
    stdout.print(f"[bold]{escape(planner)}[/bold]: parameters of {ns}")
    print_table(_table(ns, planner_entries))
    stdout.print()
    print_table(_table("local_costmap", costmap_entries))
    stdout.print()
    cf = resolved.entry("controller_frequency")
    stdout.print(
        f"controller_frequency {_value(cf.value)} Hz, {_source(cf)} "
        f"(h = {1.0 / resolved.controller_frequency:g} s)"
    )
    fp = resolved.footprint_dict()
    vertices = ", ".join(f"[{x:g}, {y:g}]" for x, y in fp["vertices"])
    stdout.print(
        f"footprint from {fp['from']}, padded by {fp['padding']:g} m: [{vertices}]\n"
        f"  inscribed radius {fp['inscribed_radius']:.4g} m, "
        f"circumscribed radius {fp['circumscribed_radius']:.4g} m"
    )
