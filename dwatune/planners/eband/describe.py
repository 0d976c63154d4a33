"""eband's description for ``plot-window`` (its ``describe``): a search space, no window."""

from __future__ import annotations

from dwatune.planners.description import SlowSet, VelocitySpace, WindowDescription
from dwatune.planners.eband.params import EBandParams


def eband_description(p: EBandParams) -> WindowDescription:
    """Vs: the speed circle max_vel_lin (commands slower than min_vel_lin are raised to it) and
    max_vel_th; eband samples no velocities, so it has no dynamic window."""
    v = p.max_vel_lin
    slow = SlowSet(p.min_vel_lin, label="min_vel_lin (slower commands\nare scaled up to it)")
    space = VelocitySpace(
        lo=(-v, -v, -p.max_vel_th), hi=(v, v, p.max_vel_th), max_speed=v, slow=slow
    )
    no_vy = None
    if p.differential_drive:
        no_vy = f"{EBandParams.NAMESPACE}.differential_drive is true, so eband commands no vy"
    return WindowDescription(space, "vx-omega" if no_vy else "vx-vy", no_vy)
