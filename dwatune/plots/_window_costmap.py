"""The costmap panel of ``plot-window``: the local costmap around the robot and the rollouts.

Artists carry gids: ``costmap``, ``plan``, ``local-goal``, ``rollouts-kept`` (one line per kept
sample with a rollout, coloured by total cost, cheapest on top), ``rollouts-collision``,
``chosen-rollout``, ``command-path`` (a command without a rollout, held for sim_time),
``bubbles`` (eband's band), ``footprint``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.colors import Colormap, Normalize
from matplotlib.patches import Circle, Polygon

from dwatune.costmap.clearance import constant_velocity_rollout
from dwatune.planners.shared.plan import transform_plan
from dwatune.plots._window_ticks import WindowTick
from dwatune.types import F64, Cost, SampleStatus

CHOSEN = "#e64980"
PLAN = "#1971c2"
BAND = "#0c8599"
# How long a command without a rollout (eband, stop, rotate) is drawn held, when the planner
# has no sim_time of its own (replay's horizon for such commands).
COMMAND_HORIZON_S = 1.7


def _palette() -> F64:
    """RGB (256, 3) per cost: free white, inflation greys, inscribed, lethal, unknown."""
    rgb = np.ones((256, 3))
    ramp = np.linspace(0.93, 0.62, 252)
    rgb[1:253] = np.stack([ramp, ramp, np.minimum(1.0, ramp + 0.03)], axis=1)
    rgb[int(Cost.INSCRIBED)] = (0.45, 0.47, 0.52)
    rgb[int(Cost.LETHAL)] = (0.05, 0.05, 0.05)
    rgb[int(Cost.UNKNOWN)] = (0.85, 0.79, 0.64)
    return rgb


_RGB = _palette()


def _horizon(tick: WindowTick) -> float:
    desc = tick.description
    if desc is None or desc.rollout_time is None:
        return COMMAND_HORIZON_S
    return float(desc.rollout_time)


def view_half_size(tick: WindowTick) -> float:
    """Half the side (m) of the square shown around the robot: what the fastest rollout reaches
    plus the footprint, within the costmap (the same for every tick of one profile)."""
    speed = 1.0 if tick.description is None else tick.description.top_speed
    reach = speed * _horizon(tick) + tick.profile.footprint.circumscribed_radius + 0.4
    cm = tick.input.costmap
    size = 0.5 * max(cm.size_x, cm.size_y) * cm.resolution
    return float(min(max(reach, 1.2), max(size, 1.2)))


def fit_half_size(tick: WindowTick) -> float:
    """Half the side (m) of the square around the robot that holds this tick's rollouts (or
    band) and the footprint with a margin, within the costmap."""
    inp, dec = tick.input, tick.decision
    parts = [tick.profile.footprint.placed(*(float(v) for v in inp.pose))]
    s = dec.samples
    if s is not None and s.rollouts is not None:
        parts += [r[:, :2] for r in s.rollouts if r.shape[0]]
    elif s is not None and s.chosen_rollout is not None:
        parts.append(s.chosen_rollout[:, :2])
    bubbles = dec.extras.get("bubbles")
    if bubbles is not None and len(bubbles):
        b = np.asarray(bubbles, dtype=np.float64)
        parts.append(np.concatenate([b[:, :2] - b[:, 2:3], b[:, :2] + b[:, 2:3]]))
    if np.any(dec.command != 0.0):
        horizon = _horizon(tick)
        parts.append(constant_velocity_rollout(inp.pose, dec.command, horizon, 0.05)[:, :2])
    pts = np.concatenate(parts)
    reach = float(np.max(np.abs(pts - inp.pose[:2]))) + 0.35
    cm = inp.costmap
    size = 0.5 * max(cm.size_x, cm.size_y) * cm.resolution
    return float(min(max(reach, 1.0), max(size, 1.0)))


def _lines(rollouts: tuple[F64, ...], idx: Any) -> list[F64]:
    return [rollouts[i][:, :2] for i in idx if rollouts[i].shape[0] > 0]


def _draw_rollouts(
    ax: Axes, tick: WindowTick, cmap: Colormap, norm: Normalize | None
) -> dict[str, Any]:
    out: dict[str, Any] = {}
    s = tick.decision.samples
    if s is None or s.rollouts is None:
        return out
    bad = np.flatnonzero((s.status == SampleStatus.COLLISION) | (s.status == SampleStatus.OFF_MAP))
    if bad.size:
        coll = LineCollection(
            _lines(s.rollouts, bad), colors="#fa5252", alpha=0.25, linewidths=0.6, zorder=2
        )
        coll.set_gid("rollouts-collision")
        coll.set_label(f"rollouts in collision: {len(coll.get_segments())}")
        out["rollouts-collision"] = ax.add_collection(coll)
    kept = np.flatnonzero(s.status == SampleStatus.KEPT)
    kept = kept[np.argsort(-s.total[kept], kind="stable")]
    kept = np.array([i for i in kept if s.rollouts[i].shape[0] > 0], dtype=np.intp)
    if kept.size:
        coll = LineCollection(
            _lines(s.rollouts, kept), cmap=cmap, norm=norm, linewidths=0.9, zorder=3
        )
        coll.set_array(s.total[kept])
        coll.set_gid("rollouts-kept")
        coll.set_label(f"kept rollouts (colour: cost): {kept.size}")
        out["rollouts-kept"] = ax.add_collection(coll)
    return out


def _draw_chosen(ax: Axes, tick: WindowTick) -> dict[str, Any]:
    s, dec = tick.decision.samples, tick.decision
    halo = [patheffects.Stroke(linewidth=4.5, foreground="white"), patheffects.Normal()]
    if s is not None and s.chosen_rollout is not None and s.chosen_rollout.shape[0] > 0:
        r = s.chosen_rollout
        (line,) = ax.plot(
            r[:, 0],
            r[:, 1],
            color=CHOSEN,
            lw=2.6,
            zorder=6,
            gid="chosen-rollout",
            label="chosen rollout",
            path_effects=halo,
        )
        return {"chosen-rollout": line}
    if not np.any(dec.command != 0.0):
        return {}
    horizon = _horizon(tick)
    path = constant_velocity_rollout(tick.input.pose, dec.command, horizon, tick.sim_period)
    (line,) = ax.plot(
        path[:, 0],
        path[:, 1],
        color=CHOSEN,
        lw=2.2,
        ls="--",
        zorder=6,
        gid="command-path",
        path_effects=halo,
        label=f"the command held {horizon:.1f} s (no rollout)",
    )
    return {"command-path": line}


def _draw_band(ax: Axes, tick: WindowTick) -> dict[str, Any]:
    bubbles = tick.decision.extras.get("bubbles")
    if bubbles is None or len(bubbles) == 0:
        return {}
    b = np.asarray(bubbles, dtype=np.float64)
    circles = [Circle((x, y), r) for x, y, r in b]
    coll = PatchCollection(circles, fc="#99e9f2", ec=BAND, alpha=0.35, lw=0.8, zorder=2)
    coll.set_gid("bubbles")
    coll.set_label(f"eband's band: {b.shape[0]} bubbles")
    ax.add_collection(coll)
    ax.plot(b[:, 0], b[:, 1], "-o", color=BAND, ms=2.5, lw=1.0, zorder=2.5)
    return {"bubbles": coll}


def _local_goal(ax: Axes, goal: F64, centre: F64, half: float, plan_end: bool) -> Any:
    """The local goal's marker; one beyond the view sits on its edge, toward the goal.
    ``plan_end``: the plan ends within the costmap, so the local goal is the plan's goal."""
    off = goal - centre
    far = float(np.max(np.abs(off)))
    away = float(np.hypot(*(goal - centre)))
    name = "goal: the plan's end" if plan_end else "local goal"
    label = f"{name} ({away:.2f} m off)" if plan_end else "local goal (plan leaves the costmap)"
    if far > half:
        off = off * (0.97 * half / far)
        label = f"{name} ({away:.1f} m off: at the edge)"
    at = centre + off
    return ax.scatter(
        [at[0]],
        [at[1]],
        marker="X",
        s=120,
        c=PLAN,
        edgecolors="white",
        linewidths=1.0,
        zorder=9,
        gid="local-goal",
        label=label,
        clip_on=False,
    )


def draw_costmap(
    ax: Axes, tick: WindowTick, cmap: Colormap, norm: Normalize | None, half: float
) -> dict[str, Any]:
    """Draw the costmap panel into ``ax``: a square of ``2 half`` metres around the robot;
    return its artists by gid."""
    cm, inp = tick.input.costmap, tick.input
    out: dict[str, Any] = {}
    extent = (
        cm.origin_x,
        cm.origin_x + cm.size_x * cm.resolution,
        cm.origin_y,
        cm.origin_y + cm.size_y * cm.resolution,
    )
    out["costmap"] = ax.imshow(
        _RGB[cm.data],
        origin="lower",
        extent=extent,
        interpolation="nearest",
        zorder=0,
        gid="costmap",
    )
    if inp.plan is not None and inp.plan.shape[0]:
        (out["plan"],) = ax.plot(
            inp.plan[:, 0],
            inp.plan[:, 1],
            color=PLAN,
            lw=1.6,
            zorder=4,
            gid="plan",
            label="global plan",
        )
        local = transform_plan(inp.plan, inp.pose, cm)
        if local.shape[0]:
            end = bool(np.allclose(local[-1, :2], inp.plan[-1, :2], rtol=0.0, atol=1e-9))
            out["local-goal"] = _local_goal(ax, local[-1, :2], inp.pose[:2], half, end)
    out.update(_draw_band(ax, tick))
    out.update(_draw_rollouts(ax, tick, cmap, norm))
    out.update(_draw_chosen(ax, tick))
    x, y, th = (float(v) for v in inp.pose)
    poly = tick.profile.footprint.placed(x, y, th)
    out["footprint"] = ax.add_patch(
        Polygon(
            poly,
            closed=True,
            fill=False,
            ec="black",
            lw=1.6,
            zorder=8,
            gid="footprint",
            label="footprint",
        )
    )
    nose = 0.8 * tick.profile.footprint.circumscribed_radius
    ax.annotate(
        "",
        (x + nose * math.cos(th), y + nose * math.sin(th)),
        (x, y),
        zorder=8,
        arrowprops={"arrowstyle": "->", "lw": 1.4, "color": "black"},
    )
    ax.set_xlim(x - half, x + half)
    ax.set_ylim(y - half, y + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"x [m] ({cm.frame_id})", fontsize=10.5)
    ax.set_ylabel(f"y [m] ({cm.frame_id})", fontsize=10.5)
    ax.tick_params(labelsize=9.5)
    ax.set_title("local costmap: lethal black, inscribed dark grey", fontsize=10.5)
    return out
