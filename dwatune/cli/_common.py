"""What every command shares: the error boundary, the consoles and the log handler.

Output never depends on the terminal's width where a script may read it: text is never wrapped
(``soft_wrap``), and when a stream is not a terminal (a pipe, a file, a test) its console has no
width limit, so tables are never squeezed or truncated whatever ``COLUMNS`` says. On a terminal
tables fit its width by wrapping their note columns only (:func:`print_table`).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import typer
from rich.console import Console, ConsoleDimensions
from rich.markup import escape
from rich.measure import Measurement
from rich.table import Table
from typer.core import TyperCommand, TyperGroup, TyperOption

from dwatune.errors import DwatuneError

#: The width of a console that is not a terminal: wide enough for any cell (paths included).
UNBOUNDED = 100_000


class _Console(Console):
    """A console whose width is the terminal's, or unbounded when it writes to no terminal."""

    @property
    def size(self) -> ConsoleDimensions:
        dims = super().size
        if not self.is_terminal:
            return ConsoleDimensions(UNBOUNDED, dims.height)
        # COLUMNS read when printing, not when the module was imported (rich fixes it then),
        # so one process that runs commands under several widths (the tests) sees each.
        columns = os.environ.get("COLUMNS", "")
        return ConsoleDimensions(int(columns), dims.height) if columns.isdigit() else dims

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        self._width, self._height = new_size


stdout = _Console(highlight=False, soft_wrap=True)
stderr = _Console(stderr=True, highlight=False, soft_wrap=True)


def print_table(table: Table, console: Console | None = None) -> None:
    """Print ``table`` with every cell whole.

    When the table is wider than the terminal, only the columns that may wrap (not
    ``no_wrap``: notes) narrow, the widest first, never below their longest word; when that is
    not enough the table is printed wider than the terminal (which then wraps the lines) rather
    than cut a value, as rich's own fitting would.
    """
    out = console or stdout
    wide = out.options.update_width(UNBOUNDED)
    total = Measurement.get(out, wide, table).maximum
    if total <= out.width:
        out.print(table)
        return
    sizes = []
    for column in table.columns:
        cells = [Measurement.get(out, wide, c) for c in (column.header, *column.cells)]
        sizes.append((max(m.minimum for m in cells), max(m.maximum for m in cells)))
    overhead = total - sum(most for _, most in sizes)  # padding and column rules
    wraps = [i for i, column in enumerate(table.columns) if not column.no_wrap]
    fixed = sum(most for i, (_, most) in enumerate(sizes) if i not in wraps)
    widths = {i: sizes[i][1] for i in wraps}
    room = out.width - overhead - fixed
    while sum(widths.values()) > room:
        narrower = [i for i in wraps if widths[i] > sizes[i][0]]
        if not narrower:
            break
        widths[max(narrower, key=lambda i: widths[i])] -= 1
    for i, width in widths.items():
        table.columns[i].width = width
    table.width = overhead + fixed + sum(widths.values())
    out.print(table)


def _flags_as_flags(params: list[Any]) -> None:
    """Give every flag an empty metavar: typer's help would otherwise show them as ``<bool>``,
    as if they took a value."""
    for param in params:
        if isinstance(param, TyperOption) and param.is_flag and param.metavar is None:
            param.metavar = ""


class Command(TyperCommand):
    """A command whose help shows its flags (``--help`` included) as flags."""

    def get_params(self, ctx: Any) -> list[Any]:
        params = super().get_params(ctx)
        _flags_as_flags(params)
        return params


class Group(TyperGroup):
    """A command group whose help shows its flags as flags (as :class:`Command`)."""

    def get_params(self, ctx: Any) -> list[Any]:
        params = super().get_params(ctx)
        _flags_as_flags(params)
        return params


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


class _ConsoleHandler(logging.Handler):
    """Log records as ``LEVEL: message`` lines through the stderr console, so that a live
    progress bar on it moves below them instead of being written over."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            stderr.print(self.format(record), markup=False)
        except Exception:  # logging must never raise: report as logging does
            self.handleError(record)


def configure_logging(debug: bool) -> None:
    """Send dwatune's log records to stderr: warnings by default, everything with ``--debug``."""
    logger = logging.getLogger("dwatune")
    logger.setLevel(logging.DEBUG if debug else logging.WARNING)
    if not any(isinstance(h, _ConsoleHandler) for h in logger.handlers):
        handler = _ConsoleHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
        logger.addHandler(handler)
