"""The DWA fast paths against the full computations they stand for, on random inputs.

The obstacle critic's block-maxima shortcut (centre and edge tests) against rasterising every
outline and against the reference; the four map-grid critics in one walk against
:func:`map_grid_costs` one critic at a time; rollouts sharing their headings against rollouts
generated one sample at a time. Small inputs, so that NUMBA_DISABLE_JIT=1 stays fast.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.footprint import Footprint
from dwatune.planners.dwa import generator as gen
from dwatune.planners.dwa.critics import map_grid_costs, obstacle_costs
from dwatune.planners.dwa.critics._outline import (
    _box_max_kernel,
    _neighbourhood_max_kernel,
    _sparse_table_kernel,
)
from dwatune.planners.dwa.critics.map_grid import dwa_map_grid_costs
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.shared.bfs import LazyGrids
from dwatune.planners.shared.footprint_cost import footprint_cells
from dwatune.types import Costmap, SampleStatus
from tests.reference import dwa as ref
from tests.reference import grids as grids_ref

pytestmark = pytest.mark.kernels

SIZE, RES, ORIGIN = 40, 0.05, -1.0
FOOTPRINTS = (
    Footprint.build([[-0.25, -0.2], [-0.25, 0.2], [0.25, 0.2], [0.25, -0.2]]),
    Footprint.build([[-0.1, -0.3], [0.35, 0.0], [-0.1, 0.3]]),
    Footprint.build(robot_radius=0.2),
    Footprint(np.array([[0.1, 0.0], [-0.1, 0.0]])),  # two vertices: the centre cell only
)


def _costmap(rng: np.random.Generator, free: float) -> Costmap:
    """Mostly free (shortcuts apply), with blobs of costs, inscribed, lethal and unknown."""
    data = np.zeros((SIZE, SIZE), dtype=np.uint8)
    for _ in range(int(rng.integers(0, 8))):
        x, y = rng.integers(0, SIZE, 2)
        r = int(rng.integers(0, 4))
        data[max(0, y - r) : y + r + 1, max(0, x - r) : x + r + 1] = rng.choice(
            [1, 60, 200, 252, 253, 254, 255]
        )
    noisy = rng.random((SIZE, SIZE)) > free
    data[noisy] = rng.integers(0, 256, int(noisy.sum()))
    return Costmap(data, RES, ORIGIN, ORIGIN)


def _rollouts(rng: np.random.Generator, count: int) -> gen.Rollouts:
    """``count`` random walks, some leaving the map, with float32 poses."""
    trajs = []
    for _ in range(count):
        x, y = rng.uniform(-1.1, 1.1, 2)
        th = rng.uniform(-3.2, 3.2)
        steps = rng.normal(0.0, 0.03, (int(rng.integers(0, 9)), 3)).cumsum(axis=0)
        trajs.append([(x + a, y + b, th + c) for a, b, c in steps])
    poses = np.array([p for t in trajs for p in t], dtype=np.float32).astype(np.float64)
    poses = poses.reshape(-1, 3)
    offsets = np.cumsum([0] + [len(t) for t in trajs]).astype(np.int64)
    trig = np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], axis=1)
    commands = rng.uniform(-0.6, 0.6, (count, 3)).astype(np.float32)
    return gen.Rollouts(poses, trig, offsets, commands)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.0, 1.0),
    st.sampled_from(range(len(FOOTPRINTS))),
    st.booleans(),
    st.sampled_from([0, 1, 2, 3, 6]),
)
def test_obstacle_shortcut_matches_the_full_check(seed, free, which, sum_scores, shift) -> None:
    rng = np.random.default_rng(seed)
    cm = _costmap(rng, free)
    rolled = _rollouts(rng, 12)
    footprint = FOOTPRINTS[which]
    alive = rng.random(12) < 0.9
    speed = (0.25, 0.55, float(rng.choice([0.2, 1.5])))
    full = obstacle_costs(cm, footprint, rolled, alive, *speed, sum_scores, block_shift=-1)
    fast = obstacle_costs(cm, footprint, rolled, alive, *speed, sum_scores, block_shift=shift)
    np.testing.assert_array_equal(fast, full)
    p = replace(
        DWAParams(),
        sum_scores=sum_scores,
        scaling_speed=speed[0],
        max_vel_trans=speed[1],
        max_scaling_factor=speed[2],
    )
    rcm = ref.Costmap(cm.data, RES, ORIGIN, ORIGIN)
    for i in np.flatnonzero(alive):
        traj = [tuple(q) for q in rolled.of(int(i)).tolist()]
        cmd = [float(v) for v in rolled.commands[i]]
        assert fast[i] == ref.obstacle(rcm, p, footprint.vertices, traj, cmd)


def test_obstacle_shortcut_keeps_failures_in_open_space_and_at_the_edge() -> None:
    # free map: every pose takes the centre test, except where the square leaves the map
    cm = Costmap(np.zeros((SIZE, SIZE), dtype=np.uint8), RES, ORIGIN, ORIGIN)
    poses = np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.3], [-0.85, 0.0, 0.0], [0.3, 0.2, 1.0]])
    trig = np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], axis=1)
    rolled = gen.Rollouts(poses, trig, np.array([0, 2, 3, 4]), np.zeros((3, 3), np.float32))
    alive = np.ones(3, dtype=bool)
    costs = obstacle_costs(cm, FOOTPRINTS[0], rolled, alive, 0.25, 0.55, 0.2, False)
    assert costs.tolist() == [0.0, -6.0, 0.0]  # the middle one has a vertex off the map
    outline = footprint_cells(cm, FOOTPRINTS[0].vertices, 0.3, 0.2, 1.0, False)
    mx, my = outline[len(outline) // 2]
    cm.data[my, mx] = 254  # on the last pose's outline, far from the others
    costs = obstacle_costs(cm, FOOTPRINTS[0], rolled, alive, 0.25, 0.55, 0.2, False)
    assert costs.tolist() == [0.0, -6.0, -6.0]
    cm.data[my, mx] = 200
    costs = obstacle_costs(cm, FOOTPRINTS[0], rolled, alive, 0.25, 0.55, 0.2, False)
    assert costs.tolist() == [0.0, -6.0, 200.0]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.325, 0.6, 1.5, math.nan]), st.booleans())
def test_four_map_grids_in_one_walk_match_one_critic_at_a_time(seed, fpd, nan) -> None:
    # the walk skips the shifted points of poses far enough inside the map (but the last):
    # shifts of a few cells to most of the map, NaN headings and a NaN shift must not matter
    rng = np.random.default_rng(seed)
    cm = _costmap(rng, 1.0)
    n = SIZE * SIZE
    grids = []
    for _ in range(4):
        g = rng.integers(0, 60, (SIZE, SIZE)).astype(np.float64)
        g[rng.random((SIZE, SIZE)) < 0.1] = n
        g[rng.random((SIZE, SIZE)) < 0.1] = n + 1
        grids.append(g)
    rolled = _rollouts(rng, 15)
    if nan and rolled.trig.shape[0]:
        rolled.trig[rng.integers(0, rolled.trig.shape[0], 3)] = math.nan
    alive = rng.random(15) < 0.85
    got = dwa_map_grid_costs(cm, LazyGrids.complete(grids), (0, 1, 2, 3), rolled, alive, fpd)
    for c, grid in enumerate(grids):
        shift = fpd if c < 2 else 0.0
        one = map_grid_costs(cm, grid, rolled, alive, xshift=shift, stop_on_failure=c >= 2)
        np.testing.assert_array_equal(got[:, c], one)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.325]), st.booleans())
def test_map_grids_searched_on_demand_match_the_complete_searches(seed, fpd, shared) -> None:
    rng = np.random.default_rng(seed)
    cm = _costmap(rng, 0.9)
    seeds = [
        np.stack([rng.integers(0, SIZE, k), rng.integers(0, SIZE, k)], axis=1)
        for k in rng.integers(0, 30, 4)
    ]
    rows = (0, 1, 1, 2) if shared else (3, 1, 0, 2)
    rolled = _rollouts(rng, 15)
    alive = rng.random(15) < 0.85
    lazy = LazyGrids.search(cm.data >= 253, seeds)
    got = dwa_map_grid_costs(cm, lazy, rows, rolled, alive, fpd)
    full = LazyGrids.complete(
        [grids_ref.bfs(cm.data, [tuple(c) for c in s.tolist()]) for s in seeds]
    )
    np.testing.assert_array_equal(got, dwa_map_grid_costs(cm, full, rows, rolled, alive, fpd))


@settings(max_examples=20, deadline=None)
@given(
    st.booleans(),
    st.floats(-0.2, 0.5),
    st.floats(-0.3, 0.3),
    st.floats(-1.0, 1.0),
    st.floats(-3.2, 3.2),
)
def test_rollouts_sharing_headings_match_one_sample_at_a_time(use_dwa, vx, vy, w, th) -> None:
    p = replace(
        DWAParams(),
        use_dwa=use_dwa,
        vx_samples=3,
        vy_samples=3,
        vth_samples=3,
        max_vel_y=0.3,
        min_vel_y=-0.3,
        sim_time=0.6,
        sim_granularity=0.1,
    )
    pos = gen.as_f32([0.3, -0.2, th])
    vel = gen.as_f32([vx, vy, w])
    lo, hi = gen.velocity_window(p, pos, vel, gen.as_f32([2.0, 0.0, 0.0]), 0.05)
    samples = gen.sample_velocities(lo, hi, gen.sample_counts(p))
    # every sample twice, so that headings are shared even where the window is narrow
    samples = np.concatenate([samples, samples[::-1]])
    steps = gen.step_counts(p, samples)
    mask = (gen.speed_status(p, samples) == SampleStatus.KEPT) & (steps > 0)
    together = gen.rollouts(p, pos, vel, samples, steps, mask)
    for i in range(samples.shape[0]):
        alone = gen.rollouts(p, pos, vel, samples[i : i + 1], steps[i : i + 1], mask[i : i + 1])
        assert together.of(i).tolist() == alone.of(0).tolist()
        lo_p, hi_p = together.offsets[i], together.offsets[i + 1]
        assert together.trig[lo_p:hi_p].tolist() == alone.trig.tolist()
        assert together.commands[i].tolist() == alone.commands[0].tolist()
        if mask[i]:
            poses = alone.of(0)
            assert poses[:, 2].tolist() == [float(np.float32(t)) for t in poses[:, 2]]
            assert alone.trig[:, 0].tolist() == [math.cos(t) for t in poses[:, 2]]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 3), st.integers(0, 4))
def test_block_tables_give_the_maxima_of_their_boxes(seed, levels, r) -> None:
    rng = np.random.default_rng(seed)
    ny, nx = (int(v) for v in rng.integers(1, 25, 2))
    blocks = rng.integers(0, 256, (ny, nx)).astype(np.uint8)
    sparse = _sparse_table_kernel(blocks, levels)
    around = _neighbourhood_max_kernel(blocks, r)
    for _ in range(20):
        x0, x1 = sorted(int(v) for v in rng.integers(0, nx, 2))
        y0, y1 = sorted(int(v) for v in rng.integers(0, ny, 2))
        assert _box_max_kernel(sparse, x0, y0, x1, y1) == blocks[y0 : y1 + 1, x0 : x1 + 1].max()
        j, i = int(rng.integers(0, ny)), int(rng.integers(0, nx))
        square = blocks[max(0, j - r) : j + r + 1, max(0, i - r) : i + r + 1]
        assert around[j, i] == square.max()
