"""TrajectoryPlanner's description of a tick for ``plot-window`` (its ``describe``)."""

from __future__ import annotations

from dwatune.planners.description import DynamicWindow, VelocitySpace, WindowDescription
from dwatune.planners.trajectory.candidates import parse_y_vels
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.types import Decision, PlannerInput

GOAL_CLAMP = "vx at most the goal distance / sim_time, near the goal"


def trajectory_description(
    p: TrajectoryParams,
    sim_period: float,
    inp: PlannerInput | None,
    decision: Decision | None,
) -> WindowDescription:
    """Vs: the (vx, ω) limits and, holonomic, the few vy it tries (y_vels and ±0.1); Vd over
    sim_time (one period h with ``dwa``); sampled: the tick's forward-block window."""
    ns = TrajectoryParams.NAMESPACE
    vy = (0.0, 0.0)
    if p.holonomic_robot:
        ys = [*parse_y_vels(p.y_vels), -0.1, 0.1]
        vy = (min(ys), max(ys))
    space = VelocitySpace(
        lo=(p.min_vel_x, vy[0], p.min_vel_theta), hi=(p.max_vel_x, vy[1], p.max_vel_theta)
    )
    acc = (p.acc_lim_x, p.acc_lim_y, p.acc_lim_theta)
    no_vy = None
    if not p.holonomic_robot:
        no_vy = f"{ns}.holonomic_robot is false, so TrajectoryPlanner samples no vy"
    window = None
    if inp is not None:
        horizon, name = (sim_period, "h") if p.dwa else (p.sim_time, "sim_time")
        centre = (float(inp.velocity[0]), float(inp.velocity[1]), float(inp.velocity[2]))
        sampled = None if decision is None else decision.extras.get("window")
        lo = hi = None
        if sampled is not None and len(sampled) == 4:
            # vy is not windowed: its few samples are fixed, drawn as Vs ∩ Vd.
            y0 = max(vy[0], centre[1] - acc[1] * horizon)
            y1 = min(vy[1], centre[1] + acc[1] * horizon)
            lo = (float(sampled[0]), y0, float(sampled[2]))
            hi = (float(sampled[1]), y1, float(sampled[3]))
        window = DynamicWindow(centre, acc, horizon, name, lo, hi, GOAL_CLAMP)
    return WindowDescription(space, "vx-omega", no_vy, window, braking=acc, rollout_time=p.sim_time)
