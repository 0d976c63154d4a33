"""Revisited DWA's search space (planners.md section 6 steps 1-5): limits and sample loop."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.planners.revisited_dwa.window import (
    RevisitedLimits,
    sample_velocities,
    stepped,
    tick_limits,
)
from tests.reference import revisited as ref

H = 0.05
TOL = 1e-9


def vel(vx: float = 0.0, vy: float = 0.0, w: float = 0.0) -> np.ndarray:
    return np.array([vx, vy, w], dtype=np.float64)


def norm(lim: RevisitedLimits, vx: float, vy: float) -> float:
    """The ellipse's left-hand side, vx allowed the rounding of accumulated steps (1e-12)."""
    axis = lim.forward_axis if vx >= 0.0 else lim.backward_axis
    vx = math.copysign(max(0.0, abs(vx) - 1e-12), vx)
    rx = vx / axis if axis > 0.0 else (0.0 if vx == 0.0 else math.inf)
    return rx * rx + (vy / lim.lateral_axis) ** 2


# --- per-tick limits ---------------------------------------------------------------------------


def test_limits_goal_clamp_and_window() -> None:
    p = RevisitedParams(min_vel_x=-0.2)
    # 0.51 m to go in 1.7 s: at most 0.3 m/s on each axis, backward at most 0.2 (MIN_Vx).
    lim = tick_limits(p, vel(0.25, 0.0, 0.5), 0.51, False, H)
    assert lim.max_vx == pytest.approx(0.3)
    assert lim.min_vx == pytest.approx(0.25 - 2.5 * H)
    assert lim.max_vy == pytest.approx(2.5 * H)
    assert lim.min_vy == pytest.approx(-2.5 * H)
    assert lim.max_w == pytest.approx(0.5 + 3.2 * H)
    assert lim.min_w == pytest.approx(0.5 - 3.2 * H)
    assert (lim.vx_samples, lim.vy_samples, lim.vtheta_samples) == (20, 10, 20)
    assert (lim.forward_axis, lim.backward_axis, lim.lateral_axis) == (0.55, 0.2, 0.5)
    # Near the goal min_vx is clamped to d / T from above, even when MIN_Vx is 0.
    near = tick_limits(replace(p, min_vel_x=0.0), vel(), 0.017, False, 10.0)
    assert near.min_vx == pytest.approx(0.0)
    assert near.max_vx == pytest.approx(0.01)
    assert near.min_vy == pytest.approx(-0.5)


def test_limits_without_goal_use_configured_min_vel_y() -> None:
    p = RevisitedParams(min_vel_y=-0.2)
    lim = tick_limits(p, vel(), None, False, 1.0)
    assert (lim.min_vx, lim.max_vx, lim.min_vy, lim.max_vy) == (0.0, 0.55, -0.2, 0.5)
    assert tick_limits(RevisitedParams(), vel(), None, False, 1.0).min_vy == -0.5


def test_limits_reversed_window_decelerates() -> None:
    # Moving at 0.5 m/s, 0.3 m from the goal: the sweep runs from vx - a h down to d / T.
    lim = tick_limits(RevisitedParams(), vel(0.5), 0.3, False, H)
    assert lim.min_vx == pytest.approx(0.375)
    assert lim.max_vx == pytest.approx(0.3 / 1.7)
    vx = stepped(lim.min_vx, lim.max_vx, 5)
    assert vx[0] == lim.min_vx
    assert np.all(np.diff(vx) < 0)


def test_limits_escape_halves_and_doubles() -> None:
    p = RevisitedParams()
    lim = tick_limits(p, vel(), 5.0, True, 1.0)
    assert lim.escaping
    assert (lim.max_vx, lim.min_vx) == (0.275, -0.275)
    assert (lim.max_vy, lim.min_vy) == (0.275, -0.275)
    assert (lim.max_w, lim.min_w) == (0.5, -1.0)
    assert (lim.vx_samples, lim.vy_samples, lim.vtheta_samples) == (40, 20, 40)
    # MIN_Vx = 0: the backward half-ellipse takes the escape's |min_vx| as its semi-axis.
    assert lim.backward_axis == 0.275
    assert tick_limits(replace(p, min_vel_x=-0.4), vel(), 5.0, True, 1.0).backward_axis == 0.4


def test_stepped_accumulates_like_the_original() -> None:
    got = stepped(-0.3, 0.7, 7)
    want = [-0.3]
    for _ in range(6):
        want.append(want[-1] + 1.0 / 6)
    assert got.tolist() == want
    assert stepped(0.2, 0.9, 1).tolist() == [0.2]
    assert 0.0 not in stepped(-0.25, 0.25, 4).tolist()


# --- the sample loop ---------------------------------------------------------------------------

axis = st.floats(0.05, 2.0)
frac = st.floats(0.0, 1.0)


@st.composite
def scenes(draw: st.DrawFn, admissible: str = "ellipse") -> tuple[RevisitedParams, np.ndarray]:
    """Random limits and where the velocity lies in them (three fractions in [0, 1])."""
    max_vx, max_vy, max_w = draw(axis), draw(axis), draw(st.floats(0.1, 3.0))
    p = RevisitedParams(
        max_vel_x=max_vx,
        min_vel_x=-draw(frac) * 0.9 * max_vx,
        max_vel_y=max_vy,
        max_vel_theta=max_w,
        min_vel_theta=-draw(frac) * max_w,
        acc_lim_x=draw(st.floats(0.1, 10.0)),
        acc_lim_y=draw(st.floats(0.1, 10.0)),
        acc_lim_theta=draw(st.floats(0.1, 10.0)),
        vx_samples=draw(st.integers(1, 9)),
        vy_samples=draw(st.integers(1, 9)),
        vtheta_samples=draw(st.integers(1, 6)),
        admissible_set=admissible,
    )
    return p, np.array([draw(frac), draw(frac), draw(frac)])


def inside(p: RevisitedParams, f: np.ndarray, escaping: bool) -> np.ndarray:
    """The velocity at fractions ``f`` of the tick's limits (goal far away), before the window."""
    if escaping:
        top = p.max_vel_x / 2.0
        lo, hi = vel(-top, -top, p.min_vel_theta), vel(top, top, p.max_vel_theta / 2.0)
    else:
        lo = vel(p.min_vel_x, -p.max_vel_y, p.min_vel_theta)
        hi = vel(p.max_vel_x, p.max_vel_y, p.max_vel_theta)
    return np.asarray(lo + f * (hi - lo), dtype=np.float64)


@settings(max_examples=150, deadline=None)
@given(scenes(), st.one_of(st.none(), st.floats(0.0, 5.0)), st.booleans())
def test_every_ellipse_sample_is_inside_the_ellipse(
    scene: tuple[RevisitedParams, np.ndarray], goal: float | None, escaping: bool
) -> None:
    p, f = scene
    lim = tick_limits(p, inside(p, f, escaping), goal, escaping, H)
    if not escaping:
        assert lim.backward_axis == abs(p.min_vel_x)
    s = sample_velocities(lim, p)
    for vx, vy in zip(s.vx, s.vy, strict=True):
        assert norm(lim, float(vx), float(vy)) <= 1.0 + TOL


@settings(max_examples=150, deadline=None)
@given(scenes(), scenes("rectangle"), st.booleans())
def test_samples_stay_in_the_limits_and_the_window(
    scene: tuple[RevisitedParams, np.ndarray],
    rect: tuple[RevisitedParams, np.ndarray],
    escaping: bool,
) -> None:
    for p, f in (scene, rect):
        v = inside(p, f, escaping)
        lim = tick_limits(p, v, 100.0, escaping, H)
        s = sample_velocities(lim, p)
        ax, ay, aw = p.acc_lim_x * H, p.acc_lim_y * H, p.acc_lim_theta * H
        assert np.all((s.vx >= lim.min_vx - TOL) & (s.vx <= lim.max_vx + TOL))
        assert np.all(np.abs(s.vx - v[0]) <= ax + TOL)
        assert np.all((s.omega >= lim.min_w - TOL) & (s.omega <= lim.max_w + TOL))
        assert np.all(np.abs(s.omega - v[2]) <= aw + TOL)
        for vx, vy in zip(s.vx, s.vy, strict=True):
            half = ref.lateral_half_width(lim, float(vx))
            assert abs(vy) <= half + TOL
            # Where the window's lateral range meets the set's chord, the sample is in both.
            if max(lim.min_vy, -half) <= min(lim.max_vy, half):
                assert lim.min_vy - TOL <= vy <= lim.max_vy + TOL
                assert abs(vy - v[1]) <= ay + TOL


@settings(max_examples=60, deadline=None)
@given(scenes(), st.floats(0.0, 1.0), st.booleans())
def test_sample_loop_matches_reference(
    scene: tuple[RevisitedParams, np.ndarray], goal: float, escaping: bool
) -> None:
    p, f = scene
    v = 3.0 * inside(p, f, escaping)  # also reversed windows and odometry beyond the limits
    lim = tick_limits(p, v, goal, escaping, H)
    s = sample_velocities(lim, p)
    want = ref.sample_loop(lim, p.max_vel_x, p.max_vel_y, p.max_vel_theta)
    assert len(s.vx) == len(want) == lim.vx_samples * lim.vy_samples * lim.vtheta_samples
    got = list(zip(s.vx.tolist(), s.vy.tolist(), s.omega.tolist(), s.moving.tolist(), strict=True))
    assert got == want


@settings(max_examples=40, deadline=None)
@given(st.floats(0.2, 1.5), st.floats(0.1, 1.0), st.floats(0.0, 0.02))
def test_rectangle_is_faster_on_the_diagonal(max_vx: float, max_vy: float, gap: float) -> None:
    p = RevisitedParams(max_vel_x=max_vx, max_vel_y=max_vy, admissible_set="rectangle")
    v = vel(max_vx - gap, max_vy - gap, 0.0)  # near the corner: the window holds it
    rect = sample_velocities(tick_limits(p, v, 100.0, False, H), p)
    assert float(np.max(np.hypot(rect.vx, rect.vy))) == pytest.approx(math.hypot(max_vx, max_vy))
    q = replace(p, admissible_set="ellipse")
    ell = sample_velocities(tick_limits(q, v, 100.0, False, H), q)
    assert float(np.max(np.hypot(ell.vx, ell.vy))) <= max(max_vx, max_vy) + TOL


def test_dead_band_and_loop_order() -> None:
    p = RevisitedParams(vx_samples=3, vy_samples=3, vtheta_samples=3)
    lim = tick_limits(p, vel(), 100.0, False, 1.0)  # window = the whole limits
    s = sample_velocities(lim, p)
    assert s.vx.tolist()[:9] == [0.0] * 9
    # vx = 0 admits the whole lateral range; w sweeps fastest.
    assert s.vy.tolist()[:3] == [-0.5] * 3
    assert s.omega.tolist()[:3] == [-1.0, 0.0, 1.0]
    still = ~s.moving
    assert np.count_nonzero(still) == 1
    i = int(np.flatnonzero(still)[0])
    assert (s.vx[i], s.vy[i], s.omega[i]) == (0.0, 0.0, 0.0)
    # At vx = MAX_Vx the ellipse allows no lateral motion: every vy collapses to 0.
    assert np.all(s.vy[s.vx == 0.55] == 0.0)


def test_escape_samples_go_backward() -> None:
    p = RevisitedParams()
    calm = sample_velocities(tick_limits(p, vel(), 5.0, False, H), p)
    assert float(calm.vx.min()) >= 0.0
    lim = tick_limits(p, vel(), 5.0, True, H)
    esc = sample_velocities(lim, p)
    assert len(esc.vx) == 8 * len(calm.vx)
    assert float(esc.vx.min()) == pytest.approx(-2.5 * H)
    assert float(esc.omega.max()) == pytest.approx(3.2 * H)
