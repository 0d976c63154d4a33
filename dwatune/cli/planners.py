"""``dwatune planners``: the planners dwatune can run, with their ROS parameter namespaces."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from dwatune.cli._common import print_table, stdout, user_errors


def command(
    ctx: typer.Context,
    json_out: Annotated[bool, typer.Option("--json", help="Print a JSON list.")] = False,
) -> None:
    """List each registered planner: name, target, parameter namespace and what it is."""
    from dwatune.profiles import planner_table

    with user_errors(ctx):
        rows = planner_table()
    if json_out:
        typer.echo(json.dumps(rows, indent=2))
        return
    table = Table(show_edge=False, pad_edge=False)
    table.add_column("planner", no_wrap=True)
    table.add_column("namespace", no_wrap=True)
    table.add_column("what it is")
    for row in rows:
        table.add_row(*(escape(row[k]) for k in ("name", "namespace", "about")))
    print_table(table)
    stdout.print(
        "--json shows each one's module:Class. A plugin registers in the entry-point group "
        "dwatune.planners, or is named as package.module:Class."
    )
