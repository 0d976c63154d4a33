"""revisited-dwa's description of a tick for ``plot-window`` (its ``describe``)."""

from __future__ import annotations

from typing import Any

from dwatune.planners.description import DynamicWindow, VelocitySpace, WindowDescription
from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.types import Decision, PlannerInput


def _pair(value: Any) -> tuple[float, float] | None:
    if isinstance(value, (list, tuple)) and len(value) == 2:
        return float(value[0]), float(value[1])
    return None


def revisited_description(
    p: RevisitedParams,
    sim_period: float,
    inp: PlannerInput | None,
    decision: Decision | None,
) -> WindowDescription:
    """Vs: the limits cut by the two half-ellipses (the tick's semi-axes, which widen while
    escaping); Vd over one period h; sampled: the tick's limits (``extras["limits"]``: the goal
    clamp and the escape's halved limits applied)."""
    ns = RevisitedParams.NAMESPACE
    lo_y = -p.max_vel_y if p.min_vel_y is None else p.min_vel_y
    limits = {} if decision is None else decision.extras.get("limits") or {}
    ellipse = None
    if p.admissible_set == "ellipse":
        axes = limits.get("axes", ())
        if len(axes) == 3:
            ellipse = (float(axes[0]), float(axes[1]), float(axes[2]))
        else:
            ellipse = (p.max_vel_x, abs(p.min_vel_x), p.max_vel_y)
    space = VelocitySpace(
        lo=(p.min_vel_x, lo_y, p.min_vel_theta),
        hi=(p.max_vel_x, p.max_vel_y, p.max_vel_theta),
        ellipse=ellipse,
    )
    acc = (p.acc_lim_x, p.acc_lim_y, p.acc_lim_theta)
    no_vy = None
    if p.max_vel_y == 0.0 and not p.min_vel_y:
        no_vy = f"{ns}.max_vel_y is 0 (a differential robot), so every sample has vy 0"
    view = "vx-vy" if no_vy is None and p.vy_samples > 1 else "vx-omega"
    window = None
    if inp is not None:
        centre = (float(inp.velocity[0]), float(inp.velocity[1]), float(inp.velocity[2]))
        vx, vy, w = (_pair(limits.get(k)) for k in ("vx", "vy", "omega"))
        lo = hi = None
        if vx is not None and vy is not None and w is not None:
            lo, hi = (vx[0], vy[0], w[0]), (vx[1], vy[1], w[1])
        note = (
            "escaping: limits halved, backward motion searched"
            if limits.get("escaping")
            else "vx limited so that the robot can stop at the goal within sim_time"
        )
        window = DynamicWindow(centre, acc, sim_period, "h", lo, hi, note)
    return WindowDescription(space, view, no_vy, window, braking=acc, rollout_time=p.sim_time)
