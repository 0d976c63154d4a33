"""``dwatune scenarios DIR``: run the design chapter's findings as simulations; print the table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dwatune.cli._common import stdout, user_errors


def command(
    ctx: typer.Context,
    folder: Annotated[Path, typer.Argument(help="A scenario folder, or a folder of them.")],
    out: Annotated[
        Path, typer.Option(help="Where the table (CSV, JSON), pictures and runs go.")
    ] = Path("scenarios_out"),
    world: Annotated[
        list[str] | None,
        typer.Option(metavar="LABEL", help="Only the worlds with this label (repeatable)."),
    ] = None,
    run: Annotated[
        list[str] | None,
        typer.Option(metavar="LABEL", help="Only the runs with this label (repeatable)."),
    ] = None,
    as_markdown: Annotated[
        bool, typer.Option("--markdown", help="Print the tables as Markdown.")
    ] = False,
    generate: Annotated[
        bool,
        typer.Option("--generate", help="Write the shipped scenarios into FOLDER, run nothing."),
    ] = False,
) -> None:
    """Simulate every scenario of FOLDER; print each run's outcome and each finding."""
    with user_errors(ctx):
        if generate:
            from dwatune.simulate.scenario_worlds import generate as write_all

            for path in write_all(folder):
                stdout.print(f"wrote {path}", soft_wrap=True, markup=False)
            return
        from dwatune.cli._scenario_table import run_all

        run_all(folder, out, world, run, as_markdown)
