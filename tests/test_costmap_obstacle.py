import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.costmap.grid import UNBOUNDED, _line_kernel, fill_polygon, shift_window, world_to_map
from dwatune.costmap.obstacle import ObstacleLayer, _max_into_kernel, scan_cloud
from dwatune.costmap.params import CostmapParams
from dwatune.footprint import Footprint
from dwatune.types import Scan
from tests.reference import costmap as ref

SMALL_ROBOT = Footprint.build(robot_radius=0.1, padding=0.0)


def _scan(origin, ranges, angle_min=0.0, inc=math.pi / 2, range_min=0.1, range_max=10.0) -> Scan:
    return Scan(
        topic="/scan",
        frame_id="laser",
        time_ns=0,
        origin=np.asarray(origin, dtype=np.float64),
        angle_min=angle_min,
        angle_increment=inc,
        range_min=range_min,
        range_max=range_max,
        ranges=np.asarray(ranges, dtype=np.float32),
    )


def _layer(clear: bool = True, **overrides) -> ObstacleLayer:
    """8 m x 8 m at 0.1 m centred on (0, 0): origin (-3.9, -3.9), the sensor cell is (39, 39)."""
    params = CostmapParams(width=8.0, height=8.0, resolution=0.1, clearing=clear, **overrides)
    return ObstacleLayer(params, SMALL_ROBOT, 80, 80)


def _cell(layer: ObstacleLayer, x: float, y: float) -> tuple[int, int]:
    cell = world_to_map(x, y, *layer.origin, layer.params.resolution, 80, 80)
    assert cell is not None
    return cell


def test_ray_tracing_clears_marks_and_drops() -> None:
    layer = _layer()
    layer.recentre(0.0, 0.0)
    layer.grid[:] = 254  # everything marked before the scan
    # beams at 0, pi/2, pi, 3 pi/2: a wall hit, NaN, a return at range_max, beyond obstacle_range
    scan = _scan((0.0, 0.0, 0.0), [1.0, math.nan, 10.0, 2.8])
    bounds = np.array([1e30, 1e30, -1e30, -1e30])
    layer.update_bounds(np.zeros(3), [scan], bounds)
    g = layer.grid
    assert _cell(layer, 0.0, 0.0) == (39, 39)
    assert _cell(layer, 1.0, 0.0) == (49, 39)
    assert g[39, 39:49].tolist() == [0] * 10  # in front of the wall: cleared
    assert g[39, 49] == 254  # the hit: cleared by its ray, then marked
    assert g[39, 50] == 254  # behind the wall: untouched
    assert g[40:60, 39].tolist() == [254] * 20  # the NaN beam neither clears nor marks
    assert g[39, 20:39].tolist() == [254] * 19  # range == range_max is dropped too
    assert _cell(layer, 0.0, -2.8) == (39, 11)
    assert g[11:39, 39].tolist() == [0] * 28  # beyond obstacle_range: cleared, end included
    assert g[10, 39] == 254
    assert bounds.tolist() == pytest.approx([-0.1, -2.8, 1.0, 0.1], abs=1e-6)  # float32 ranges


def test_infinite_return_clears_to_the_raytrace_range_with_inf_is_valid() -> None:
    for valid in (False, True):
        layer = _layer(inf_is_valid=valid)
        layer.recentre(0.0, 0.0)
        layer.grid[:] = 254
        layer.update_bounds(np.zeros(3), [_scan((0.0, 0.0, 0.0), [math.inf], inc=0.0)], np.zeros(4))
        row = layer.grid[39, 39:75]
        if valid:  # range_max - 1e-4: a max-range return; clears 30 cells (3 m), marks nothing
            assert row.tolist() == [0] * 31 + [254] * 5
        else:
            assert row.tolist() == [254] * 36


def test_marking_uses_the_obstacle_range_from_the_sensor() -> None:
    layer = _layer(clear=False)
    layer.recentre(0.0, 0.0)
    sensor = (0.5, 0.0, 0.0)
    layer.update_bounds(np.zeros(3), [_scan(sensor, [2.49, 2.5], inc=math.pi / 2)], np.zeros(4))
    assert layer.grid[_cell(layer, 2.99, 0.0)[::-1]] == 254  # 2.49 m from the sensor
    assert layer.grid[_cell(layer, 0.5, 2.5)[::-1]] == 0  # exactly at obstacle_range: not marked
    assert np.count_nonzero(layer.grid) == 1


def test_no_clearing_without_the_flag_and_sensor_off_the_map() -> None:
    layer = _layer(clear=False)
    layer.recentre(0.0, 0.0)
    layer.grid[:] = 254
    layer.update_bounds(np.zeros(3), [_scan((0.0, 0.0, 0.0), [1.0])], np.zeros(4))
    assert np.all(layer.grid == 254)
    layer = _layer()
    layer.recentre(0.0, 0.0)
    layer.grid[:] = 254
    bounds = np.array([1e30, 1e30, -1e30, -1e30])
    layer.update_bounds(np.zeros(3), [_scan((-5.0, 0.0, 0.0), [6.0])], bounds)
    assert np.all(layer.grid == 254)  # no ray from a sensor off the map
    assert bounds[0] == pytest.approx(-0.1)  # only the footprint grew the bounds


def test_scan_cloud_keeps_range_min_to_below_range_max() -> None:
    scan = _scan((1.0, 2.0, math.pi / 2), [0.05, 0.1, 5.0, 10.0, math.nan, -math.inf, math.inf])
    cloud = scan_cloud(scan)
    assert cloud.shape == (2, 2)
    # beam 1 (angle pi/2) at 0.1 m and beam 2 (angle pi) at 5 m, the sensor facing +y
    np.testing.assert_allclose(cloud, [[0.9, 2.0], [1.0, -3.0]], atol=1e-12)
    with_inf = scan_cloud(scan, inf_is_valid=True)
    r = float(np.float32(10.0) - np.float32(1e-4))
    assert with_inf.shape == (3, 2)
    assert math.hypot(with_inf[2, 0] - 1.0, with_inf[2, 1] - 2.0) == pytest.approx(r, abs=1e-9)


def test_rolling_window_shift_truncates_toward_zero() -> None:
    grid = np.arange(30, dtype=np.uint8).reshape(5, 6)
    for default in (0, 255):
        g = grid.copy()
        origin = shift_window(g, (1.0, 2.0), 0.5, (1.0 + 2.3 * 0.5, 2.0 - 1.7 * 0.5), default)
        assert origin == (2.0, 1.5)  # 2 cells right, 1 cell down (not 2)
        expected = np.full((5, 6), default, dtype=np.uint8)
        expected[1:, :4] = grid[:4, 2:]
        np.testing.assert_array_equal(g, expected)
    g = grid.copy()
    assert shift_window(g, (1.0, 2.0), 0.5, (1.4, 2.2), 0) == (1.0, 2.0)
    np.testing.assert_array_equal(g, grid)
    g = grid.copy()
    shift_window(g, (0.0, 0.0), 0.5, (100.0, 0.0), 255)
    assert np.all(g == 255)


def test_new_cells_are_unknown_when_tracking_unknown_space() -> None:
    layer = _layer(track_unknown_space=True)
    assert np.all(layer.grid == 255)
    layer.recentre(0.0, 0.0)
    layer.grid[:] = 0
    layer.recentre(1.0, 0.0)  # (1 - 3.975 + 3.9) / 0.1 = 9.25: 9 cells
    assert np.all(layer.grid[:, :71] == 0)
    assert np.all(layer.grid[:, 71:] == 255)


def test_footprint_is_cleared_in_the_layer() -> None:
    layer = _layer()
    layer.recentre(0.0, 0.0)
    layer.grid[:] = 254
    layer.update_bounds(np.zeros(3), [], np.zeros(4))
    master = np.zeros((80, 80), dtype=np.uint8)
    layer.update_costs(master, 0, 0, 80, 80)
    assert layer.grid[39, 39] == 0
    assert layer.grid[39, 38] == 0  # radius 0.1 m: one cell around
    assert layer.grid[39, 40] == 0
    assert layer.grid[39, 42] == 254
    np.testing.assert_array_equal(master, layer.grid)


def test_update_with_max_skips_unknown() -> None:
    layer = _layer(track_unknown_space=True)
    layer.grid[0, :4] = [255, 0, 100, 254]
    master = np.array([[7, 255, 120, 9]], dtype=np.uint8).repeat(80, axis=0)
    master = np.pad(master, ((0, 0), (0, 76)))
    layer.update_costs(master, 0, 0, 80, 1)
    assert master[0, :4].tolist() == [7, 0, 120, 254]


@pytest.mark.kernels
@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), box=st.tuples(*[st.integers(0, 12)] * 4))
def test_update_with_max_matches_reference(seed, box) -> None:
    rng = np.random.default_rng(seed)
    values = np.array([0, 1, 100, 252, 253, 254, 255], np.uint8)
    layer, master = rng.choice(values, (2, 12, 10))
    x0, xn = sorted((min(box[0], 10), min(box[1], 10)))
    y0, yn = sorted(box[2:])
    want = master.copy()
    ref.update_with_max(layer, want, x0, y0, xn, yn)
    _max_into_kernel(layer, master, x0, y0, xn, yn)
    np.testing.assert_array_equal(master, want)


@pytest.mark.kernels
@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 30), st.integers(0, 30), st.integers(0, 30), st.integers(0, 30),
    st.one_of(st.integers(0, 45), st.just(UNBOUNDED)),
)  # fmt: skip
def test_line_kernel_matches_reference(x0: int, y0: int, x1: int, y1: int, length: int) -> None:
    out = np.empty(64, dtype=np.int64)
    n = _line_kernel(out, 0, 31, x0, y0, x1, y1, length)
    cells = ref.line_cells(x0, y0, x1, y1, length)
    assert out[:n].tolist() == [y * 31 + x for x, y in cells]
    if length == UNBOUNDED:
        assert cells[0] == (x0, y0)
        assert cells[-1] == (x1, y1)


_POINT = st.tuples(st.floats(-0.3, 2.3), st.floats(-0.3, 2.3))


@pytest.mark.kernels
@settings(max_examples=150, deadline=None)
@given(st.lists(_POINT, min_size=1, max_size=8), st.integers(0, 2))
def test_fill_polygon_matches_reference(points: list[tuple[float, float]], kind: int) -> None:
    if kind:  # a convex one: a regular polygon around the first point
        cx, cy = points[0]
        r = 0.05 + 0.4 * kind
        k = max(3, len(points))
        points = [
            (cx + r * math.cos(6.28 * i / k), cy + r * math.sin(6.28 * i / k)) for i in range(k)
        ]
    grid = np.zeros((20, 20), dtype=np.uint8)
    expected = grid.copy()
    polygon = np.array(points)
    done = fill_polygon(grid, (0.0, 0.0), 0.1, polygon, 7)
    assert done == ref.fill_polygon(expected, 0.0, 0.0, 0.1, points, 7)
    np.testing.assert_array_equal(grid, expected)


@pytest.mark.kernels
def test_clearing_and_marking_match_reference() -> None:
    rng = np.random.default_rng(3)
    for trial in range(40):
        params = CostmapParams(
            width=3.0, height=2.5, resolution=0.1, clearing=bool(trial % 3), marking=trial % 5 > 0,
            inf_is_valid=bool(trial % 2), track_unknown_space=trial % 4 == 0,
            obstacle_range=float(rng.uniform(0.5, 2.5)), raytrace_range=float(rng.uniform(0.5, 3)),
        )  # fmt: skip
        layer = ObstacleLayer(params, SMALL_ROBOT, 30, 25, (-1.5, -1.2))
        layer.grid[:] = rng.choice([0, 254, 255], size=layer.grid.shape)
        grid = layer.grid.copy()
        scans = []
        for _ in range(int(rng.integers(0, 3))):
            n = int(rng.integers(1, 40))
            ranges = rng.uniform(0.0, 4.0, n)
            ranges[rng.random(n) < 0.2] = rng.choice([math.nan, math.inf, -math.inf, 3.0])
            origin = (*rng.uniform(-2.0, 2.0, 2), rng.uniform(-4, 4))
            scans.append(_scan(origin, ranges, float(rng.uniform(-3, 3)), 6.2 / n, 0.1, 3.0))
        pose = np.array([*rng.uniform(-0.3, 0.3, 2), 0.0])
        bounds = np.array([1e30, 1e30, -1e30, -1e30])
        layer.update_bounds(pose, scans, bounds)
        expected = [1e30, 1e30, -1e30, -1e30]
        res = params.resolution
        half = (29.5 * res / 2, 24.5 * res / 2)
        ox, oy = ref.shift(
            grid, (-1.5, -1.2), res, (pose[0] - half[0], pose[1] - half[1]), layer.default
        )
        clouds = [(s, ref.cloud(s, params.inf_is_valid)) for s in scans]
        for s, pts in clouds if params.clearing else ():
            ref.clear(grid, ox, oy, res, tuple(s.origin[:2]), pts, params.raytrace_range, expected)
        for s, pts in clouds if params.marking else ():
            ref.mark(grid, ox, oy, res, tuple(s.origin[:2]), pts, params.obstacle_range, expected)
        for vx, vy in SMALL_ROBOT.vertices:
            ref.touch(expected, pose[0] + vx, pose[1] + vy)
        assert layer.origin == (ox, oy)
        np.testing.assert_array_equal(layer.grid, grid)
        assert bounds.tolist() == pytest.approx(expected, abs=1e-12)
