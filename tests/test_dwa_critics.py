"""The DWA critics on hand-made grids: -6 / -4 / -3 / -2 / -5, twirling, and the scoring rules."""

from dataclasses import replace

import numpy as np

from dwatune.footprint import Footprint
from dwatune.planners.dwa import generator as gen
from dwatune.planners.dwa.critics import (
    DWA_CRITICS,
    Aggregation,
    Batch,
    Grids,
    OscillationCritic,
    Tick,
    map_grid_costs,
    obstacle_costs,
    twirling_costs,
)
from dwatune.planners.dwa.critics.map_grid_critics import MapGridCritic
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.dwa.scoring import Reasons, score_samples
from dwatune.planners.shared.bfs import LazyGrids
from dwatune.planners.shared.footprint_cost import footprint_costs
from dwatune.types import Costmap, SampleStatus

SQUARE = Footprint(np.array([[-0.1, -0.1], [-0.1, 0.1], [0.1, 0.1], [0.1, -0.1]]))
"""0.2 m square: centred on cell (10, 10) of a 0.05 m map it spans cells 8..12."""


def _grids(*grids: np.ndarray) -> Grids:
    """Grids for the goal_front, alignment, path and goal critics, known in full."""
    return Grids(LazyGrids.complete(list(grids)), (0, 1, 2, 3))


def _map(size: int = 40) -> Costmap:
    return Costmap(np.zeros((size, size), dtype=np.uint8), 0.05, 0.0, 0.0)


def _rollouts(*trajs: list[tuple[float, float, float]], commands=None) -> gen.Rollouts:
    poses = np.array([p for t in trajs for p in t], dtype=np.float64).reshape(-1, 3)
    offsets = np.cumsum([0] + [len(t) for t in trajs]).astype(np.int64)
    trig = np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], axis=1)
    cmds = np.zeros((len(trajs), 3), np.float32) if commands is None else gen.as_f32(commands)
    return gen.Rollouts(poses, trig, offsets, cmds)


def _obstacle(cm, r, speed=(0.25, 0.55, 0.2), sum_scores=False):
    alive = np.ones(len(r.offsets) - 1, dtype=bool)
    return obstacle_costs(cm, SQUARE, r, alive, *speed, sum_scores)


AT = (0.525, 0.525, 0.0)  # the centre of cell (10, 10)


def test_obstacle_lethal_outline_rejects_with_minus_six() -> None:
    cm = _map()
    cm.data[12, 10] = 254  # on the top edge
    assert _obstacle(cm, _rollouts([AT])).tolist() == [-6.0]
    cm.data[12, 10] = 255
    assert _obstacle(cm, _rollouts([AT])).tolist() == [-6.0]


def test_obstacle_inscribed_outline_and_centre_cell_cost_but_interior_does_not() -> None:
    cm = _map()
    cm.data[12, 10] = 253
    assert _obstacle(cm, _rollouts([AT])).tolist() == [253.0]
    cm = _map()
    cm.data[11, 11] = 254  # inside the outline, not the centre: never checked
    assert _obstacle(cm, _rollouts([AT])).tolist() == [0.0]
    cm.data[10, 10] = 120  # the centre cell counts
    assert _obstacle(cm, _rollouts([AT])).tolist() == [120.0]


def test_obstacle_centre_off_the_map_is_a_footprint_failure() -> None:
    # CostmapModel checks the centre first, so -7 (centre off the map) cannot be reached
    cm = _map()
    assert _obstacle(cm, _rollouts([(-0.2, 0.5, 0.0)])).tolist() == [-6.0]
    assert _obstacle(cm, _rollouts([(0.06, 0.5, 0.0)])).tolist() == [-6.0]  # a vertex off


def test_obstacle_takes_the_maximum_or_the_sum_over_points() -> None:
    cm = _map()
    cm.data[10, 10] = 50
    cm.data[10, 20] = 80
    traj = [AT, (1.025, 0.525, 0.0)]
    assert _obstacle(cm, _rollouts(traj)).tolist() == [80.0]
    assert _obstacle(cm, _rollouts(traj), sum_scores=True).tolist() == [130.0]


def test_obstacle_footprint_grows_with_speed() -> None:
    cm = _map()
    cm.data[10, 13] = 254  # one cell right of the outline (its right edge at x = 0.64)
    at = (0.54, 0.525, 0.0)
    slow = _rollouts([at], commands=[(0.25, 0.0, 0.0)])
    fast = _rollouts([at], commands=[(0.55, 0.0, 0.0)])  # scale 1.2: edge at x = 0.66
    assert _obstacle(cm, slow).tolist() == [0.0]
    assert _obstacle(cm, fast).tolist() == [-6.0]


def test_obstacle_matches_the_footprint_cost_on_nearby_placements() -> None:
    rng = np.random.default_rng(3)
    cm = _map()
    cm.data[:] = rng.integers(0, 250, cm.data.shape)
    cm.data[rng.integers(0, 40, 30), rng.integers(0, 40, 30)] = 254
    # 30 short trajectories over nearby placements, on a map costly everywhere
    trajs = [
        [
            (0.4 + 0.01 * k + 0.004 * j, 0.9 + 0.003 * (j % 5), 0.01 * ((j + k) % 7))
            for j in range(8)
        ]
        for k in range(30)
    ]
    got = _obstacle(cm, _rollouts(*trajs))
    for k, traj in enumerate(trajs):
        poses = np.array(traj)
        f = footprint_costs(cm, SQUARE.vertices, poses)
        cells = (poses[:, :2] / 0.05).astype(int)
        centre = cm.data[cells[:, 1], cells[:, 0]].astype(float)
        expect = -6.0 if (f < 0).any() else float(np.max(np.maximum(f, centre)))
        assert got[k] == expect


def _grid(cm: Costmap, fill: float = 3.0):
    return np.full(cm.data.shape, fill)


def test_map_grid_off_the_map_is_minus_four_even_without_stop_on_failure() -> None:
    cm = _map()
    r = _rollouts([AT, (1.95, 0.5, 0.0)])
    assert map_grid_costs(cm, _grid(cm), r, np.ones(1, bool), xshift=0.1).tolist() == [-4.0]
    kw = {"xshift": 0.1, "stop_on_failure": False}
    assert map_grid_costs(cm, _grid(cm), r, np.ones(1, bool), **kw).tolist() == [-4.0]


def test_map_grid_obstacle_and_unreachable_only_fail_with_stop_on_failure() -> None:
    cm = _map()
    n = 40 * 40
    r = _rollouts([AT, (1.025, 0.525, 0.0)])
    for value, code in ((n, -3.0), (n + 1, -2.0)):
        g = _grid(cm)
        g[10, 10] = value  # the first point: still fails although Last reads the second
        assert map_grid_costs(cm, g, r, np.ones(1, bool)).tolist() == [code]
        loose = map_grid_costs(cm, g, r, np.ones(1, bool), stop_on_failure=False)
        assert loose.tolist() == [3.0]
        g[10, 20] = value
        loose = map_grid_costs(cm, g, r, np.ones(1, bool), stop_on_failure=False)
        assert loose.tolist() == [float(value)]  # a huge positive cost


def test_map_grid_aggregations_and_forward_shift() -> None:
    cm = _map()
    g = _grid(cm)
    g[10, 20] = 7.0
    g[10, 16] = 5.0
    r = _rollouts([AT, (1.025, 0.525, 0.0)])
    alive = np.ones(1, bool)
    assert map_grid_costs(cm, g, r, alive).tolist() == [7.0]
    assert map_grid_costs(cm, g, r, alive, aggregation=Aggregation.SUM).tolist() == [10.0]
    assert map_grid_costs(cm, g, r, alive, aggregation=Aggregation.PRODUCT).tolist() == [21.0]
    shifted = _rollouts([(0.525, 0.525, 0.0), (0.525, 0.525, 0.0)])
    assert map_grid_costs(cm, g, shifted, alive, xshift=0.3).tolist() == [5.0]
    up = _rollouts([(0.825, 0.225, np.pi / 2)])
    g[10, 16] = 9.0
    assert map_grid_costs(cm, g, up, alive, xshift=0.3).tolist() == [9.0]


def test_oscillation_flags_reject_reversals_until_the_robot_moves_on() -> None:
    osc = OscillationCritic(DWAParams())
    here = gen.as_f32([0.0, 0.0, 0.0])
    osc.update(here, gen.as_f32([0.0, 0.0, 0.5]), min_vel_trans=0.1)  # rotating positive
    assert not osc.restricted()
    osc.update(here, gen.as_f32([0.0, 0.0, -0.5]), min_vel_trans=0.1)  # flip: rot_neg_only
    assert osc.flags["rot_neg_only"]
    cmds = gen.as_f32([[0.0, 0.0, 0.3], [0.0, 0.0, -0.3], [0.2, 0.0, 0.0]])
    assert osc.costs(cmds).tolist() == [-5.0, 0.0, 0.0]
    # turning flags only change when |vx| <= min_vel_trans
    osc.update(here, gen.as_f32([0.3, 0.0, 0.4]), min_vel_trans=0.1)
    assert osc.flags["rot_neg_only"]
    assert osc.flags["forward_pos"]
    osc.update(gen.as_f32([0.04, 0.0, 0.1]), gen.as_f32([0.3, 0.0, 0.0]), 0.1)
    assert osc.flags["rot_neg_only"]  # 4 cm, 0.1 rad: not yet
    osc.update(gen.as_f32([0.0, 0.0, -0.25]), gen.as_f32([0.3, 0.0, 0.0]), 0.1)
    assert not osc.restricted()  # turned 0.25 rad (> 0.2): all flags clear
    osc.update(here, gen.as_f32([0.3, 0.0, 0.0]), 0.1)
    osc.update(here, gen.as_f32([-0.1, 0.0, 0.0]), 0.1)
    assert osc.flags["forward_neg_only"]
    osc.update(gen.as_f32([0.06, 0.0, 0.0]), gen.as_f32([-0.1, 0.0, 0.0]), 0.1)
    assert not osc.restricted()  # moved 6 cm


def test_oscillation_state_round_trips() -> None:
    osc = OscillationCritic(DWAParams())
    osc.update(gen.as_f32([1, 2, 3]), gen.as_f32([0.0, 0.1, 0.0]), 0.1)
    osc.update(gen.as_f32([1, 2, 3]), gen.as_f32([0.0, -0.1, 0.0]), 0.1)
    other = OscillationCritic(DWAParams())
    other.set_state(osc.get_state())
    assert other.flags == osc.flags
    assert other.flags["strafe_neg_only"]
    assert other.prev_pos.tolist() == [1.0, 2.0, 3.0]


def test_twirling_is_the_rotational_speed() -> None:
    assert twirling_costs(gen.as_f32([[0.1, 0.0, -0.5], [0.0, 0.0, 0.25]])).tolist() == [0.5, 0.25]


def _score(params, cm, r, status, grids, scales, osc=None):
    osc = osc or OscillationCritic(params)
    critics = [osc if make is OscillationCritic else make(params) for make in DWA_CRITICS]
    for critic in critics:
        if isinstance(critic, MapGridCritic):
            critic.grids = grids
    here, plan = gen.as_f32([0.0, 0.0, 0.0]), np.zeros((1, 3))
    tick = Tick(params, cm, SQUARE, here, here, plan, plan, None, True)
    return score_samples(critics, scales, Reasons(critics), Batch(tick, r), status)


def test_scoring_order_statuses_scales_and_first_of_equal_costs() -> None:
    cm = _map()
    cm.data[12, 30] = 254
    free = np.zeros(cm.data.shape)
    path, goal = free.copy(), free.copy()
    path[10, 10] = 2.0
    goal[10, 12] = 1600.0  # N: obstacle value
    grids = _grids(free, free, path, goal)
    trajs = [[AT], [(1.525, 0.525, 0.0)], [(0.625, 0.525, 0.0)], [AT], [AT]]
    cmds = [(0.1, 0, 0.5), (0.1, 0, 0), (0.1, 0, 0), (0.1, 0, 0.5), (0.1, 0, -0.5)]
    r = _rollouts(*trajs, commands=cmds)
    status = np.zeros(5, np.int8)
    status[4] = SampleStatus.TOO_SLOW
    scales = (1.0, 0.01, 0.04, 0.0, 0.03, 0.04, 0.1)
    out = _score(DWAParams(), cm, r, status, grids, scales)
    assert out.status.tolist() == [0, SampleStatus.COLLISION, SampleStatus.NO_PATH, 0, 1]
    assert out.total[0] == 0.0 + 0.03 * 2.0 + 0.1 * 0.5
    assert out.total[1] == -6.0
    assert out.total[2] == -3.0
    assert np.isnan(out.total[4])
    assert np.isnan(out.terms[:, 3]).all()  # alignment's scale is 0: never run
    assert np.isnan(out.terms[1, 2:]).all()  # nothing after the rejecting critic
    assert out.best() == 0  # samples 0 and 3 tie: the first wins


def test_occdist_zero_switches_the_footprint_check_off() -> None:
    cm = _map()
    cm.data[12, 10] = 254
    free = np.zeros(cm.data.shape)
    r = _rollouts([AT], commands=[(0.1, 0, 0)])
    on = _score(
        DWAParams(),
        cm,
        r,
        np.zeros(1, np.int8),
        _grids(free, free, free, free),
        (1.0, 0.01, 0.04, 0.03, 0.03, 0.04, 0.0),
    )
    off = _score(
        replace(DWAParams(), occdist_scale=0.0),
        cm,
        r,
        np.zeros(1, np.int8),
        _grids(free, free, free, free),
        (1.0, 0.0, 0.04, 0.03, 0.03, 0.04, 0.0),
    )
    assert on.status.tolist() == [SampleStatus.COLLISION]
    assert off.status.tolist() == [SampleStatus.KEPT]
    assert off.best() == 0


def test_oscillation_rejects_first_and_off_map_is_its_own_status() -> None:
    cm = _map()
    free = np.zeros(cm.data.shape)
    osc = OscillationCritic(DWAParams())
    osc.flags["forward_pos_only"] = True
    r = _rollouts([AT], [(1.9, 0.525, 0.0)], commands=[(-0.1, 0, 0), (0.1, 0, 0)])
    out = _score(
        DWAParams(),
        cm,
        r,
        np.zeros(2, np.int8),
        _grids(free, free, free, free),
        (1.0, 0.0, 0.04, 0.03, 0.03, 0.04, 0.0),
        osc,
    )
    assert out.status.tolist() == [SampleStatus.OSCILLATION, SampleStatus.OFF_MAP]
    assert out.total.tolist() == [-5.0, -4.0]
    assert out.best() == -1


def test_scaling_by_a_zero_span_sends_the_footprint_off_the_map() -> None:
    # max_vel_trans == scaling_speed: the original divides by zero (inf scale), as here
    r = _rollouts([AT], [AT], commands=[(0.3, 0.0, 0.0), (0.2, 0.0, 0.0)])
    assert _obstacle(_map(), r, speed=(0.25, 0.25, 0.2)).tolist() == [-6.0, 0.0]
