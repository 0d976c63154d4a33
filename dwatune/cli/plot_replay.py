"""``dwatune plot-replay DIR``: the figure of a replay's result folder (nothing is re-planned)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dwatune.cli._common import stdout, user_errors
from dwatune.errors import UsageError

FORMATS = (".png", ".svg", ".pdf")


def command(
    ctx: typer.Context,
    folder: Annotated[Path, typer.Argument(help="A folder written by `dwatune replay --out`.")],
    out: Annotated[
        Path | None, typer.Option(help="Figure file (.png, .svg, .pdf); default DIR/replay.png.")
    ] = None,
) -> None:
    """Draw commanded against recorded twists over time and the path with the marked ticks."""
    from dwatune.replay.results import read_run

    with user_errors(ctx):
        target = out or folder / "replay.png"
        if target.suffix.lower() not in FORMATS:
            msg = f"--out {target}: expected a {', '.join(FORMATS)} file"
            raise UsageError(msg)
        run = read_run(folder)
        if run.ticks.empty:
            msg = f"{folder}: the replay has no ticks to draw"
            raise UsageError(msg)
        from dwatune.plots.replay import save_replay_figure

        try:
            save_replay_figure(run, target)
        except OSError as err:
            msg = f"cannot write {target}: {err.strerror or err}"
            raise UsageError(msg) from err
    stdout.print(f"wrote {target}")
