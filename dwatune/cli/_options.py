"""Options shared by every command that reads a recording, and their translation to the library.

The library is imported inside the functions, so that registering the commands stays cheap.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dwatune.errors import UsageError

if TYPE_CHECKING:
    from dwatune.recording import ReadOptions
    from dwatune.recording.ticks import VelocitySource
    from dwatune.replay.run import ReplayOptions


Recordings = Annotated[
    list[Path],
    typer.Argument(
        help="Recordings: a .bag (split parts name_0.bag name_1.bag... form one), "
        "a ROS 2 bag folder, or a .mcap file.",
        show_default=False,
    ),
]
Distro = Annotated[
    str | None,
    typer.Option(
        help="Typestore for types the recording lacks (default: humble; noetic for ROS 1)."
    ),
]
ClockOpt = Annotated[
    str,
    typer.Option("--clock", help="Time line: 'header' (stamps where set) or 'receive'."),
]
OdomTopic = Annotated[str | None, typer.Option(help="Odometry topic (nav_msgs/Odometry).")]
ScanTopic = Annotated[
    list[str] | None, typer.Option(help="Laser scan topic; repeat for several scanners.")
]
PlanTopic = Annotated[str | None, typer.Option(help="Global plan topic (nav_msgs/Path).")]
CmdTopic = Annotated[str | None, typer.Option(help="Recorded command topic (Twist[Stamped]).")]
GoalTopic = Annotated[str | None, typer.Option(help="Goal topic (geometry_msgs/PoseStamped).")]
MapTopic = Annotated[str | None, typer.Option(help="Map topic (nav_msgs/OccupancyGrid).")]
CostmapTopic = Annotated[str | None, typer.Option(help="Local costmap topic (OccupancyGrid).")]
StaticTf = Annotated[
    list[str] | None,
    typer.Option(
        "--static-tf",
        help="A transform the recording lacks, as PARENT,CHILD,X,Y,YAW (metres, radians); "
        "used only where the recording has no transform for CHILD.",
    ),
]
TfTolerance = Annotated[
    float, typer.Option(help="How far (s) a transform may be used outside its known times.")
]


def topic_overrides(
    odom: str | None = None,
    scans: list[str] | None = None,
    plan: str | None = None,
    cmd: str | None = None,
    goal: str | None = None,
    map_: str | None = None,
    costmap: str | None = None,
) -> dict[str, str | list[str]]:
    """The role overrides the user gave, keyed by role."""
    given = {
        "odom": odom,
        "scans": scans or None,
        "plan": plan,
        "cmd": cmd,
        "goal": goal,
        "map": map_,
        "costmap": costmap,
    }
    return {k: v for k, v in given.items() if v}


def parse_static_tf(values: list[str] | None) -> dict[tuple[str, str], tuple[float, float, float]]:
    """Parse ``PARENT,CHILD,X,Y,YAW`` strings.

    Raises:
        UsageError: A value is not in that form.
    """
    from dwatune.recording.streams import frame_name

    out: dict[tuple[str, str], tuple[float, float, float]] = {}
    for value in values or []:
        parts = [p.strip() for p in value.split(",")]
        try:
            parent, child = frame_name(parts[0]), frame_name(parts[1])
            x, y, yaw = (float(p) for p in parts[2:])
        except (ValueError, IndexError):
            msg = f"--static-tf {value!r}: expected PARENT,CHILD,X,Y,YAW (base_link,laser,0.3,0,0)"
            raise UsageError(msg) from None
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            msg = f"--static-tf {value!r}: X, Y and YAW must be finite numbers"
            raise UsageError(msg)
        out[(parent, child)] = (x, y, yaw)
    return out


def read_options(
    *,
    distro: str | None,
    clock: str,
    overrides: dict[str, str | list[str]],
    static_tf: list[str] | None,
    tf_tolerance: float,
) -> ReadOptions:
    """The library's :class:`ReadOptions` from the parsed command-line values."""
    from dwatune.recording import ReadOptions

    return ReadOptions(
        distro=distro,
        clock=clock,
        topics=overrides,
        static_tf=parse_static_tf(static_tf),
        tf_tolerance_s=tf_tolerance,
    )


def check_span(from_s: float | None, to_s: float | None) -> None:
    """Reject a ``--to`` that is not after ``--from`` (before the recording is read).

    Raises:
        UsageError: Naming the reversed order or the empty span.
    """
    if from_s is not None and to_s is not None and to_s <= from_s:
        why = "the order is reversed" if to_s < from_s else "the span is empty"
        msg = f"--to {to_s} must be after --from {from_s} ({why})"
        raise UsageError(msg)


PLANS = ("recorded", "odom-future")
COSTMAPS = ("scans", "recorded")
VELOCITIES = ("odometry", "poses")
FutureHorizon = Annotated[
    float | None,
    typer.Option(
        "--future-horizon",
        help="odom-future: metres of the driven path ahead in the plan, which then goes on "
        "straight off the costmap (default: half the costmap's smaller side).",
    ),
]
CmdHold = Annotated[
    float | None,
    typer.Option(
        "--cmd-hold",
        help="A recorded command counts for this many seconds (a base driver holds it until "
        "its timeout; default diff_drive_controller's 0.5 s).",
    ),
]
VelocityFrom = Annotated[
    str,
    typer.Option(
        "--velocity-from",
        help="The planners' velocity: 'odometry' (its twist) or 'poses' (derived from them).",
    ),
]


def replay_options(
    *,
    plan: str,
    costmap: str,
    read: ReadOptions,
    start_s: float | None = None,
    end_s: float | None = None,
    future_horizon_m: float | None = None,
    cmd_hold_s: float | None = None,
    velocity_from: str = "odometry",
) -> ReplayOptions:
    """The library's :class:`ReplayOptions` from ``--plan``, ``--costmap``, ``--from``, ``--to``,
    ``--future-horizon``, ``--cmd-hold`` and ``--velocity-from``.

    Raises:
        UsageError: A choice is not one of its choices, a number is out of range, or ``--to``
            is not after ``--from``.
    """
    from dwatune.replay.run import CostmapChoice, PlanChoice, ReplayOptions

    if future_horizon_m is not None and not (
        math.isfinite(future_horizon_m) and future_horizon_m > 0.0
    ):
        msg = f"--future-horizon {future_horizon_m}: expected a positive number of metres"
        raise UsageError(msg)
    if cmd_hold_s is not None and not cmd_hold_s >= 0.0:
        msg = f"--cmd-hold {cmd_hold_s}: expected 0 or more seconds"
        raise UsageError(msg)
    for flag, value, choices in (
        ("--plan", plan, PLANS),
        ("--costmap", costmap, COSTMAPS),
        ("--velocity-from", velocity_from, VELOCITIES),
    ):
        if value not in choices:
            msg = f"{flag} {value!r}: expected one of {', '.join(choices)}"
            raise UsageError(msg)
    check_span(start_s, end_s)
    plan_choice: PlanChoice = "odom-future" if plan == "odom-future" else "recorded"
    costmap_choice: CostmapChoice = "recorded" if costmap == "recorded" else "scans"
    velocity: VelocitySource = "poses" if velocity_from == "poses" else "odometry"
    return ReplayOptions(
        start_s,
        end_s,
        plan_choice,
        costmap_choice,
        read,
        future_horizon_m=future_horizon_m,
        **({} if cmd_hold_s is None else {"cmd_hold_s": cmd_hold_s}),
        velocity_from=velocity,
    )
