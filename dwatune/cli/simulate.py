"""``dwatune simulate``: drive a planner in closed loop on a map and print the outcome."""

from __future__ import annotations

import json
from collections.abc import Sequence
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


def _pose_text(pose: Sequence[float]) -> str:
    return ", ".join(f"{v:.3f}" for v in pose)


def command(
    ctx: typer.Context,
    recording: Annotated[
        list[Path] | None,
        typer.Argument(
            help="A recording to simulate in (.bag parts, ROS 2 folder or .mcap): its /map or a "
            "map of its scans, its first pose and its goal (or last pose).",
            show_default=False,
        ),
    ] = None,
    map_file: Annotated[
        Path | None, typer.Option("--map", help="A map_server map.yaml (with its PGM/PNG image).")
    ] = None,
    start: Annotated[
        str | None,
        typer.Option(
            help="Start pose x,y,yaw in the map frame (m, rad); with REC, its first pose."
        ),
    ] = None,
    goal: Annotated[
        str | None,
        typer.Option(help="Goal x,y or x,y,yaw in the map frame; with REC, its goal or last pose."),
    ] = None,
    planner: Annotated[str, typer.Option(help="Local planner name (`dwatune planners`).")] = "",
    profile: Annotated[
        list[Path] | None,
        typer.Option(help="move_base parameter files, merged in order (repeatable)."),
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="Override KEY=VALUE (repeatable).")
    ] = None,
    timeout: Annotated[float, typer.Option(help="Simulated seconds before timing out.")] = 100.0,
    no_recovery: Annotated[
        bool, typer.Option("--no-recovery", help="Turn move_base's recoveries off.")
    ] = False,
    record: Annotated[
        Path | None,
        typer.Option(help="Write the run as a recording (.bag: ROS 1, .mcap: ROS 2) for replay."),
    ] = None,
    world: Annotated[
        str, typer.Option(help="With REC: the world from its map, its scans, or auto (map first).")
    ] = "auto",
    resolution: Annotated[
        float, typer.Option(help="With REC and --world scans: the map's cell size (m).")
    ] = 0.05,
    as_json: Annotated[bool, typer.Option("--json", help="Print the outcome as JSON.")] = False,
    out: Annotated[
        Path | None, typer.Option(help="Write the run (trace.parquet, world, outcome) here.")
    ] = None,
) -> None:
    """Drive the planner from the start to the goal on a simulated robot; print the outcome.

    The world is --map with --start and --goal, or a recording's (REC)."""
    with user_errors(ctx):
        from dwatune.simulate.run import run_simulation
        from dwatune.simulate.world import load_map

        if (not recording) == (map_file is None):
            msg = (
                "give a recording (REC) or --map, not both"
                if recording
                else "nothing to simulate in: give a recording (REC), or --map with --start"
                " and --goal"
            )
            raise UsageError(msg)
        if not planner:
            raise UsageError("--planner is required (`dwatune planners` lists them)")
        if world not in ("auto", "map", "scans"):
            msg = f"--world {world!r}: expected auto, map or scans"
            raise UsageError(msg)
        if not timeout > 0.0:
            msg = f"--timeout must be positive, got {timeout}"
            raise UsageError(msg)
        laser = None
        about: list[tuple[str, str]] = []
        if recording:
            from dwatune.simulate.mapping import recorded_task

            task = recorded_task(recording, world, resolution)  # type: ignore[arg-type]
            grid, laser = task.world, task.laser
            s = _numbers(start, "--start", (3,)) if start else list(task.start)
            g = _numbers(goal, "--goal", (2, 3)) if goal else list(task.goal)
            about = [
                ("world", f"{task.world_from} of {recording[0].name} ({grid.width} x {grid.height}"
                 f" cells of {grid.resolution:g} m, frame {task.frame})"),
                ("start", f"{_pose_text(s)}" + ("" if start else " (its first pose)")),
                ("goal", f"{_pose_text(g)}" + ("" if goal else f" ({task.goal_from})")),
            ]  # fmt: skip
        else:
            assert map_file is not None
            if start is None or goal is None:
                raise UsageError("--map needs --start x,y,yaw and --goal x,y[,yaw]")
            s = _numbers(start, "--start", (3,))
            g = _numbers(goal, "--goal", (2, 3))
            grid = load_map(map_file)
        result = run_simulation(
            grid, s, g, planner, profile or [], set_ or [], timeout, recovery=not no_recovery,
            record=record, laser=laser,
        )  # fmt: skip
        if out is not None:
            from dwatune.simulate.runfolder import save_simulation

            save_simulation(out, result, grid, planner, profile or [], set_ or [], s, g)
    o = result.outcome
    if as_json:
        stdout.print(json.dumps(o.as_dict(), indent=2), soft_wrap=True, markup=False)
        return
    rows = [
        *about,
        ("outcome", f"{o.status} ({o.reason})"),
        ("time", f"{o.time_s:.2f} s"),
        ("path length", f"{o.path_length_m:.2f} m"),
        ("min clearance", f"{o.min_clearance_m:.3f} m"),
        ("mean |dv/dt|", f"{o.mean_abs_accel:.3f} m/s^2 (yaw {o.mean_abs_accel_yaw:.3f} rad/s^2)"),
        ("mean |jerk|", f"{o.mean_abs_jerk:.2f} m/s^3 (yaw {o.mean_abs_jerk_yaw:.2f} rad/s^3)"),
        ("recoveries", str(o.recoveries)),
        ("BARN score", f"{o.barn_score:.4f} (reference length {o.reference_length_m:.2f} m)"),
    ]
    if record is not None:
        rows.append(("recording", str(record)))
    for name, value in rows:
        stdout.print(f"{name:14} {value}", soft_wrap=True, markup=False)
