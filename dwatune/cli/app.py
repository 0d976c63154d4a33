"""The typer application: global options and the registry of commands."""

from __future__ import annotations

from typing import Annotated

import typer

import dwatune.cli.plot_window as plot_window
import dwatune.cli.simulate as simulate
import dwatune.cli.sweep as sweep
from dwatune import __version__
from dwatune.cli import info, make_sample, planners, plot_replay, profile, replay, tick, ticks
from dwatune.cli._common import configure_logging

app = typer.Typer(
    name="dwatune",
    help="Tune mobile-robot local planners offline, on ROS recordings.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
app.command("replay")(replay.command)
app.command("plot-replay")(plot_replay.command)
app.command("info")(info.command)
app.command("ticks")(ticks.command)
app.command("make-sample")(make_sample.command)
app.command("planners")(planners.command)
app.add_typer(profile.app, name="profile")
app.command("tick")(tick.command)
app.command("plot-window")(plot_window.command)
app.command("simulate")(simulate.command)
app.command("sweep")(sweep.command)
app.command("sweep-report")(sweep.report_command)
app.command("plot-sweep")(sweep.plot_command)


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
