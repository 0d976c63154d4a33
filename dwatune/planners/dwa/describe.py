"""DWAPlannerROS's description of a tick for ``plot-window`` (its ``describe``)."""

from __future__ import annotations

from dwatune.planners.description import (
    DynamicWindow,
    SlowSet,
    VelocitySpace,
    WindowDescription,
)
from dwatune.planners.dwa.params import DWAParams
from dwatune.types import Decision, PlannerInput


def dwa_description(
    p: DWAParams, sim_period: float, inp: PlannerInput | None, decision: Decision | None
) -> WindowDescription:
    """Vs: the limits cut by max_vel_trans, too slow within min_vel_trans (and min_vel_theta);
    Vd over one period h with use_dwa, else sim_time; sampled: the bounds of the tick's sample
    grid (its window's ends are samples)."""
    ns = DWAParams.NAMESPACE
    slow = None
    if p.min_vel_trans >= 0.0 and p.min_vel_theta >= 0.0:
        slow = SlowSet(
            p.min_vel_trans,
            p.min_vel_theta,
            label="min_vel_trans (too slow inside\nif |ω| < min_vel_theta too)",
            box_label="too slow: |v| < min_vel_trans\nand |ω| < min_vel_theta",
        )
    space = VelocitySpace(
        lo=(p.min_vel_x, p.min_vel_y, -p.max_vel_theta),
        hi=(p.max_vel_x, p.max_vel_y, p.max_vel_theta),
        max_speed=p.max_vel_trans if p.max_vel_trans >= 0.0 else None,
        slow=slow,
    )
    acc = (p.acc_lim_x, p.acc_lim_y, p.acc_lim_theta)
    no_vy = None
    if p.max_vel_y == 0.0 and p.min_vel_y == 0.0:
        no_vy = f"{ns}.max_vel_y = min_vel_y = 0 (a differential robot), so every sample has vy 0"
    view = "vx-vy" if no_vy is None and p.vy_samples > 1 else "vx-omega"
    window = None
    if inp is not None:
        horizon, name = (sim_period, "h") if p.use_dwa else (p.sim_time, "sim_time")
        centre = (float(inp.velocity[0]), float(inp.velocity[1]), float(inp.velocity[2]))
        s = None if decision is None or decision.mode != "sampling" else decision.samples
        lo = hi = None
        if s is not None and len(s):
            lo = (float(s.vx.min()), float(s.vy.min()), float(s.omega.min()))
            hi = (float(s.vx.max()), float(s.vy.max()), float(s.omega.max()))
        note = "" if p.use_dwa else "vx, vy at most the goal distance / sim_time"
        window = DynamicWindow(centre, acc, horizon, name, lo, hi, note)
    return WindowDescription(space, view, no_vy, window, braking=acc, rollout_time=p.sim_time)
