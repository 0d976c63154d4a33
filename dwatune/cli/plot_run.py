"""``dwatune plot-run DIR``: a simulated run on its map (``dwatune simulate --out DIR``)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dwatune.cli._common import stdout, user_errors
from dwatune.errors import UsageError


def command(
    ctx: typer.Context,
    folder: Annotated[Path, typer.Argument(help="A simulation folder (simulate --out).")],
    out: Annotated[
        Path | None, typer.Option(help="The PNG to write (default DIR/run.png).")
    ] = None,
    every: Annotated[
        float, typer.Option(help="Draw the footprint every this many simulated seconds.")
    ] = 1.0,
) -> None:
    """Draw the path on the map, the footprint at intervals, the plan, collisions and stuck
    points."""
    with user_errors(ctx):
        if not every > 0.0:
            msg = f"--every must be positive, got {every}"
            raise UsageError(msg)
        from dwatune.plots.run import plot_run, save
        from dwatune.simulate.runfolder import read_run

        run = read_run(folder)
        target = out or folder / "run.png"
        try:
            save(plot_run(run, every), target)
        except OSError as err:
            msg = f"{target}: cannot write the picture ({err.strerror or err})"
            raise UsageError(msg) from err
    stdout.print(f"wrote {target}", soft_wrap=True, markup=False)
