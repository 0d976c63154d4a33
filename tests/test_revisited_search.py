"""revisited-dwa's search kernel against the full computation: the rollouts are TrajectoryPlanner's
bit for bit, and the pruned search skips exactly the samples that cannot win."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.revisited_dwa import RevisitedDWAPlanner
from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.planners.revisited_dwa.rollout import stable_argsort
from dwatune.planners.revisited_dwa.search import search
from dwatune.planners.revisited_dwa.window import sample_velocities, tick_limits
from dwatune.planners.shared.grids import densify_plan
from dwatune.planners.shared.plan import prune_plan, transform_plan
from dwatune.planners.trajectory.rollout import rollout
from dwatune.planners.trajectory.scene import rollout_config
from dwatune.types import Costmap, PlannerInput, SampleStatus
from tests.reference import footprint_cost as ref_fc
from tests.reference import grids as ref_grids
from tests.reference import revisited as ref
from tests.test_revisited_window import vel

RIDGEBACK = Footprint.build(
    [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]], padding=0.01
)
ROUND = Footprint.build(robot_radius=0.22)


def scene(seed: int) -> tuple[Costmap, np.ndarray, np.ndarray]:
    """A 60 x 60 map at 0.05 m of random lethal, unknown and inflated cells, a pose near its
    middle and a plan away from it."""
    rng = np.random.default_rng(seed)
    odds = [0.3, 0.2, 0.15, 0.1, 0.05, 0.08, 0.05, 0.03, 0.03, 0.01]
    costs = np.array([0, 0, 0, 0, 0, 60, 200, 253, 254, 255], dtype=np.uint8)
    data = rng.choice(costs, size=(60, 60), p=odds)
    data[22:38, 20:40] = np.minimum(data[22:38, 20:40], 100)  # the robot starts clear
    pose = np.array([1.5 + rng.uniform(-0.05, 0.05), 1.5 + rng.uniform(-0.05, 0.05),
                     float(rng.uniform(-3, 3))])  # fmt: skip
    plan = np.column_stack([rng.uniform(0.2, 2.8, 4), rng.uniform(0.2, 2.8, 4), np.zeros(4)])
    plan[0, :2] = pose[:2]
    return Costmap(data, 0.05, 0.0, 0.0), pose, plan


@pytest.mark.kernels
@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans(), st.booleans(), st.booleans(), st.booleans())
def test_every_rollout_is_trajectory_planners(
    seed: int, heading: bool, attractor: bool, escaping: bool, round_robot: bool
) -> None:
    """Complete search (keep_rollouts): every sample's status, cost, terms and poses are those
    of TrajectoryPlanner's generateTrajectory (the heading tables and the footprint cache change
    nothing, to the bit)."""
    cm, pose, plan = scene(seed)
    rng = np.random.default_rng(seed + 1)
    p = RevisitedParams(vx_samples=5, vy_samples=4, vtheta_samples=5, min_vel_x=-0.3,
                        heading_scoring=heading, simple_attractor=attractor,
                        sim_time=float(rng.uniform(0.4, 1.5)))  # fmt: skip
    foot = ROUND if round_robot else RIDGEBACK
    v = vel(*rng.uniform(-0.3, 0.3, 3))
    lim = tick_limits(p, v, 1.0, escaping, 0.05)
    smp = sample_velocities(lim, p)
    samples = np.column_stack([smp.vx, smp.vy, smp.omega])
    grid = np.asarray(rng.uniform(0, 50, cm.data.shape))
    local = prune_plan(transform_plan(plan, pose, cm), pose)
    cfg = rollout_config(p, cm, local)
    found = search(cm, foot.vertices, grid, grid[::-1].copy(), local, pose, v, cfg, samples,
                   smp.moving, keep_rollouts=True)  # fmt: skip
    assert found.rollouts is not None
    for i in range(len(samples)):
        if not smp.moving[i]:
            assert found.status[i] == SampleStatus.NO_MOTION
            continue
        want = rollout(found.scene, cfg, pose, v, samples[i])
        assert found.status[i] == want.status
        np.testing.assert_array_equal(found.rollouts[i], want.poses)
        if want.status == SampleStatus.KEPT:
            assert found.total[i] == want.cost
            np.testing.assert_array_equal(found.terms[i], want.terms)


@pytest.mark.kernels
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans(), st.booleans(), st.booleans())
def test_pruned_search_skips_exactly_what_cannot_win(
    seed: int, heading: bool, attractor: bool, escaping: bool
) -> None:
    """Against the plain reference's full computation: the same choice, the same status and cost
    for every sample rolled out to its end, SKIPPED wherever the least possible cost cannot beat
    the choice (or no rollout can be legal), and SKIPPED only where the sample cannot win."""
    cm, pose, plan = scene(seed)
    rng = np.random.default_rng(seed + 2)
    p = RevisitedParams(vx_samples=4, vy_samples=3, vtheta_samples=4, min_vel_x=-0.2,
                        sim_time=float(rng.uniform(0.4, 1.2)), sim_granularity=0.05,
                        angular_sim_granularity=0.1, heading_scoring=heading,
                        simple_attractor=attractor, heading_scoring_timestep=0.1)  # fmt: skip
    pl = RevisitedDWAPlanner(PlannerConfig(p, ROUND))
    if escaping:
        pl.set_state({**pl.get_state(), "escaping": True, "escape_x": pose[0],
                      "escape_y": pose[1]})  # fmt: skip
    v = vel(*rng.uniform(-0.3, 0.3, 3))
    d = pl.plan(PlannerInput(cm, pose, v, plan))
    if d.mode != "sampling":
        return
    s = d.samples
    assert s is not None
    data = cm.data
    local = prune_plan(transform_plan(plan, pose, cm), pose)
    dense = densify_plan(local, cm.resolution)
    x, y, th = (float(np.float32(a)) for a in pose)
    vel32 = [float(np.float32(a)) for a in v]
    within = np.zeros(data.shape, dtype=bool)
    for cx, cy in ref_fc.footprint_cells(data.shape, 0.05, 0.0, 0.0, ROUND.vertices, x, y, th,
                                         True):  # fmt: skip
        within[cy, cx] = True
    path_grid = ref_grids.bfs(data, ref_grids.seeds(data, 0.05, 0.0, 0.0, dense), within)
    gcells, gvalues = ref.along_plan_seeds(data, 0.05, 0.0, 0.0, dense)
    goal_grid = ref_grids.dijkstra(data, gcells, gvalues)
    c = dict(sim_time=p.sim_time, sim_granularity=0.05, angular_sim_granularity=0.1,
             heading_scoring=heading, simple_attractor=attractor, hst=0.1,
             goal_x=local[-1, 0], goal_y=local[-1, 1], impossible=60.0 * 60.0,
             acc_x=p.acc_lim_x, acc_y=p.acc_lim_y, acc_th=p.acc_lim_theta,
             b_p=0.6, b_g=0.8, c_o=0.01)  # fmt: skip
    samples = np.column_stack([s.vx, s.vy, s.omega])
    moving = s.status != SampleStatus.NO_MOTION
    statuses, totals, best, _ = ref.search(
        data, 0.05, 0.0, 0.0, ROUND.vertices, path_grid, goal_grid, local[:, :2], (x, y, th),
        vel32, samples, moving, c,
    )  # fmt: skip
    assert s.chosen == best
    first = statuses[int(np.argmax(moving))] if moving.any() else None
    shared = first in (SampleStatus.OFF_MAP, SampleStatus.COLLISION) or (
        first == SampleStatus.NO_PATH and not heading
    )
    if shared and all(st == first for st, mv in zip(statuses, moving, strict=True) if mv):
        # the start pose fails for every sample: nothing is skipped
        assert s.status[moving].tolist() == [first] * int(moving.sum())
        return
    lows = [ref.least_cost(path_grid, goal_grid, 0.05, 0.0, 0.0, (x, y, th), vel32, smp, c)
            if mv else None for smp, mv in zip(samples, moving, strict=True)]  # fmt: skip
    skipped = s.status == SampleStatus.SKIPPED
    # after the first legal sample (up to it the loop's order is kept), skipped before any
    # rollout: every sample the least possible costs rule out
    legal = [i for i, st in enumerate(statuses) if st == SampleStatus.KEPT]
    ruled_out = np.array(ref.skipped(lows, totals, best))
    ruled_out[: legal[0] + 1 if legal else len(statuses)] = False
    assert np.all(skipped[ruled_out])
    # skipped on the way: only what cannot win (illegal, costlier, or a later tie)
    for i in np.flatnonzero(skipped):
        assert statuses[i] != SampleStatus.KEPT or (totals[i], i) > (totals[best], best)
    seen = ~skipped
    assert s.status[seen].tolist() == [st for st, k in zip(statuses, seen, strict=True) if k]
    want = np.array(totals)
    np.testing.assert_array_equal(s.total[seen], want[seen])


@pytest.mark.kernels
@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from([0.0, -0.0, 1.0, 2.5, 2.5, 1e-300, -3.0, math.inf, 7.25, 1e300]) |
                st.floats(-1e6, 1e6, allow_nan=False), max_size=300))  # fmt: skip
def test_stable_argsort_is_numpys(values: list[float]) -> None:
    v = np.array(values, dtype=np.float64)
    np.testing.assert_array_equal(stable_argsort(v), np.argsort(v, kind="stable"))


def test_stable_argsort_refuses_nan() -> None:
    with pytest.raises(ValueError, match="without NaN"):
        stable_argsort(np.array([1.0, math.nan]))


def tie_scene(seed: int) -> tuple[Costmap, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A 40 x 40 map at 0.05 m and integer distance grids: with unit weights every cost is a
    small integer, so ties between samples are the rule. Every third seed's map is a ramp (cost
    up by one a column, goal distance down by one) over which the rollouts toward +x all tie,
    the slower (earlier) ones with the higher least possible cost; the others are random."""
    rng = np.random.default_rng(seed)
    cols = np.arange(40, dtype=np.float64)
    if seed % 3 == 2:
        data = np.tile(np.arange(40, dtype=np.uint8), (40, 1))
        goal_grid = np.tile(40.0 - cols, (40, 1))
        path_grid = np.zeros(data.shape)
        pose = np.array([1.0, 1.0, float(rng.uniform(-0.3, 0.3))])
    else:
        data = rng.choice(np.array([0, 0, 0, 1, 2, 3, 20, 254], dtype=np.uint8), size=(40, 40))
        data[14:26, 14:26] = rng.choice(np.array([0, 0, 1, 2], dtype=np.uint8), size=(12, 12))
        path_grid = rng.integers(0, 3, data.shape).astype(np.float64)
        goal_grid = rng.integers(0, 3, data.shape).astype(np.float64)
        pose = np.array([1.0, 1.0, float(rng.uniform(-3, 3))])
    plan = np.array([[1.0, 1.0, 0.0], [1.8, float(rng.uniform(0.2, 1.8)), 0.0]])
    return Costmap(data, 0.05, 0.0, 0.0), pose, plan, path_grid, goal_grid


@pytest.mark.kernels
def test_ties_that_cannot_win_are_skipped_and_the_choice_is_the_complete_searchs() -> None:
    """Synthetic ticks full of exact ties, searched without keep_rollouts and with it (the
    reference): the same choice, cost, terms and rollout; every sample not SKIPPED has the
    complete search's status and total; a SKIPPED one cannot win (illegal, costlier, or a tie
    after the choice); with nothing legal, every status is the complete search's. The ticks
    include later ties that are skipped, choices that had to displace a later sample of the
    same cost reached first (a tie that can win is rolled out), and ticks with nothing legal."""
    skipped_ties = displaced = no_legal = 0
    for seed in range(40):
        cm, pose, plan, path_grid, goal_grid = tie_scene(seed)
        rng = np.random.default_rng(seed)
        p = RevisitedParams(vx_samples=4, vy_samples=3, vtheta_samples=4, min_vel_x=-0.3,
                            path_distance_bias=1.0, goal_distance_bias=1.0, occdist_scale=1.0,
                            meter_scoring=False, sim_time=float(rng.uniform(0.5, 1.2)),
                            heading_scoring=seed % 4 == 3 or seed % 5 == 4,
                            heading_scoring_timestep=0.1)  # fmt: skip
        if seed % 5 == 4:
            # no goal distance anywhere: every rollout fails by its scored pose, or before it
            goal_grid[:] = 1e9
        v = vel(*rng.uniform(-0.2, 0.2, 3))
        lim = tick_limits(p, v, 1.0, seed % 2 == 1, 0.05)
        smp = sample_velocities(lim, p)
        samples = np.column_stack([smp.vx, smp.vy, smp.omega])
        cfg = rollout_config(p, cm, plan)
        args = (cm, ROUND.vertices, path_grid, goal_grid, plan, pose, v, cfg, samples,
                smp.moving)  # fmt: skip
        full = search(*args, keep_rollouts=True)
        pruned = search(*args, keep_rollouts=False)
        best = full.best
        assert pruned.best == best
        assert not (full.status == SampleStatus.SKIPPED).any()
        if best < 0:
            # nothing legal: every sample rolled out to its first illegal pose, as complete
            assert pruned.best_rollout is None
            np.testing.assert_array_equal(pruned.status, full.status)
            no_legal += 1
            continue
        assert pruned.best_cost == full.best_cost
        np.testing.assert_array_equal(pruned.terms[best], full.terms[best])
        assert pruned.best_rollout is not None
        assert full.best_rollout is not None
        np.testing.assert_array_equal(pruned.best_rollout, full.best_rollout)
        skipped = pruned.status == SampleStatus.SKIPPED
        seen = ~skipped
        np.testing.assert_array_equal(pruned.status[seen], full.status[seen])
        np.testing.assert_array_equal(pruned.total[seen], full.total[seen])
        np.testing.assert_array_equal(pruned.terms[seen], full.terms[seen])
        kept = full.status == SampleStatus.KEPT
        for i in np.flatnonzero(skipped & kept):
            assert (full.total[i], i) > (full.best_cost, best)
        index = np.arange(len(samples))
        tie = kept & (full.total == full.best_cost)
        skipped_ties += int((skipped & tie & (index > best)).sum())
        # least possible costs (no heading term): a later tie whose bound is below the choice's
        # is rolled out before it and must be displaced by the choice's earlier index
        low = full.terms[:, 0] + full.terms[:, 1]
        displaced += int((tie & (index > best) & (low < low[best])).any())
    assert skipped_ties > 0
    assert displaced > 0
    assert no_legal > 0
