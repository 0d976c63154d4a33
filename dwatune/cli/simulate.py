"""``dwatune simulate``: drive a planner in closed loop on a map and print the outcome."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from dwatune.cli._common import stdout, user_errors
from dwatune.errors import UsageError


def _numbers(text: str, option: str, counts: tuple[int, ...]) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in counts:
        shape = " or ".join({2: "x,y", 3: "x,y,yaw"}[c] for c in counts)
        msg = f"{option} {text!r}: expected {shape} (numbers, comma-separated)"
        raise UsageError(msg)
    return values


def command(
    ctx: typer.Context,
    map_file: Annotated[
        Path, typer.Option("--map", help="A map_server map.yaml (with its PGM/PNG image).")
    ],
    start: Annotated[str, typer.Option(help="Start pose x,y,yaw in the map frame (m, rad).")],
    goal: Annotated[str, typer.Option(help="Goal x,y or x,y,yaw in the map frame.")],
    planner: Annotated[str, typer.Option(help="Local planner name (`dwatune planners`).")],
    profile: Annotated[
        list[Path],
        typer.Option(help="move_base parameter files, merged in order (repeatable)."),
    ],
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="Override KEY=VALUE (repeatable).")
    ] = None,
    timeout: Annotated[float, typer.Option(help="Simulated seconds before timing out.")] = 100.0,
    no_recovery: Annotated[
        bool, typer.Option("--no-recovery", help="Turn move_base's recoveries off.")
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the outcome as JSON.")] = False,
    out: Annotated[
        Path | None, typer.Option(help="Write the run (trace.parquet, world, outcome) here.")
    ] = None,
) -> None:
    """Drive the planner from --start to --goal on a simulated robot; print the outcome."""
    with user_errors(ctx):
        from dwatune.simulate.run import run_simulation
        from dwatune.simulate.world import load_map

        s = _numbers(start, "--start", (3,))
        g = _numbers(goal, "--goal", (2, 3))
        if not timeout > 0.0:
            msg = f"--timeout must be positive, got {timeout}"
            raise UsageError(msg)
        world = load_map(map_file)
        result = run_simulation(
            world, s, g, planner, profile, set_ or [], timeout, recovery=not no_recovery
        )
        if out is not None:
            from dwatune.simulate.runfolder import save_simulation

            save_simulation(out, result, world, planner, profile, set_ or [], s, g)
    o = result.outcome
    if as_json:
        stdout.print(json.dumps(o.as_dict(), indent=2), soft_wrap=True, markup=False)
        return
    rows = [
        ("outcome", f"{o.status} ({o.reason})"),
        ("time", f"{o.time_s:.2f} s"),
        ("path length", f"{o.path_length_m:.2f} m"),
        ("min clearance", f"{o.min_clearance_m:.3f} m"),
        ("mean |dv/dt|", f"{o.mean_abs_accel:.3f} m/s^2 (yaw {o.mean_abs_accel_yaw:.3f} rad/s^2)"),
        ("mean |jerk|", f"{o.mean_abs_jerk:.2f} m/s^3 (yaw {o.mean_abs_jerk_yaw:.2f} rad/s^3)"),
        ("recoveries", str(o.recoveries)),
        ("BARN score", f"{o.barn_score:.4f} (reference length {o.reference_length_m:.2f} m)"),
    ]
    for name, value in rows:
        stdout.print(f"{name:14} {value}", soft_wrap=True, markup=False)
