"""Which topic fills which role: found by message type, with the name as tie-breaker.

Each role lists the types it accepts and name patterns that make a topic a better (or an
excluded) candidate. A user's ``--odom-topic`` and friends override the choice.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from dwatune.errors import RecordingError
from dwatune.recording.source import TopicMeta

ODOM = "nav_msgs/msg/Odometry"
SCAN = "sensor_msgs/msg/LaserScan"
PATH = "nav_msgs/msg/Path"
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
GRID = "nav_msgs/msg/OccupancyGrid"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF = "tf2_msgs/msg/TFMessage"


@dataclass(frozen=True, slots=True)
class RoleRule:
    """How to find one role: accepted types, preferred names (best first), excluded names."""

    types: tuple[str, ...]
    prefer: tuple[str, ...] = ()
    exclude: tuple[str, ...] = ()
    name_required: bool = False

    def rank(self, topic: str) -> int | None:
        """Rank of a topic of an accepted type: 0 best; None when its name excludes it."""
        if any(re.search(p, topic) for p in self.exclude):
            return None
        for i, pattern in enumerate(self.prefer):
            if re.search(pattern, topic):
                return i
        return None if self.name_required else len(self.prefer)


RULES: dict[str, RoleRule] = {
    "odom": RoleRule((ODOM,), (r"^/?odom$", r"odom(etry)?/filtered", r"odom")),
    "plan": RoleRule(
        (PATH,),
        (r"^/?plan$", r"global_plan", r"NavfnROS/plan", r"GlobalPlanner/plan", r"/plan$"),
        exclude=(r"local_plan", r"local", r"trajector"),
    ),
    "cmd": RoleRule(
        (TWIST, TWIST_STAMPED),
        (r"^/?cmd_vel$", r"cmd_vel$", r"cmd_vel", r"cmd"),
        exclude=(r"teleop", r"joy"),
    ),
    "costmap": RoleRule((GRID,), (r"local_costmap/costmap$", r"local_costmap"), name_required=True),
    "map": RoleRule((GRID,), (r"^/?map$", r"/map$"), exclude=(r"costmap",), name_required=True),
    "goal": RoleRule(
        (POSE_STAMPED,),
        (r"move_base_simple/goal$", r"^/?goal_pose$", r"goal"),
        exclude=(r"current_goal",),
        name_required=True,
    ),
    "tf": RoleRule((TF,), (r"^/?tf$",), name_required=True),
    "tf_static": RoleRule((TF,), (r"^/?tf_static$",), name_required=True),
}
SCAN_RULE = RoleRule((SCAN,), (r"(^|/)scan$", r"(^|/)scan[^/]*$"), exclude=(r"stable_scan",))


@dataclass(frozen=True, slots=True)
class Roles:
    """The topic chosen for each role (None: the recording has none), and the scan topics."""

    odom: str | None = None
    scans: tuple[str, ...] = ()
    plan: str | None = None
    cmd: str | None = None
    costmap: str | None = None
    map: str | None = None
    goal: str | None = None
    tf: str | None = None
    tf_static: str | None = None
    by_type_only: frozenset[str] = field(default_factory=frozenset)

    def clock_preference(self) -> list[str]:
        """Topics whose header time base the replay's clock prefers, best first."""
        return [t for t in (self.odom, *self.scans, self.tf, self.plan, self.cmd, self.goal) if t]

    def as_dict(self) -> dict[str, str | list[str] | None]:
        """The roles as a plain dict, for JSON and tables."""
        out: dict[str, str | list[str] | None] = {"scans": list(self.scans)}
        for role in RULES:
            out[role] = getattr(self, role)
        return out


def _choose(rule: RoleRule, candidates: Sequence[TopicMeta]) -> tuple[str | None, bool]:
    # A topic without messages is only chosen when there is nothing else.
    ranked = [
        (c.count == 0, rank, -c.count, c.name)
        for c in candidates
        if c.msgtype in rule.types and (rank := rule.rank(c.name)) is not None
    ]
    if not ranked:
        return None, False
    _, rank, _, name = min(ranked)
    return name, rank == len(rule.prefer)


def assign_roles(
    topics: Mapping[str, TopicMeta],
    overrides: Mapping[str, str | Sequence[str] | None] | None = None,
    *,
    recording: str = "recording",
) -> Roles:
    """Choose a topic for every role; ``overrides`` (role -> topic, or topics for ``scans``) win.

    Topics that do not decode are never chosen by default.

    Raises:
        RecordingError: An override names a topic the recording does not have, or has a type the
            role cannot use.
    """
    overrides = dict(overrides or {})
    usable = [t for t in topics.values() if t.decodes]
    chosen: dict[str, str | None] = {}
    by_type: set[str] = set()
    for role, rule in RULES.items():
        forced = overrides.get(role)
        if isinstance(forced, str):
            chosen[role] = _check_override(role, forced, rule.types, topics, recording)
            continue
        name, loose = _choose(rule, usable)
        chosen[role] = name
        if loose and name is not None:
            by_type.add(role)
    forced_scans = overrides.get("scans")
    if forced_scans:
        names = [forced_scans] if isinstance(forced_scans, str) else list(forced_scans)
        scans = tuple(
            _check_override("scans", n, SCAN_RULE.types, topics, recording) for n in names
        )
    else:
        scans = _default_scans(usable)
    return Roles(scans=scans, by_type_only=frozenset(by_type), **chosen)


def _default_scans(usable: Sequence[TopicMeta]) -> tuple[str, ...]:
    """Every scanner named ``scan`` (``/scan``, ``/front/scan``, ``/rear/scan``); else every one
    named ``scan*`` (``/scan_front``, ``/scan_rear``); else the busiest laser topic.

    Several topics of one scanner (``/scan_front`` and ``/scan_front_filtered``) are told apart
    by their frame once decoded (:func:`one_topic_per_frame`).
    """
    lasers = sorted(t.name for t in usable if t.msgtype in SCAN_RULE.types and t.count)
    for tier in range(len(SCAN_RULE.prefer)):
        named = [n for n in lasers if SCAN_RULE.rank(n) == tier]
        if named:
            return tuple(named)
    counts = {t.name: t.count for t in usable}
    kept = sorted((n for n in lasers if SCAN_RULE.rank(n) is not None), key=lambda n: -counts[n])
    return tuple(kept[:1])


def one_topic_per_frame(scans: Sequence[str], frames: Mapping[str, str | None]) -> tuple[str, ...]:
    """``scans`` without the later topics whose frame an earlier one already has."""
    seen: set[str] = set()
    kept = []
    for topic in scans:
        frame = frames.get(topic)
        if frame is not None and frame in seen:
            continue
        if frame is not None:
            seen.add(frame)
        kept.append(topic)
    return tuple(kept)


def _check_override(
    role: str, topic: str, types: tuple[str, ...], topics: Mapping[str, TopicMeta], recording: str
) -> str:
    meta = topics.get(topic) or topics.get("/" + topic.lstrip("/"))
    if meta is None:
        near = difflib.get_close_matches(topic, list(topics), n=1, cutoff=0.5)
        hint = f"; did you mean {near[0]}?" if near else f"; it has {', '.join(sorted(topics))}"
        flag = "scan" if role == "scans" else role.replace("_", "-")
        msg = f"{recording}: no topic {topic} for --{flag}-topic{hint}"
        raise RecordingError(msg)
    if meta.msgtype not in types:
        msg = (
            f"{recording}: topic {meta.name} is {meta.msgtype}, but the {role} role needs "
            f"{' or '.join(types)}"
        )
        raise RecordingError(msg)
    if not meta.decodes:
        msg = f"{recording}: topic {meta.name} cannot be decoded: {meta.why_not}"
        raise RecordingError(msg)
    return meta.name
