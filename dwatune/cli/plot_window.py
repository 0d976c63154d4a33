"""``dwatune plot-window``: one tick's velocity space, samples and rollouts, as a figure or GIF."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dwatune.cli import _options as o
from dwatune.cli._common import stdout, user_errors
from dwatune.cli.tick import PlannerOpt, ProfileOpt
from dwatune.errors import UsageError

if TYPE_CHECKING:
    from dwatune.types import F64

FIGURES = (".png", ".svg", ".pdf")

SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Override one key of the first planner, e.g. DWAPlannerROS.sim_time=2.0; "
        "repeatable (--compare-set overrides the compared one).",
    ),
]


def _numbers(flag: str, text: str, count: int, form: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        msg = f"{flag} {text!r}: expected {form}"
        raise UsageError(msg)
    return values


def _check_out(out: Path, animate: bool) -> None:
    suffix = out.suffix.lower()
    if animate and suffix != ".gif":
        msg = f"--out {out}: --animate writes a .gif file"
        raise UsageError(msg)
    if not animate and suffix not in FIGURES:
        msg = f"--out {out}: expected a {', '.join(FIGURES)} file (or --animate with a .gif)"
        raise UsageError(msg)


def _sides(
    planner: str,
    profile: list[Path] | None,
    sets: list[str] | None,
    compare: str | None,
    compare_profile: list[Path] | None,
    compare_set: list[str] | None,
) -> list[Any]:
    from dwatune.plots.window import Side

    first = Side(planner, tuple(profile or ()), tuple(sets or ()))
    if compare is None and not compare_profile and not compare_set:
        return [first]
    # --set is the first planner's: another planner's namespace would fail on the second.
    second = Side(
        compare or planner, tuple(compare_profile or profile or ()), tuple(compare_set or ())
    )
    return [first, second]


def _resolve(side: Any) -> tuple[Any, float]:
    """The side's planner description (its search space and plane, no tick yet) and its
    controller frequency; the profile and planner errors surface before any replay."""
    from dwatune.planners.base import build_planner, describe, load_planner
    from dwatune.profiles import resolve_profile

    cls = load_planner(side.planner)
    prof = resolve_profile(cls.Params, list(side.profiles), list(side.sets))
    return describe(build_planner(cls, prof.config())), prof.controller_frequency


def _describe(tick: Any) -> str:
    c = tick.decision.command
    when = f" at {tick.time_s:.2f} s" if tick.time_s is not None else ""
    s = tick.decision.samples
    n = f"{len(s)} samples, " if s is not None else ""
    return f"{tick.side.planner}{when} ({n}command {c[0]:+.3f}, {c[1]:+.3f}, {c[2]:+.3f})"


def command(
    ctx: typer.Context,
    planner: PlannerOpt,
    recordings: Annotated[
        list[Path] | None,
        typer.Argument(
            help="The recording (.bag parts, ROS 2 folder or .mcap); none with --velocity.",
            show_default=False,
        ),
    ] = None,
    profile: ProfileOpt = None,
    set_: SetOpt = None,
    at: Annotated[
        float | None, typer.Option("--at", help="The tick, seconds after the recording's start.")
    ] = None,
    view: Annotated[
        str | None,
        typer.Option(
            help="Velocity plane: vx-vy or vx-omega (default: vx-vy where the planner searches vy)."
        ),
    ] = None,
    zoom: Annotated[
        str | None,
        typer.Option(
            help="'window': around the samples (with an overview of Vs); 'limits': "
            "all of Vs (default: window; limits with --animate)."
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="Figure file (.png, .svg, .pdf; .gif with --animate).")
    ] = None,
    velocity: Annotated[
        str | None,
        typer.Option(help="No recording: plan once at this measured velocity VX,VY,OMEGA."),
    ] = None,
    pose: Annotated[
        str | None, typer.Option(help="With --velocity: the robot's pose X,Y,YAW (default: 0,0,0).")
    ] = None,
    costmap: Annotated[
        str,
        typer.Option(
            help="With a recording: 'scans' or 'recorded'. With --velocity: a map "
            "image (.pgm/.png, read as map_server does) (default: empty costmap)."
        ),
    ] = "scans",
    resolution: Annotated[
        float | None, typer.Option(help="With --costmap IMAGE: metres per pixel.")
    ] = None,
    origin: Annotated[
        str | None,
        typer.Option(help="With --costmap IMAGE: its lower-left corner X,Y (default: 0,0)."),
    ] = None,
    plan_to: Annotated[
        str | None,
        typer.Option(help="With --velocity: a straight plan to X,Y (default: straight ahead)."),
    ] = None,
    animate: Annotated[
        bool, typer.Option("--animate", help="Write a GIF of every tick from --from to --to.")
    ] = False,
    from_s: Annotated[
        float | None, typer.Option("--from", help="--animate: first tick (s after the start).")
    ] = None,
    to_s: Annotated[
        float | None, typer.Option("--to", help="--animate: last tick (s after the start).")
    ] = None,
    fps: Annotated[
        int | None, typer.Option(help="--animate: frames per second (default: real time, rounded).")
    ] = None,
    every: Annotated[int, typer.Option(help="--animate: draw every N-th tick.")] = 1,
    compare: Annotated[
        str | None, typer.Option(help="Also draw this planner at the same tick, below.")
    ] = None,
    compare_profile: Annotated[
        list[Path] | None,
        typer.Option(help="The compared side's profile files (default: the same as --profile)."),
    ] = None,
    compare_set: Annotated[
        list[str] | None,
        typer.Option(
            help="Override one key of the compared planner (--set is not applied to it); "
            "repeatable."
        ),
    ] = None,
    plan: Annotated[
        str, typer.Option(help="'recorded' plan, or 'odom-future' (the path the robot drove).")
    ] = "recorded",
    dpi: Annotated[
        float | None, typer.Option(help="Pixels per inch (default: 100; 72 for a GIF).")
    ] = None,
    distro: o.Distro = None,
    clock: o.ClockOpt = "header",
    odom_topic: o.OdomTopic = None,
    scan_topic: o.ScanTopic = None,
    plan_topic: o.PlanTopic = None,
    cmd_topic: o.CmdTopic = None,
    costmap_topic: o.CostmapTopic = None,
    static_tf: o.StaticTf = None,
    tf_tolerance: o.TfTolerance = 0.2,
) -> None:
    """Draw one tick's velocity space as the design chapter does (Vs, Vd, Va, Vr, the samples
    by status and cost), with the rollouts on the costmap."""
    from dwatune.plots import window as w

    with user_errors(ctx):
        target = out or Path("window.gif" if animate else "window.png")
        _check_out(target, animate)
        o.check_span(from_s, to_s)
        sides = _sides(planner, profile, set_, compare, compare_profile, compare_set)
        resolved = [_resolve(side) for side in sides]
        w.check_view([(side, r[0]) for side, r in zip(sides, resolved, strict=True)], view)
        chosen_zoom = zoom or ("limits" if animate else "window")
        if chosen_zoom not in w.ZOOMS:
            msg = f"--zoom {chosen_zoom!r}: expected one of {', '.join(w.ZOOMS)}"
            raise UsageError(msg)
        if velocity is not None:
            if recordings:
                msg = "give a recording or --velocity (no recording), not both"
                raise UsageError(msg)
            if animate or at is not None or from_s is not None or to_s is not None:
                msg = (
                    "--velocity plans one made-up tick: --at, --from, --to and --animate need "
                    "a recording"
                )
                raise UsageError(msg)
            ticks = _synthetic(sides, velocity, pose, costmap, resolution, origin, plan_to)
            w.save_window_figure(ticks, target, view, chosen_zoom, dpi or 100.0)
            stdout.print(f"wrote {target}: " + "; ".join(_describe(t) for t in ticks))
            return
        if not recordings:
            msg = "give a recording (REC --at T) or --velocity VX,VY,OMEGA"
            raise UsageError(msg)
        for flag, value in (
            ("--pose", pose),
            ("--origin", origin),
            ("--plan-to", plan_to),
            ("--resolution", resolution),
        ):
            if value is not None:
                msg = f"{flag} is for --velocity (no recording): a recording gives the robot's pose"
                raise UsageError(msg)
        overrides = o.topic_overrides(
            odom_topic, scan_topic, plan_topic, cmd_topic, costmap=costmap_topic
        )
        read = o.read_options(
            distro=distro,
            clock=clock,
            overrides=overrides,
            static_tf=static_tf,
            tf_tolerance=tf_tolerance,
        )
        options = o.replay_options(plan=plan, costmap=costmap, read=read)
        if animate:
            if at is not None:
                msg = "--animate draws --from T to --to T; --at is for one figure"
                raise UsageError(msg)
            rate = fps or max(1, round(resolved[0][1] / max(1, every)))
            primary = w.ticks_between(recordings, sides[0], from_s, to_s, options, every)
            if len(sides) == 1:
                frames: Any = ((t,) for t in primary)
            else:
                rest = w.ticks_between(recordings, sides[1], None, None, options)
                frames = w.paired(primary, rest)
            count = w.animate_window(frames, target, view, chosen_zoom, rate, dpi or 72.0)
            stdout.print(f"wrote {target}: {count} frames at {rate} fps")
            return
        if at is None:
            msg = "--at T is needed with a recording: the tick, seconds after its start"
            raise UsageError(msg)
        if from_s is not None or to_s is not None:
            msg = "--from and --to are for --animate; one figure is drawn --at T"
            raise UsageError(msg)
        ticks = [w.tick_at(recordings, side, at, options) for side in sides]
        w.save_window_figure(ticks, target, view, chosen_zoom, dpi or 100.0)
    stdout.print(f"wrote {target}: " + "; ".join(_describe(t) for t in ticks))


def _synthetic(
    sides: list[Any],
    velocity: str,
    pose: str | None,
    costmap: str,
    resolution: float | None,
    origin: str | None,
    plan_to: str | None,
) -> list[Any]:
    import numpy as np

    from dwatune.plots.window import synthetic_tick

    vel: F64 = np.array(_numbers("--velocity", velocity, 3, "VX,VY,OMEGA (m/s, m/s, rad/s)"))
    here = None if pose is None else np.array(_numbers("--pose", pose, 3, "X,Y,YAW (m, m, rad)"))
    image = None if costmap == "scans" else Path(costmap)
    if image is None and (resolution is not None or origin is not None):
        msg = "--resolution and --origin describe a map image: give it with --costmap FILE"
        raise UsageError(msg)
    if image is not None and not image.is_file():
        msg = f"--costmap {costmap}: no such map image (with --velocity, a .pgm or .png file)"
        raise UsageError(msg)
    corner = (0.0, 0.0) if origin is None else tuple(_numbers("--origin", origin, 2, "X,Y (m)"))
    goal = None if plan_to is None else tuple(_numbers("--plan-to", plan_to, 2, "X,Y (m)"))
    return [
        synthetic_tick(side, vel, here, image, resolution, corner, goal)  # type: ignore[arg-type]
        for side in sides
    ]
