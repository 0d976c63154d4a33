"""The elastic band: bubble radius, overlap, refinement, connection, forces, the door case."""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.eband.band import (
    BandSettings,
    CostField,
    ElasticBand,
    normalize_angle,
    radius_from_cost,
)
from dwatune.planners.eband.params import EBandParams
from dwatune.types import Costmap

R_FREE = -math.log(1.0 / 252.0) / 10.0


def inflated(lethal: np.ndarray, res: float, r_ins: float, k: float, r_infl: float) -> np.ndarray:
    """costmap_2d-like inflation with exact distances between cell centres."""
    gy, gx = np.mgrid[0 : lethal.shape[0], 0 : lethal.shape[1]]
    d = np.full(lethal.shape, np.inf)
    for y, x in zip(*np.nonzero(lethal), strict=True):
        d = np.minimum(d, np.hypot(gx - x, gy - y) * res)
    cost = np.zeros(lethal.shape, np.uint8)
    ramp = d <= r_infl
    cost[ramp] = np.floor(252.0 * np.exp(-k * (d[ramp] - r_ins))).clip(0, 252)
    cost[d <= r_ins] = 253
    cost[d == 0.0] = 254
    return cost


def door_costmap(half_gap_cells: int) -> Costmap:
    """A 4 x 3 m map (origin (-2, -1.5), 0.05 m) with a wall at x in [0, 0.1) and a door at y = 0.

    The door leaves ``2 * half_gap_cells`` free rows; costs decay from the jambs (inscribed
    0.19 m, scaling 5, inflation 1.5 m).
    """
    lethal = np.zeros((60, 80), dtype=bool)
    lethal[: 30 - half_gap_cells, 40:42] = True
    lethal[30 + half_gap_cells :, 40:42] = True
    return Costmap(inflated(lethal, 0.05, 0.19, 5.0, 1.5), 0.05, -2.0, -1.5)


def free_costmap(size: int = 200, origin: float = -5.0) -> Costmap:
    """A free ``size`` x ``size`` map at 0.05 m."""
    return Costmap(np.zeros((size, size), np.uint8), 0.05, origin, origin)


def make_band(costmap: Costmap, robot_radius: float = 0.3, **params: Any) -> ElasticBand:
    p = dataclasses.replace(EBandParams(), **params)
    return ElasticBand(
        CostField(costmap, p.costmap_weight), BandSettings.from_params(p, robot_radius)
    )


def line(x0: float, x1: float, step: float, y: float = 0.0) -> list[tuple[float, float, float]]:
    n = round((x1 - x0) / step)
    return [(x0 + i * step, y, 0.0) for i in range(n + 1)]


# --- bubble radius -----------------------------------------------------------------------


def test_radius_formula() -> None:
    assert radius_from_cost(0, 10.0) == R_FREE
    assert radius_from_cost(255, 10.0) == R_FREE
    assert radius_from_cost(1, 10.0) == R_FREE
    assert radius_from_cost(253, 10.0) == 0.0
    assert radius_from_cost(254, 10.0) == 0.0
    assert radius_from_cost(252, 10.0) == 0.0
    assert radius_from_cost(100, 10.0) == pytest.approx(-math.log(100 / 252) / 10.0, rel=1e-15)
    assert radius_from_cost(100, 5.0) == pytest.approx(2.0 * radius_from_cost(100, 10.0))


def test_off_the_map_counts_as_cost_one() -> None:
    cm = Costmap(np.full((4, 5), 200, np.uint8), 0.1, 1.0, 2.0)
    field = CostField(cm, 10.0)
    for x, y in [(0.99, 2.1), (1.1, 1.99), (1.5, 2.1), (1.1, 2.45), (math.nan, 2.1), (math.inf, 2)]:
        assert field.cost(x, y) == 1
        assert field.radius(x, y) == R_FREE
    assert field.cost(1.0, 2.0) == 200


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-1.0, 2.0, allow_nan=False),
    y=st.floats(-1.0, 2.0, allow_nan=False),
    seed=st.integers(0, 2**32 - 1),
)
def test_cost_lookup_matches_world_to_cell(x: float, y: float, seed: int) -> None:
    data = np.random.default_rng(seed).integers(0, 256, (7, 9), dtype=np.uint8)
    cm = Costmap(data, 0.1, -0.2, 0.1)
    cell = cm.world_to_cell(x, y)
    expected = 1 if cell is None else int(data[cell[1], cell[0]])
    assert CostField(cm, 10.0).cost(x, y) == expected


def test_normalize_angle_range() -> None:
    assert normalize_angle(math.pi) == pytest.approx(math.pi)
    assert normalize_angle(-math.pi) == pytest.approx(math.pi)
    assert normalize_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert normalize_angle(-7.0) == pytest.approx(-7.0 + 2 * math.pi)


# --- overlap and refinement --------------------------------------------------------------


def test_overlap_rule_is_strict() -> None:
    band = make_band(free_costmap(), eband_min_relative_overlap=0.5)
    a = (0.0, 0.0, 0.0, 1.0)
    assert not band.overlap(a, (1.0, 0.0, 0.0, 1.0))  # |d| == rho (r1 + r2)
    assert band.overlap(a, (0.999, 0.0, 2.0, 1.0))
    assert band.overlap(a, (0.0, 0.5, 0.0, 0.1))
    assert not band.overlap(a, (0.0, -0.56, 0.0, 0.1))


def test_refine_fills_a_gap_with_midpoints() -> None:
    band = make_band(free_costmap())
    out = band.refine([(0.0, 0.0, 0.0, R_FREE), (3.0, 0.0, 1.0, R_FREE)])
    assert out is not None
    # 3 m apart, overlap below 0.7 * 2 * 0.553 = 0.774 m: halves, then quarters.
    np.testing.assert_allclose([b[0] for b in out], [0.0, 0.75, 1.5, 2.25, 3.0])
    np.testing.assert_allclose([b[2] for b in out], [0.0, 0.25, 0.5, 0.75, 1.0])
    assert all(b[3] == R_FREE for b in out)


def test_refine_deletes_redundant_bubbles() -> None:
    band = make_band(free_costmap())
    out = band.refine([(0.1 * i, 0.0, 0.0, R_FREE) for i in range(10)])
    assert out is not None
    np.testing.assert_allclose([b[0] for b in out], [0.0, 0.4, 0.9])


def test_refine_keeps_the_ends_and_a_band_of_overlapping_pairs() -> None:
    band = make_band(free_costmap())
    out = band.refine([(0.0, 0.0, 0.0, R_FREE), (0.5, 0.0, 0.0, R_FREE), (5.0, 1.0, 0.0, R_FREE)])
    assert out is not None
    assert out[0][:2] == (0.0, 0.0)
    assert out[-1][:2] == (5.0, 1.0)
    assert all(band.overlap(a, b) for a, b in itertools.pairwise(out))


def test_fill_breaks_at_the_tiny_expansion() -> None:
    data = np.zeros((40, 40), np.uint8)
    data[:, 20] = 240  # r = 0.0049 < 0.01 on the column x in [1.0, 1.05)
    band = make_band(Costmap(data, 0.05, 0.0, 0.0))
    ends = [(0.5, 1.0, 0.0, R_FREE), (1.55, 1.0, 0.0, R_FREE)]
    assert band.refine(ends) is None
    assert make_band(Costmap(data, 0.05, 0.0, 0.0), eband_tiny_bubble_expansion=0.004).refine(ends)


def test_from_frames_rejects_a_zero_radius() -> None:
    data = np.zeros((40, 40), np.uint8)
    data[10, 10] = 253
    band = make_band(Costmap(data, 0.05, 0.0, 0.0))
    assert band.from_frames([(0.1, 0.1, 0.0), (0.57, 0.52, 7.0)]) is not None
    assert band.from_frames([(0.1, 0.1, 0.0), (0.52, 0.52, 0.0)]) is None
    assert band.set_plan([(0.1, 0.1, 0.0)]) is None  # a plan needs 2 frames


# --- connecting the robot and new frames -------------------------------------------------


def test_connect_front_joins_the_furthest_overlapping_bubble() -> None:
    band = make_band(free_costmap())
    old = [(0.5 * i, 0.0, 0.0, R_FREE) for i in range(5)]
    out = band.connect_front(old, (0.6, 0.1, 0.3))
    assert out is not None
    assert out[0] == pytest.approx((0.6, 0.1, 0.3, R_FREE))
    assert [b[0] for b in out[1:]] == [1.0, 1.5, 2.0]


def test_connect_front_fills_the_gap_to_a_far_robot() -> None:
    band = make_band(free_costmap())
    old = [(0.0, 0.0, 0.0, R_FREE), (0.5, 0.0, 0.0, R_FREE)]
    out = band.connect_front(old, (-1.5, 0.0, 0.0))
    assert out is not None
    np.testing.assert_allclose([b[0] for b in out], [-1.5, -0.75, 0.0, 0.5])


def test_append_back_connects_new_frames() -> None:
    band = make_band(free_costmap())
    old = [(0.0, 0.0, 0.0, R_FREE), (0.5, 0.0, 0.0, R_FREE), (1.0, 0.0, 0.0, R_FREE)]
    joined = band.append_back(old, [(0.8, 0.0, 0.0), (1.2, 0.0, 0.0)])
    assert joined is not None
    assert [b[0] for b in joined] == [0.0, 0.5, 0.8, 1.2]  # first overlap from the start
    gap = band.append_back(old, [(2.5, 0.0, 0.0)])
    assert gap is not None
    np.testing.assert_allclose([b[0] for b in gap], [0.0, 0.5, 1.0, 1.75, 2.5])
    assert band.append_back(old, []) is None


# --- forces ------------------------------------------------------------------------------


def test_internal_force_pulls_toward_the_neighbours() -> None:
    band = make_band(free_costmap(), eband_internal_force_gain=2.0)
    bubbles = [(0.0, 0.0, 0.0, R_FREE), (1.0, 1.0, 0.0, R_FREE), (2.0, 0.0, 0.0, R_FREE)]
    fx, fy, tz = band.internal_force(1, bubbles, bubbles[1])
    assert fx == pytest.approx(0.0, abs=1e-15)
    assert fy == pytest.approx(-2.0 * math.sqrt(2.0))
    assert tz == 0.0
    # A neighbour closer than the tiny distance counts as 1e6 away.
    near = [(1.0, 1.005, 0.0, R_FREE), bubbles[1], bubbles[2]]
    assert band.internal_force(1, near, bubbles[1])[1] == pytest.approx(-math.sqrt(2.0))


def test_internal_torque_from_headings_scaled_by_the_robot_radius() -> None:
    band = make_band(free_costmap(), robot_radius=0.5)
    bubbles = [(0.0, 0.0, 0.4, R_FREE), (1.0, 0.0, 0.0, R_FREE), (2.0, 0.0, 0.4, R_FREE)]
    assert band.internal_force(1, bubbles, bubbles[1])[2] == pytest.approx(0.4)


def test_external_force_points_away_from_obstacles_and_has_no_torque() -> None:
    cm = door_costmap(12)
    band = make_band(cm)
    r = band.field.radius(-0.5, 0.45)
    fx, fy, tz = band.external_force((-0.5, 0.45, 1.0, r))
    assert fy < 0.0  # the upper jamb is at y >= 0.6
    assert fx < 0.0  # and the wall at x >= 0
    assert tz == 0.0


def test_tangential_part_is_removed() -> None:
    band = make_band(free_costmap())
    bubbles = [(0.0, 0.0, 0.0, R_FREE), (1.0, 0.2, 0.0, R_FREE), (2.0, 0.0, 0.0, R_FREE)]
    assert band.suppress_tangential(1, bubbles, (0.7, -0.3, 0.0)) == (0.0, -0.3, 0.0)


def test_old_force_norm_reproduces_the_fx_twice_bug() -> None:
    bug = make_band(free_costmap())
    fixed = make_band(free_costmap(), fix_force_norm=True)
    assert bug.old_force_norm((1.0, 0.0, 0.0)) == pytest.approx(math.sqrt(2.0))
    assert bug.old_force_norm((0.0, 3.0, 4.0)) == 4.0
    assert fixed.old_force_norm((0.0, 3.0, 4.0)) == 5.0


def test_overshoot_bisection_follows_the_buggy_norm() -> None:
    """A kink whose first step overshoots to a reversed force of 0.7, below 0.75 |F| = 1.0.

    With |F| computed from Fx (0 here) the overshoot counts as significant and the step is
    bisected; with the fix the full step is kept.
    """
    bubbles = [(0.0, 0.0, 0.0, R_FREE), (1.0, 0.5, 0.0, R_FREE), (2.0, 0.0, 0.0, R_FREE)]
    results = {}
    for fix in (False, True):
        band = make_band(free_costmap(), eband_internal_force_gain=1.5, fix_force_norm=fix)
        work = list(bubbles)
        f = band.force_at(1, work, work[1])
        band.apply_force(1, work, f)
        results[fix] = work[1]
    full_step = 0.5 + R_FREE * (-1.5 * 2 * 0.5 / math.sqrt(1.25))
    assert results[True][1] == pytest.approx(full_step)
    assert abs(results[False][1]) < abs(full_step)
    assert results[False][0] == pytest.approx(1.0)


def test_optimisation_straightens_a_kink() -> None:
    band = make_band(free_costmap())
    bubbles = band.refine(
        [(0.0, 0.0, 0.0, R_FREE), (1.0, 0.6, 0.0, R_FREE), (2.0, 0.0, 0.0, R_FREE)]
    )
    assert bubbles is not None
    before = max(abs(b[1]) for b in bubbles)
    assert band.optimize(bubbles)
    assert max(abs(b[1]) for b in bubbles) < 0.5 * before
    assert bubbles[0][:2] == (0.0, 0.0)
    assert bubbles[-1][:2] == (2.0, 0.0)


def test_optimisation_fails_on_a_zero_radius_and_keeps_updated_radii() -> None:
    data = np.zeros((40, 40), np.uint8)
    data[20, 12] = 254
    band = make_band(Costmap(data, 0.05, 0.0, 0.0))
    bubbles = [(0.2, 1.01, 0.0, 0.3), (0.62, 1.01, 0.0, 0.3), (1.0, 1.01, 0.0, 0.3)]
    assert not band.optimize(bubbles)
    assert bubbles[0][3] == R_FREE  # recomputed before the failure
    assert bubbles[2][3] == 0.3  # never reached


# --- the door (design chapter, figure 5.10) ----------------------------------------------


def test_bubbles_shrink_toward_the_jambs() -> None:
    band = make_band(door_costmap(12))
    out = band.set_plan(line(-1.8, 1.8, 0.05))
    assert out is not None
    at_door = [b for b in out if abs(b[0] - 0.05) < 0.3]
    far = [b for b in out if abs(b[0] - 0.05) > 1.5]
    assert at_door
    assert max(b[3] for b in at_door) < 0.5 * min(b[3] for b in far)
    gaps = np.diff([b[0] for b in out])
    assert gaps.min() < 0.5 * gaps.max()  # denser where the bubbles are small


def test_optimisation_centres_the_band_in_the_door() -> None:
    band = make_band(door_costmap(12))
    out = band.set_plan(line(-1.8, 1.8, 0.05, y=0.2))
    assert out is not None
    assert band.optimize(out)
    door = min(out, key=lambda b: abs(b[0] - 0.05))
    assert abs(door[1]) < 0.1


def test_too_narrow_a_door_breaks_the_band() -> None:
    cm = door_costmap(4)
    r_door = CostField(cm, 10.0).radius(0.05, 0.0)
    assert 0.0 < r_door <= 0.01
    frames = line(-1.8, 1.8, 0.05)
    assert make_band(cm).set_plan(frames) is None
    below = make_band(cm, eband_tiny_bubble_expansion=0.9 * r_door)
    assert below.set_plan(frames) is not None
    # Narrower than the inscribed circle: radius 0 at the door, broken whatever the limit.
    assert make_band(door_costmap(3), eband_tiny_bubble_expansion=0.0).set_plan(frames) is None
