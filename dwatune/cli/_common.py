"""What every command shares: the error boundary and the consoles."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape

from dwatune.errors import DwatuneError

stdout = Console(highlight=False)
stderr = Console(stderr=True, highlight=False, soft_wrap=True)


def debug_enabled(ctx: typer.Context | None) -> bool:
    """Whether the global ``--debug`` flag was given to the invocation ``ctx`` belongs to."""
    node: Any = ctx
    while node is not None:
        if isinstance(node.obj, dict) and node.obj.get("debug"):
            return True
        node = node.parent
    return False


@contextmanager
def user_errors(ctx: typer.Context | None = None) -> Iterator[None]:
    """Turn a :class:`DwatuneError` into one red line on stderr and exit code 2.

    With ``--debug`` (seen through ``ctx``) the traceback is shown as well. Other exceptions
    are bugs and pass through.
    """
    try:
        yield
    except DwatuneError as err:
        if debug_enabled(ctx):
            stderr.print_exception()
        message = " ".join(str(err).split())
        stderr.print(f"[red]error:[/red] {escape(message)}")
        raise typer.Exit(code=2) from None


def configure_logging(debug: bool) -> None:
    """Send library log records to stderr: warnings by default, everything with ``--debug``."""
    logging.basicConfig(
        level=logging.DEBUG if debug else logging.WARNING,
        format="%(levelname)s: %(message)s",
    )
