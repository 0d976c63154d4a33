"""The revisited-dwa planner (planners.md section 6): decisions, escape, goal approach, kernel."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.errors import PlannerError
from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig, load_planner
from dwatune.planners.revisited_dwa import RevisitedDWAPlanner
from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.planners.shared.footprint_cost import footprint_costs
from dwatune.planners.shared.grids import densify_plan
from dwatune.planners.shared.plan import prune_plan, transform_plan
from dwatune.types import Costmap, DecisionStatus, PlannerInput, SampleStatus
from tests.reference import footprint_cost as ref_fc
from tests.reference import grids as ref_grids
from tests.reference import revisited as ref
from tests.test_revisited_window import TOL, H, frac, inside, vel

# --- the planner -------------------------------------------------------------------------------

RIDGEBACK = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]
FOOTPRINT = Footprint.build(RIDGEBACK, padding=0.01)
START = np.array([3.0, 3.025, 0.0])


def make(keep: bool = False, threads: int = 1, **kw: object) -> RevisitedDWAPlanner:
    config = PlannerConfig(RevisitedParams(**kw), FOOTPRINT)  # type: ignore[arg-type]
    return RevisitedDWAPlanner(config, keep_rollouts=keep, threads=threads)


def line_plan(x0: float, x1: float, y: float = 3.025, yaw: float = 0.0) -> np.ndarray:
    n = round(abs(x1 - x0) / 0.05) + 1
    return np.column_stack([np.linspace(x0, x1, n), np.full(n, y), np.full(n, yaw)])


def tick(pl: RevisitedDWAPlanner, data: np.ndarray, plan: np.ndarray, pose=START, v=(0, 0, 0)):
    cm = Costmap(data, 0.05, 0.0, 0.0)
    return pl.plan(PlannerInput(cm, np.asarray(pose, dtype=float), vel(*v), plan))


def test_decision_holds_every_sample_of_the_loop() -> None:
    free = np.zeros((120, 120), dtype=np.uint8)
    d = tick(make(keep=True), free, line_plan(3.0, 5.9), v=(0.2, 0.05, 0.1))
    s = d.samples
    assert s is not None
    assert (d.status, d.mode) == (DecisionStatus.OK, "sampling")
    assert len(s) == 20 * 10 * 20
    assert s.group_names == ("window", "escape")
    assert np.all(s.group == 0)
    assert s.term_names == ("path_dist", "goal_dist", "occ_cost")
    assert s.term_scales.tolist() == [0.6, 0.8, 0.01]
    assert set(np.unique(s.status).tolist()) <= {SampleStatus.KEPT, SampleStatus.NO_MOTION}
    kept = s.status == SampleStatus.KEPT
    np.testing.assert_allclose(s.terms[kept] @ s.term_scales, s.total[kept], rtol=1e-12)
    assert np.all(np.isnan(s.total[~kept]))
    assert s.chosen == int(np.nanargmin(s.total))  # the first least cost
    assert d.cost == s.total[s.chosen]
    np.testing.assert_allclose(d.command, [s.vx[s.chosen], s.vy[s.chosen], s.omega[s.chosen]])
    assert s.rollouts is not None
    assert len(s.rollouts) == len(s)
    assert s.chosen_rollout is not None
    np.testing.assert_array_equal(s.rollouts[s.chosen], s.chosen_rollout)
    assert d.extras["limits"]["samples"] == [20, 10, 20]
    assert {"plan", "grids", "search"} <= set(d.timings)
    plain = tick(make(), free, line_plan(3.0, 5.9)).samples
    assert plain is not None
    assert plain.rollouts is None


@settings(max_examples=12, deadline=None)
@given(frac, frac, frac, st.booleans(), st.sampled_from(["ellipse", "rectangle"]))
def test_kept_samples_lie_in_their_limits(fx: float, fy: float, fw: float, escaping: bool,
                                          admissible: str) -> None:  # fmt: skip
    p = RevisitedParams(min_vel_x=-0.2, admissible_set=admissible, vx_samples=8, vy_samples=6,
                        vtheta_samples=6)  # fmt: skip
    pl = RevisitedDWAPlanner(PlannerConfig(p, FOOTPRINT))
    if escaping:
        pl.set_state({**pl.get_state(), "escaping": True, "escape_x": 3.0, "escape_y": 3.025})
    v = inside(p, np.array([fx, fy, fw]), escaping)
    d = tick(pl, np.zeros((120, 120), dtype=np.uint8), line_plan(3.0, 5.9), v=tuple(v))
    s, lim = d.samples, d.extras["limits"]
    assert s is not None
    assert lim["escaping"] == escaping
    kept = np.flatnonzero(s.status == SampleStatus.KEPT)
    assert kept.size > 0
    v32 = v.astype(np.float32).astype(float)
    for i in kept:
        vx, vy, w = float(s.vx[i]), float(s.vy[i]), float(s.omega[i])
        assert lim["vx"][0] - TOL <= vx <= lim["vx"][1] + TOL
        assert lim["omega"][0] - TOL <= w <= lim["omega"][1] + TOL
        assert abs(vx - v32[0]) <= p.acc_lim_x * H + TOL
        assert abs(w - v32[2]) <= p.acc_lim_theta * H + TOL
        forward, backward, lateral = lim["axes"]
        if admissible == "ellipse":
            axis_x = forward if vx >= 0 else backward
            assert (vx / axis_x) ** 2 + (vy / lateral) ** 2 <= 1.0 + TOL
        else:
            assert abs(vy) <= lateral + TOL


def boxed(seed: int) -> np.ndarray:
    """A 120 x 120 map with random lethal boxes and a ring of inflation-like cost."""
    rng = np.random.default_rng(seed)
    data = np.zeros((120, 120), dtype=np.uint8)
    for _ in range(int(rng.integers(3, 12))):
        x, y = rng.integers(0, 120, 2)
        w, h = rng.integers(1, 8, 2)
        data[max(0, y - 2) : y + h + 2, max(0, x - 2) : x + w + 2] = np.maximum(
            data[max(0, y - 2) : y + h + 2, max(0, x - 2) : x + w + 2], 120
        )
        data[y : y + h, x : x + w] = 254
    data[52:70, 50:72] = 0  # the robot starts clear
    return data


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1), frac, frac)
def test_chosen_rollout_never_touches_a_lethal_cell(seed: int, fx: float, fy: float) -> None:
    data = boxed(seed)
    pl = make(keep=True, vx_samples=6, vy_samples=5, vtheta_samples=5)
    d = tick(pl, data, line_plan(3.0, 5.9), v=(0.5 * fx, 0.4 * fy - 0.2, 0.0))
    s = d.samples
    assert s is not None
    assert s.rollouts is not None
    cm = Costmap(data, 0.05, 0.0, 0.0)
    for i in np.flatnonzero(s.status == SampleStatus.KEPT):
        assert np.all(footprint_costs(cm, FOOTPRINT.vertices, s.rollouts[i]) >= 0.0)
    if s.chosen >= 0:
        assert s.chosen_rollout is not None
        assert np.all(footprint_costs(cm, FOOTPRINT.vertices, s.chosen_rollout) >= 0.0)
    else:
        assert d.status == DecisionStatus.NO_VALID_TRAJECTORY
        assert d.command.tolist() == [0.0, 0.0, 0.0]


def test_no_legal_sample_starts_an_escape_that_searches_backward() -> None:
    pl = make(keep=True)  # every sample's status (without keep_rollouts most are skipped)
    behind = line_plan(3.0, 0.5)  # the goal lies behind the robot
    # Tick 1: a lethal cell on the footprint's rear edge: every rollout collides at once.
    trapped = np.zeros((120, 120), dtype=np.uint8)
    trapped[60, 50] = 254
    d = tick(pl, trapped, behind)
    assert d.status == DecisionStatus.NO_VALID_TRAJECTORY
    assert d.mode == "sampling"
    assert d.command.tolist() == [0.0, 0.0, 0.0]
    assert d.samples is not None
    assert d.samples.chosen == -1
    assert d.samples.chosen_rollout is None
    assert set(np.unique(d.samples.status).tolist()) == {SampleStatus.COLLISION}
    state = pl.get_state()
    assert state["escaping"]
    assert (state["escape_x"], state["escape_y"]) == (3.0, float(np.float32(3.025)))  # float32
    assert json.loads(json.dumps(state)) == state
    # Tick 2: the cell is gone, a wall stands just ahead. Halved limits, doubled counts, and
    # backing up is searched like any other motion: here it wins (the goal is behind).
    walled = np.zeros((120, 120), dtype=np.uint8)
    walled[:, 71:] = 254
    d = tick(pl, walled, behind)
    s = d.samples
    assert s is not None
    assert d.status == DecisionStatus.OK
    assert len(s) == 40 * 20 * 40
    assert np.all(s.group == 1)
    lim = d.extras["limits"]
    assert lim["escaping"]
    assert lim["samples"] == [40, 20, 40]
    assert lim["vx"] == pytest.approx([-2.5 * H, 2.5 * H])
    back = (s.vx < 0) & (s.status == SampleStatus.KEPT)
    assert np.count_nonzero(back) > 1000
    assert d.command[0] < 0.0
    assert s.vx[s.chosen] < 0.0
    assert np.any((s.vx > 0.05) & (s.status == SampleStatus.COLLISION))
    # Tick 3: 0.15 m back (more than escape_reset_dist): still escaping, then reset.
    d = tick(pl, walled, behind, pose=(2.85, 3.025, 0.0))
    assert d.samples is not None
    assert np.all(d.samples.group == 1)
    assert not pl.get_state()["escaping"]
    d = tick(pl, walled, behind, pose=(2.85, 3.025, 0.0))
    assert d.samples is not None
    assert len(d.samples) == 4000
    assert np.all(d.samples.group == 0)


def test_escape_ends_on_turning_or_moving_away() -> None:
    free = np.zeros((120, 120), dtype=np.uint8)
    plan = line_plan(3.0, 5.9)
    esc = {"escaping": True, "escape_x": 3.0, "escape_y": 3.025, "escape_theta": 0.0}
    for pose, ends in (((3.05, 3.025, 0.0), False), ((3.0, 3.025, 1.6), True),
                       ((3.11, 3.025, 0.0), True), ((3.0, 3.025, -1.5), False)):  # fmt: skip
        pl = make(vx_samples=4, vy_samples=3, vtheta_samples=4)
        pl.set_state({**pl.get_state(), **esc})
        d = tick(pl, free, plan, pose=pose)
        assert d.samples is not None
        assert np.all(d.samples.group == 1)
        assert pl.get_state()["escaping"] is not ends


def test_goal_approach_is_trajectory_planners() -> None:
    free = np.zeros((120, 120), dtype=np.uint8)
    plan = line_plan(2.5, 3.05)
    assert tick(make(), free, plan).mode == "goal_reached"
    turned = plan.copy()
    turned[-1, 2] = 1.0
    d = tick(make(), free, turned, v=(0.3, 0.0, 0.0))
    assert (d.mode, d.status) == ("stop", DecisionStatus.OK)
    assert d.command.tolist() == pytest.approx([0.3 - 2.5 * H, 0.0, 0.0])
    pl = make()
    d = tick(pl, free, turned)
    assert (d.mode, d.status) == ("rotate_to_goal", DecisionStatus.OK)
    assert d.command[0] == d.command[1] == 0.0
    assert d.command[2] >= 0.4
    assert pl.get_state()["rotating_to_goal"]
    assert tick(make(), free, plan[:0]).status == DecisionStatus.NO_PLAN


@pytest.mark.parametrize(
    ("key", "value"),
    [("admissible_set", "circle"), ("vy_samples", 0), ("sim_time", 0.0)],
)
def test_bad_parameters_are_refused(key: str, value: object) -> None:
    with pytest.raises(PlannerError, match=f"RevisitedDWAPlannerROS/{key}"):
        make(**{key: value})
    with pytest.raises(PlannerError, match="threads"):
        make(threads=0)


def test_registered_as_revisited_dwa() -> None:
    cls = load_planner("revisited-dwa")
    assert cls is RevisitedDWAPlanner
    assert cls.Params is RevisitedParams


# --- the search kernel against the reference ---------------------------------------------------

ROUND = Footprint.build(robot_radius=0.22)
FOOT22 = ROUND.vertices


@pytest.mark.parametrize("keep", [True, False], ids=["complete", "pruned"])
@pytest.mark.kernels
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans(), st.booleans(), st.booleans())
def test_search_matches_reference(
    keep: bool, seed: int, heading: bool, attractor: bool, esc: bool
) -> None:
    """Complete: every total is the reference's. Pruned (no keep_rollouts): the same choice, and
    the same status and total for every sample not SKIPPED; a sample is SKIPPED only where it
    cannot win (illegal, costlier than the choice, or a tie after it)."""
    rng = np.random.default_rng(seed)
    data = rng.choice(np.array([0, 0, 0, 40, 200, 253, 254, 255], dtype=np.uint8), size=(24, 24))
    data[8:16, 8:16] = rng.choice(np.array([0, 0, 30, 253], dtype=np.uint8), size=(8, 8))
    cm = Costmap(data, 0.1, 0.0, 0.0)
    p = RevisitedParams(
        vx_samples=3, vy_samples=3, vtheta_samples=3, sim_time=float(rng.uniform(0.3, 1.2)),
        sim_granularity=0.05, angular_sim_granularity=0.1, min_vel_x=-0.2,
        heading_scoring=heading, simple_attractor=attractor, heading_scoring_timestep=0.1,
        meter_scoring=bool(rng.integers(2)),
    )  # fmt: skip
    pl = RevisitedDWAPlanner(PlannerConfig(p, ROUND), keep_rollouts=keep)
    if esc:
        pl.set_state({**pl.get_state(), "escaping": True, "escape_x": 1.2, "escape_y": 1.2})
    plan = np.column_stack([rng.uniform(0.0, 2.4, 4), rng.uniform(0.0, 2.4, 4), np.zeros(4)])
    plan[0, :2] = (1.2, 1.2)
    pose = np.array([1.2, 1.2, float(rng.uniform(-3, 3))])
    v = vel(*rng.uniform(-0.3, 0.3, 3)) if rng.integers(2) else vel()  # at rest: a dead band
    d = pl.plan(PlannerInput(cm, pose, v, plan))
    if d.mode != "sampling":
        return
    s = d.samples
    assert s is not None
    plan = prune_plan(transform_plan(plan, pose, cm), pose)
    dense = densify_plan(plan, cm.resolution)
    x, y, th = (float(np.float32(a)) for a in pose)
    vel32 = [float(np.float32(a)) for a in v]
    within = np.zeros(data.shape, dtype=bool)
    cells = ref_fc.footprint_cells(data.shape, 0.1, 0.0, 0.0, FOOT22, x, y, th, True)
    for cx, cy in cells:
        within[cy, cx] = True
    path_grid = ref_grids.bfs(data, ref_grids.seeds(data, 0.1, 0.0, 0.0, dense), within)
    gcells, gvalues = ref.along_plan_seeds(data, 0.1, 0.0, 0.0, dense)
    goal_grid = ref_grids.dijkstra(data, gcells, gvalues)
    scale = 0.1 if p.meter_scoring else 1.0
    c = dict(sim_time=p.sim_time, sim_granularity=0.05, angular_sim_granularity=0.1,
             heading_scoring=heading, simple_attractor=attractor, hst=0.1,
             goal_x=plan[-1, 0], goal_y=plan[-1, 1], impossible=24.0 * 24.0,
             acc_x=p.acc_lim_x, acc_y=p.acc_lim_y, acc_th=p.acc_lim_theta,
             b_p=0.6 * scale, b_g=0.8 * scale, c_o=0.01)  # fmt: skip
    samples = np.column_stack([s.vx, s.vy, s.omega])
    moving = s.status != SampleStatus.NO_MOTION
    statuses, totals, best, poses = ref.search(
        data, 0.1, 0.0, 0.0, FOOT22, path_grid, goal_grid, plan[:, :2], (x, y, th), vel32,
        samples, moving, c,
    )  # fmt: skip
    want = np.array(totals)
    skipped = s.status == SampleStatus.SKIPPED
    assert keep is False or not skipped.any()
    # what is skipped could not win: illegal, costlier, or a later tie
    for i in np.flatnonzero(skipped):
        assert statuses[i] != SampleStatus.KEPT or (totals[i], i) > (totals[best], best)
    assert [st for st, k in zip(statuses, skipped, strict=True) if not k] == s.status[
        ~skipped
    ].tolist()
    # everything not skipped is costed exactly
    np.testing.assert_array_equal(s.total[~skipped], want[~skipped])
    assert s.chosen == best
    if best >= 0:
        assert s.chosen_rollout is not None
        np.testing.assert_array_equal(s.chosen_rollout, np.array(poses).reshape(-1, 3))


def test_threads_do_not_change_the_decision() -> None:
    data = boxed(7)
    plan = line_plan(3.0, 5.9)
    one, two = make(keep=True), make(keep=True, threads=2)
    a = tick(one, data, plan, v=(0.3, -0.1, 0.2)).samples
    b = tick(two, data, plan, v=(0.3, -0.1, 0.2)).samples
    assert a is not None
    assert b is not None
    assert a.chosen == b.chosen
    for name in ("vx", "vy", "omega", "status", "terms", "total", "chosen_rollout"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.rollouts is not None
    assert b.rollouts is not None
    assert all(np.array_equal(r, q) for r, q in zip(a.rollouts, b.rollouts, strict=True))
