import math

import numpy as np
import pytest

from dwatune.costmap import CostmapParams, LocalCostmap
from dwatune.errors import ProfileError
from dwatune.footprint import Footprint
from dwatune.types import Costmap, Scan
from tests.reference import costmap as ref

SMALL_ROBOT = Footprint.build(robot_radius=0.1, padding=0.0)
MS = 1_000_000


def _scan(pose, ranges, angle_min=0.0, inc=math.pi / 2, range_max=10.0) -> Scan:
    return Scan(
        topic="/scan",
        frame_id="laser",
        time_ns=0,
        origin=np.asarray(pose, dtype=np.float64),
        angle_min=angle_min,
        angle_increment=inc,
        range_min=0.05,
        range_max=range_max,
        ranges=np.asarray(ranges, dtype=np.float32),
    )


def _params(**overrides) -> CostmapParams:
    base = {"width": 8.0, "height": 8.0, "resolution": 0.1, "clearing": True}
    return CostmapParams(**(base | overrides))


def _cost(cm: Costmap, x: float, y: float) -> int:
    cell = cm.world_to_cell(x, y)
    assert cell is not None
    return int(cm.data[cell[1], cell[0]])


def test_window_is_centred_on_the_robot_in_whole_cells() -> None:
    local = LocalCostmap(_params(), SMALL_ROBOT)
    cm = local.update(np.array([0.3, -0.2, 0.5]), [], 0)
    # 80 cells: the original's size in meters is 7.95 m; (0.3 - 3.975) / 0.1 = -36.75 -> -36
    assert (cm.size_x, cm.size_y) == (80, 80)
    assert cm.origin_x == pytest.approx(-3.6, abs=1e-12)
    assert cm.origin_y == pytest.approx(-4.1, abs=1e-12)  # (-0.2 - 3.975) / 0.1 = -41.75
    cm = local.update(np.array([0.47, -0.2, 0.5]), [], 200 * MS)
    assert cm.origin_x == pytest.approx(-3.6, abs=1e-12)  # 0.47 - 3.975 + 3.6 = 0.095: 0.95 cells
    cm = local.update(np.array([0.52, -0.2, 0.5]), [], 400 * MS)
    assert cm.origin_x == pytest.approx(-3.5, abs=1e-12)  # 1.45 cells: one
    assert cm.frame_id == "odom"
    assert local.costmap is cm


def test_scan_hit_is_lethal_and_inflated() -> None:
    fp = Footprint.build(robot_radius=0.2, padding=0.0)  # inscribed radius about 0.196 m
    local = LocalCostmap(_params(), fp)
    cm = local.update(np.zeros(3), [_scan((0.0, 0.0, 0.0), [2.0])], 0)
    assert _cost(cm, 2.05, 0.05) == 254
    r = fp.inscribed_radius
    assert _cost(cm, 1.95, 0.05) == 253
    assert _cost(cm, 1.85, 0.05) == int(252 * math.exp(-10 * (0.2 - r))) == 242
    assert _cost(cm, 1.75, 0.05) == int(252 * math.exp(-10 * (0.3 - r))) == 89
    assert _cost(cm, 1.55, 0.05) == int(252 * math.exp(-10 * (0.5 - r))) == 12
    assert _cost(cm, 1.45, 0.05) == int(252 * math.exp(-10 * (0.6 - r))) == 4
    assert _cost(cm, 1.35, 0.05) == 0  # 7 cells: beyond ceil(0.55 / 0.1) = 6


def test_mark_persists_until_cleared_or_out_of_the_window() -> None:
    local = LocalCostmap(_params(), SMALL_ROBOT)
    nothing = [math.nan]
    local.update(np.zeros(3), [_scan((0.0, 0.0, 0.0), [1.0])], 0)
    cm = local.update(np.array([0.5, 0.0, 0.0]), [_scan((0.5, 0.0, 0.0), nothing)], 200 * MS)
    assert _cost(cm, 1.05, 0.05) == 254  # the robot moved and scans see nothing: it stays
    cm = local.update(np.array([0.5, 0.0, 0.0]), [_scan((0.5, 0.0, 0.0), [1.5])], 400 * MS)
    assert _cost(cm, 1.05, 0.05) == 0  # a ray to a farther hit cleared it
    assert _cost(cm, 2.05, 0.05) == 254
    cm = local.update(np.array([7.0, 0.0, 0.0]), [_scan((7.0, 0.0, 0.0), nothing)], 600 * MS)
    assert cm.world_to_cell(2.05, 0.05) is None  # out of the window
    cm = local.update(np.zeros(3), [_scan((0.0, 0.0, 0.0), nothing)], 800 * MS)
    assert _cost(cm, 2.05, 0.05) == 0  # came back free: the mark was dropped


def test_footprint_clears_marks_under_the_robot() -> None:
    local = LocalCostmap(_params(), SMALL_ROBOT)
    local.update(np.zeros(3), [_scan((0.0, 0.0, 0.0), [1.0])], 0)
    cm = local.update(np.array([1.0, 0.0, 0.0]), [_scan((1.0, 0.0, 0.0), [math.nan])], 200 * MS)
    assert _cost(cm, 1.05, 0.05) == 0
    assert np.count_nonzero(local.obstacles) == 0


def test_update_frequency_throttles() -> None:
    local = LocalCostmap(_params(update_frequency=5.0), SMALL_ROBOT)
    pose = np.zeros(3)
    first = local.update(pose, [], 1000 * MS)  # the first call always updates
    assert local.update(pose, [_scan((0.0, 0.0, 0.0), [1.0])], 1150 * MS) is first
    second = local.update(pose, [_scan((0.0, 0.0, 0.0), [1.0])], 1200 * MS)
    assert second is not first
    assert _cost(second, 1.05, 0.05) == 254
    assert local.update(pose, [], 1399 * MS) is second
    third = local.update(pose, [], 1700 * MS)  # late (due at 1400): next at 1800
    assert third is not second
    assert local.update(pose, [], 1799 * MS) is third
    fourth = local.update(pose, [], 1800 * MS)
    assert fourth is not third
    fifth = local.update(pose, [], 2500 * MS)  # more than a period late: restart from 2500
    assert fifth is not fourth
    assert local.update(pose, [], 2650 * MS) is fifth
    assert local.update(pose, [], 2700 * MS) is not fifth


def test_every_tick_at_controller_rate_updates_every_fourth() -> None:
    local = LocalCostmap(_params(update_frequency=5.0), SMALL_ROBOT)
    seen = []
    for k in range(12):
        cm = local.update(np.zeros(3), [], k * 50 * MS)
        if not seen or cm is not seen[-1]:
            seen.append(cm)
    assert len(seen) == 3  # ticks 0, 4 and 8


def test_track_unknown_space() -> None:
    local = LocalCostmap(_params(track_unknown_space=True), SMALL_ROBOT)
    cm = local.update(np.zeros(3), [_scan((0.0, 0.0, 0.0), [1.0])], 0)
    assert _cost(cm, 0.35, 0.05) == 0  # cleared by the ray
    assert _cost(cm, 1.05, 0.05) == 254
    assert _cost(cm, 0.05, 1.05) == 255  # never seen
    assert _cost(cm, 1.05, 0.15) == 255  # next to the hit but outside the inscribed radius


def test_bad_parameters() -> None:
    with pytest.raises(ProfileError, match="resolution"):
        LocalCostmap(_params(resolution=0.0), SMALL_ROBOT)
    with pytest.raises(ProfileError, match="update_frequency"):
        LocalCostmap(_params(update_frequency=0.0), SMALL_ROBOT)
    with pytest.raises(ProfileError, match="less than one cell"):
        LocalCostmap(_params(width=0.05), SMALL_ROBOT)
    with pytest.raises(ProfileError, match="raytrace_range"):
        LocalCostmap(_params(raytrace_range=-1.0), SMALL_ROBOT)
    with pytest.raises(ValueError, match="pose"):
        LocalCostmap(_params(), SMALL_ROBOT).update(np.array([0.0, math.nan, 0.0]), [], 0)


@pytest.mark.kernels
@pytest.mark.parametrize("seed", range(6))
def test_update_cycle_matches_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    params = _params(
        width=2.4, height=2.0, track_unknown_space=seed % 2 == 0, inf_is_valid=seed % 3 == 0,
        clearing=seed != 5, obstacle_range=1.2, raytrace_range=1.5, inflation_radius=0.35,
        cost_scaling_factor=float(rng.uniform(1, 15)), update_frequency=1e9,
    )  # fmt: skip
    fp = Footprint.build([[-0.25, -0.15], [-0.25, 0.15], [0.3, 0.15], [0.3, -0.15]], padding=0.01)
    local, expected = LocalCostmap(params, fp), ref.LocalCostmap(params, fp)
    pose = np.array([0.0, 0.0, 0.0])
    for step in range(6):
        pose = pose + np.array([*rng.normal(0, 0.15, 2), rng.normal(0, 0.4)])
        n = int(rng.integers(5, 40))
        ranges = rng.uniform(0.1, 2.0, n)
        ranges[rng.random(n) < 0.15] = rng.choice([math.nan, math.inf, 10.0])
        laser = (pose[0] + 0.1 * math.cos(pose[2]), pose[1] + 0.1 * math.sin(pose[2]), pose[2])
        scans = [_scan(laser, ranges, -2.0, 4.0 / n)]
        got = local.update(pose, scans, step)
        want = expected.update(pose, scans)
        assert (got.origin_x, got.origin_y) == (want.origin_x, want.origin_y)
        np.testing.assert_array_equal(got.data, want.data)
