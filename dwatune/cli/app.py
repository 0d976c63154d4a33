"""The typer application: global options and the registry of commands.

The command modules import only typer, rich and the option declarations at the top; each
command imports the library it needs when it runs, so ``dwatune --help`` and ``dwatune info``
start without numba, matplotlib or the replay stack.
"""

from __future__ import annotations

from typing import Annotated

import typer

from dwatune import __version__
from dwatune.cli import (
    bench,
    info,
    make_sample,
    planners,
    plot_replay,
    plot_run,
    plot_window,
    profile,
    replay,
    scenarios,
    simulate,
    sweep,
    tick,
    ticks,
)
from dwatune.cli._common import Command, Group, configure_logging

app = typer.Typer(
    name="dwatune",
    help="Tune mobile-robot local planners offline, on ROS recordings.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    cls=Group,
)
app.command("replay", cls=Command)(replay.command)
app.command("plot-replay", cls=Command)(plot_replay.command)
app.command("info", cls=Command)(info.command)
app.command("ticks", cls=Command)(ticks.command)
app.command("make-sample", cls=Command)(make_sample.command)
app.command("planners", cls=Command)(planners.command)
app.add_typer(profile.app, name="profile")
app.command("tick", cls=Command)(tick.command)
app.command("plot-window", cls=Command)(plot_window.command)
app.command("simulate", cls=Command)(simulate.command)
app.command("scenarios", cls=Command)(scenarios.command)
app.command("plot-run", cls=Command)(plot_run.command)
app.add_typer(bench.app, name="bench")
app.command("sweep", cls=Command)(sweep.command)
app.command("sweep-report", cls=Command)(sweep.report_command)
app.command("plot-sweep", cls=Command)(sweep.plot_command)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dwatune {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    ctx: typer.Context,
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks of user errors.")] = False,
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    ctx.obj = {"debug": debug}
    configure_logging(debug)


def main() -> None:
    """Entry point of the ``dwatune`` console script."""
    app(prog_name="dwatune")
