"""How a planner describes its velocity search to ``plot-window`` (the planner protocol's
optional ``describe``).

A :class:`WindowDescription` says, in the planner's own terms, what the design chapter's
velocity sets are for one tick: ``Vs``, the configured search space (:class:`VelocitySpace`);
``Vd``, the dynamic window around the measured velocity (:class:`DynamicWindow`), with the box
the planner really sampled this tick (after its goal clamp, escape or reversed window); the
braking accelerations of ``Va``; and the plane it samples in. Everything is plain floats, so a
plugin fills it without importing dwatune's planners.
"""

from __future__ import annotations

from dataclasses import dataclass

Axes3 = tuple[float, float, float]
"""One value per velocity axis: (vx, vy, omega)."""

VIEWS = ("vx-vy", "vx-omega")


@dataclass(frozen=True, slots=True)
class SlowSet:
    """Velocities a planner refuses (or raises) as too slow: ``|(vx, vy)| < speed``, and
    ``|omega| < omega`` too where ``omega`` is given.

    ``label`` is the legend's text for the speed circle (vx-vy); ``box_label`` for the box
    ``|vx| < speed and |omega| < omega`` (vx-omega, drawn only with ``omega``).
    """

    speed: float
    omega: float | None = None
    label: str = "too slow inside"
    box_label: str = "too slow"


@dataclass(frozen=True, slots=True)
class VelocitySpace:
    """``Vs``: the box ``lo``..``hi`` per axis, cut in the vx-vy plane by the translational
    speed circle ``max_speed`` (which also bounds vx in the vx-omega plane) or by two
    half-ellipses (semi-axes forward, backward, lateral: revisited-dwa's admissible set);
    ``slow`` what is too slow within it."""

    lo: Axes3
    hi: Axes3
    max_speed: float | None = None
    ellipse: Axes3 | None = None
    slow: SlowSet | None = None


@dataclass(frozen=True, slots=True)
class DynamicWindow:
    """``Vd``: the measured velocity ``centre`` plus or minus ``accelerations`` times
    ``horizon`` seconds (``horizon_name``: ``h``, one control period, or ``sim_time``).

    ``sampled_lo``/``sampled_hi`` bound the samples the planner drew from its window this tick
    (None: exactly ``Vs ∩ Vd``); ``sampled_note`` says why they differ from ``Vs ∩ Vd``
    (a goal clamp, an escape, a window reversed by a limit).
    """

    centre: Axes3
    accelerations: Axes3
    horizon: float
    horizon_name: str
    sampled_lo: Axes3 | None = None
    sampled_hi: Axes3 | None = None
    sampled_note: str = ""

    def box(self, axes: tuple[int, int]) -> tuple[float, float, float, float]:
        """``(x0, x1, y0, y1)`` of the window in the plane of velocity components ``axes``."""
        i, j = axes
        ri, rj = self.accelerations[i] * self.horizon, self.accelerations[j] * self.horizon
        c = self.centre
        return (c[i] - ri, c[i] + ri, c[j] - rj, c[j] + rj)

    def sampled_box(self, axes: tuple[int, int]) -> tuple[float, float, float, float] | None:
        """``(x0, x1, y0, y1)`` of the sampled bounds in the plane of ``axes`` (ordered, so a
        reversed window reads as the span it sampled); None when not given."""
        if self.sampled_lo is None or self.sampled_hi is None:
            return None
        i, j = axes
        lo, hi = self.sampled_lo, self.sampled_hi
        return (
            min(lo[i], hi[i]),
            max(lo[i], hi[i]),
            min(lo[j], hi[j]),
            max(lo[j], hi[j]),
        )


@dataclass(frozen=True, slots=True)
class WindowDescription:
    """What a planner searched at one tick, for ``plot-window``.

    ``view`` is the plane it samples in (``vx-vy`` or ``vx-omega``); ``no_vy`` says why its
    samples cannot be shown in the vx-vy plane (None: they can), naming the parameter;
    ``window`` is None for a planner without one (eband); ``braking`` the accelerations the
    admissible set Va brakes with (None: Va is not drawn); ``rollout_time`` how long its
    rollouts last (sim_time; None: it has none, and a command is drawn held for a default).
    """

    space: VelocitySpace
    view: str = "vx-omega"
    no_vy: str | None = None
    window: DynamicWindow | None = None
    braking: Axes3 | None = None
    rollout_time: float | None = None

    @property
    def top_speed(self) -> float:
        """The fastest translation the planner may command (m/s)."""
        sp = self.space
        if sp.max_speed is not None and sp.max_speed > 0.0:
            return sp.max_speed
        return max(abs(sp.lo[0]), abs(sp.hi[0]))
