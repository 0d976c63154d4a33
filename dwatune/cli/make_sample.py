"""``dwatune make-sample``: write the deterministic door-run sample recordings and a manifest."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dwatune.cli._common import stdout, user_errors


def command(
    ctx: typer.Context,
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Folder to write the recordings and MANIFEST.md.")
    ] = Path("recordings"),
    seed: Annotated[
        int | None,
        typer.Option(
            help="Seed of the scan noise and latency jitter (default: the shipped samples')."
        ),
    ] = None,
) -> None:
    """Write the door run as a ROS 1 bag, a ROS 2 bag (mcap) and a plain MCAP file."""
    from dwatune.samples import DEFAULT_SEED, make_door_samples

    with user_errors(ctx):
        files = make_door_samples(out, seed=DEFAULT_SEED if seed is None else seed)
    for f in files:
        stdout.print(f"{out / f.path}  {f.size} bytes  sha256 {f.sha256}")
    stdout.print(f"{out / 'MANIFEST.md'}")
