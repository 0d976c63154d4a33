import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.errors import PlannerError
from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig, load_planner
from dwatune.planners.shared.plan import prune_plan, transform_plan
from dwatune.planners.trajectory import TrajectoryPlanner
from dwatune.planners.trajectory.candidates import parse_y_vels
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.planners.trajectory.search import GROUP_NAMES
from dwatune.planners.trajectory.state import TPState
from dwatune.types import Costmap, DecisionStatus, PlannerInput, SampleStatus
from tests.reference import footprint_cost as fpref
from tests.reference import trajectory as tpref

SQUARE = Footprint(np.array([[-0.2, -0.2], [-0.2, 0.2], [0.2, 0.2], [0.2, -0.2]]))
FAST = {"vx_samples": 4, "vtheta_samples": 5, "sim_time": 1.0}


def _planner(keep: bool = False, **over: object) -> TrajectoryPlanner:
    params = replace(TrajectoryParams(), **{**FAST, **over})
    return TrajectoryPlanner(PlannerConfig(params, SQUARE, 20.0), keep_rollouts=keep)


def _costmap(size: int = 60) -> Costmap:
    """3 m square at 0.05 m, the robot's origin at its centre."""
    return Costmap(np.zeros((size, size), dtype=np.uint8), 0.05, -1.5, -1.5)


def _line(x0: float, y0: float, x1: float, y1: float, n: int = 20) -> np.ndarray:
    yaw = math.atan2(y1 - y0, x1 - x0)
    return np.column_stack([np.linspace(x0, x1, n), np.linspace(y0, y1, n), np.full(n, yaw)])


def _input(cm: Costmap, plan: np.ndarray, pose=(0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0)):
    return PlannerInput(cm, np.array(pose, float), np.array(vel, float), plan)


def _groups(samples) -> list[str]:
    return [samples.group_names[g] for g in samples.group]


def test_registered_and_named() -> None:
    assert load_planner("trajectory") is TrajectoryPlanner
    assert TrajectoryPlanner.name == "trajectory"
    assert TrajectoryPlanner.Params is TrajectoryParams


@pytest.mark.parametrize("key", ["vx_samples", "vtheta_samples"])
def test_no_sample_is_rejected(key: str) -> None:
    with pytest.raises(PlannerError, match=key):
        _planner(**{key: 0})


def test_candidate_order_on_a_free_map() -> None:
    planner = _planner()
    d = planner.plan(_input(_costmap(), _line(0.0, 0.0, 1.4, 0.0)))
    s = d.samples
    assert s is not None
    nf = 4 * 5
    assert _groups(s) == ["forward"] * nf + ["holonomic"] * 2 + ["in_place"] * 5
    # Each vx: w = 0 first, then w_min upward in vtheta_samples - 1 steps (w_max never sampled).
    win = d.extras["window"]
    assert s.omega[0] == 0.0
    assert s.omega[1] == pytest.approx(win[2])
    assert s.omega[1:5].max() < win[3]
    assert s.vx[0] == win[0]
    assert s.vx[nf - 1] == pytest.approx(win[1])
    assert (s.vx[nf], s.vy[nf], s.vx[nf + 1], s.vy[nf + 1]) == (0.1, 0.1, 0.1, -0.1)
    assert d.mode == "sampling"
    assert d.status is DecisionStatus.OK
    assert s.group_names == GROUP_NAMES
    assert d.command[0] > 0.0  # the clear path ahead is taken
    assert d.cost == s.total[s.chosen]
    assert np.nanmin(s.total[:nf]) == s.total[s.chosen]


def test_ties_keep_the_earlier_forward_sample() -> None:
    over = dict(max_vel_x=0.0, min_vel_theta=0.0, max_vel_theta=0.0, holonomic_robot=False)
    inp = _input(_costmap(), _line(0.5, 0.0, 1.4, 0.0))
    d = _planner(keep=True, **over).plan(inp)
    s = d.samples
    assert s is not None
    # Every forward sample is the stand-still (0, 0, 0), all with the same cost.
    forward = np.flatnonzero(s.group == 0)
    assert np.all(s.total[forward] == s.total[0])
    assert s.chosen == 0
    # Without keep_rollouts the later ties are not costed: they cannot beat the first.
    pruned = _planner(**over).plan(inp).samples
    assert pruned is not None
    assert pruned.chosen == 0
    assert pruned.total[0] == s.total[0]
    assert np.all(np.isnan(pruned.total[forward[1:]]))
    assert np.array_equal(pruned.status, s.status)


def test_in_place_rules() -> None:
    planner = _planner(holonomic_robot=False, min_in_place_vel_theta=0.4)
    # A plan behind the robot makes turning better than driving, which the wall forbids.
    cm = _costmap()
    cm.data[:, 36:40] = 254  # a wall 0.3 m ahead of the footprint's front
    d = planner.plan(_input(cm, _line(-0.1, 0.0, -1.3, 0.0), vel=(0.0, 0.0, 0.0)))
    s = d.samples
    assert s is not None
    inplace = np.flatnonzero(s.group == 2)
    raw = np.linspace(d.extras["window"][2], d.extras["window"][3], 5)
    dw = raw[1] - raw[0]
    for i, w in zip(inplace, raw, strict=True):
        assert abs(s.omega[i]) >= 0.4  # limited to min_in_place
        assert s.omega[i] == pytest.approx(math.copysign(max(abs(w), 0.4), w if w else -1.0))
        if abs(w) <= dw + 1e-12 and s.status[i] != SampleStatus.COLLISION:
            assert s.status[i] == SampleStatus.RULE
    assert s.group[s.chosen] == 2
    assert d.command[0] == 0.0
    assert d.command[2] != 0.0
    assert planner.state.rotating_left or planner.state.rotating_right


def test_in_place_stuck_direction_is_refused() -> None:
    cm = _costmap()
    cm.data[:, 36:40] = 254
    plan = _line(-0.1, 0.0, -1.3, 0.0)
    first = _planner(holonomic_robot=False)
    d = first.plan(_input(cm, plan))
    w = d.command[2]
    blocked = _planner(holonomic_robot=False)
    blocked.set_state({"stuck_left": w < 0, "stuck_right": w > 0})
    d2 = blocked.plan(_input(cm, plan))
    s = d2.samples
    assert s is not None
    same_side = [i for i in np.flatnonzero(s.group == 2) if s.omega[i] * w > 0]
    assert any(s.status[i] == SampleStatus.OSCILLATION for i in same_side)
    assert d2.command[2] * w <= 0.0


def test_rotating_twice_the_same_way_sets_stuck() -> None:
    cm = _costmap()
    cm.data[:, 36:40] = 254
    plan = _line(-0.1, 0.0, -1.3, 0.0)
    planner = _planner(holonomic_robot=False)
    d = planner.plan(_input(cm, plan))
    left = d.command[2] > 0
    planner.plan(_input(cm, plan))
    assert planner.state.stuck_left if left else planner.state.stuck_right


def _boxed(cm: Costmap) -> Costmap:
    """Lethal cells on the footprint's outline at the start: every rollout collides."""
    cm.data[26:35, 26] = 254
    return cm


def test_escape_backs_into_the_wall() -> None:
    planner = _planner()
    d = planner.plan(_input(_boxed(_costmap()), _line(0.0, 0.0, 1.4, 0.0)))
    s = d.samples
    assert s is not None
    assert d.mode == "escape"
    assert d.status is DecisionStatus.OK
    assert d.command.tolist() == [-0.1, 0.0, 0.0]
    assert d.cost == 1.0  # the collision cost -1 becomes +1
    assert _groups(s)[-1] == "escape"
    assert s.chosen == len(s) - 1
    assert s.status[s.chosen] == SampleStatus.COLLISION
    assert planner.state.escaping
    # Escaping: the forward and holonomic blocks are skipped.
    d2 = planner.plan(_input(_boxed(_costmap()), _line(0.0, 0.0, 1.4, 0.0)))
    assert d2.samples is not None
    assert set(_groups(d2.samples)) <= {"in_place", "lateral", "escape"}


def test_escape_resets_after_moving_away() -> None:
    planner = _planner()
    planner.set_state({"escaping": True, "escape_x": 0.5, "escape_y": 0.0})
    d = planner.plan(_input(_costmap(), _line(0.0, 0.0, 1.4, 0.0)))
    assert not planner.state.escaping
    assert d.samples is not None
    assert "forward" not in _groups(d.samples)  # skipped this cycle, reset afterwards


def test_no_path_commands_zero() -> None:
    cm = _costmap()
    cm.data[:, 44:47] = 254  # the whole plan lies beyond a full-height wall
    cm.data[:, 45] = 255
    planner = _planner()
    d = planner.plan(_input(cm, _line(0.9, 0.0, 1.4, 0.0)))
    assert d.status is DecisionStatus.NO_VALID_TRAJECTORY
    assert d.command.tolist() == [0.0, 0.0, 0.0]
    assert d.samples is not None
    assert d.samples.chosen == -1
    assert d.samples.count(SampleStatus.NO_PATH) == len(d.samples)
    assert not planner.state.escaping  # -2 does not enter escape mode


def test_lateral_block_after_everything_else_fails() -> None:
    cm = _costmap()
    cm.data[:, 35:40] = 254  # wall ahead
    cm.data[:, 20:25] = 254  # wall behind
    planner = _planner(min_vel_x=0.2, max_vel_x=0.3, y_vels="-0.3,0.3")
    d = planner.plan(_input(cm, _line(0.0, 0.3, 0.0, 1.4)))
    s = d.samples
    assert s is not None
    assert "lateral" in _groups(s)
    assert s.group_names[s.group[s.chosen]] == "lateral"
    # The look-ahead looks along the heading, into the wall, for both: the first one is kept.
    assert d.command.tolist() == [0.0, -0.3, 0.0]
    assert planner.state.strafe_right  # block (D) sets the opposite flag (original quirk)
    assert not planner.state.strafe_left


def test_swapped_flags_in_block_d() -> None:
    p = TrajectoryParams()
    st = TPState(strafe_right=True)
    st.after_sampling(p, np.array([0.0, 0.3, 0.0]), 0.0, 0.0, 0.0, swapped=True)
    assert st.stuck_right_strafe
    assert st.strafe_left
    st = TPState(rotating_right=True)
    st.after_sampling(p, np.array([0.0, 0.0, -0.5]), 0.0, 0.0, 0.0, swapped=True)
    assert st.stuck_right
    assert st.rotating_left
    st = TPState(rotating_right=True)
    st.after_sampling(p, np.array([0.0, 0.0, -0.5]), 0.0, 0.0, 0.0, swapped=False)
    assert st.stuck_right
    assert not st.rotating_left


def test_flags_clear_after_moving() -> None:
    st = TPState(stuck_left=True, rotating_left=True, prev_x=0.0, prev_y=0.0)
    st.after_sampling(TrajectoryParams(), np.array([0.3, 0.0, 0.0]), 0.2, 0.0, 0.0, swapped=False)
    assert not st.stuck_left
    assert not st.rotating_left


def test_state_round_trip() -> None:
    planner = _planner()
    planner.set_state({"stuck_left": True, "escape_x": 0.25, "escaping": True})
    state = planner.get_state()
    assert state["stuck_left"] is True
    assert state["escape_x"] == 0.25
    other = _planner()
    other.set_state(state)
    assert other.get_state() == state
    with pytest.raises(PlannerError, match="bogus"):
        other.set_state({"bogus": 1})


def test_goal_reached_and_approach() -> None:
    cm = _costmap()
    plan = _line(-0.5, 0.0, 0.05, 0.0)
    d = _planner().plan(_input(cm, plan))
    assert d.status is DecisionStatus.GOAL_REACHED
    assert d.mode == "goal_reached"
    plan[:, 2] = 1.0
    moving = _planner().plan(_input(cm, plan, vel=(0.3, 0.0, 0.2)))
    assert moving.mode == "stop"
    assert moving.command.tolist() == pytest.approx([0.3 - 2.5 * 0.05, 0.0, 0.2 - 3.2 * 0.05])
    planner = _planner()
    turning = planner.plan(_input(cm, plan))
    assert turning.mode == "rotate_to_goal"
    assert planner.state.rotating_to_goal
    w = turning.command[2]
    assert w == pytest.approx(0.4)  # from rest one period allows 0.16: min_in_place wins


def test_rotate_to_goal_is_bounded_by_the_wrappers_max_rotational_vel() -> None:
    cm = _costmap()
    plan = _line(-0.5, 0.0, 0.05, 0.0)
    plan[:, 2] = 3.0  # far from the goal yaw: only the bound limits the turn
    # From rest, with a large acceleration limit one period allows any speed.
    fast = dict(acc_lim_theta=100.0, max_vel_theta=2.0, min_vel_theta=-2.0)
    turning = _planner(**fast).plan(_input(cm, plan))
    assert turning.mode == "rotate_to_goal"
    assert turning.command[2] == pytest.approx(1.0)  # max_rotational_vel's default
    wider = _planner(**fast, max_rotational_vel=1.8).plan(_input(cm, plan))
    assert wider.command[2] == pytest.approx(1.8)


def test_latch_keeps_rotating_outside_tolerance() -> None:
    planner = _planner(latch_xy_goal_tolerance=True)
    cm = _costmap()
    plan = _line(-0.5, 0.0, 0.05, 0.0)
    plan[:, 2] = 1.0
    planner.plan(_input(cm, plan))
    assert planner.state.xy_latch
    d = planner.plan(_input(cm, plan, pose=(-0.3, 0.0, 0.0)))
    assert d.mode == "rotate_to_goal"


def test_no_plan() -> None:
    d = _planner().plan(_input(_costmap(), None))
    assert d.status is DecisionStatus.NO_PLAN
    far = _planner().plan(_input(_costmap(), _line(5.0, 5.0, 6.0, 6.0)))
    assert far.status is DecisionStatus.NO_PLAN


def test_rollouts_kept_on_request() -> None:
    cm = _costmap()
    d = _planner(keep=True).plan(_input(cm, _line(0.0, 0.0, 1.4, 0.0)))
    s = d.samples
    assert s is not None
    assert s.rollouts is not None
    assert len(s.rollouts) == len(s)
    assert s.chosen_rollout is not None
    np.testing.assert_array_equal(s.rollouts[s.chosen], s.chosen_rollout)
    assert s.chosen_rollout[0].tolist() == [0.0, 0.0, 0.0]
    plain = _planner().plan(_input(cm, _line(0.0, 0.0, 1.4, 0.0)))
    assert plain.samples is not None
    assert plain.samples.rollouts is None
    assert plain.command.tolist() == d.command.tolist()
    assert "plan" in d.timings


def test_heading_scoring_terms() -> None:
    d = _planner(heading_scoring=True, sim_granularity=0.05).plan(
        _input(_costmap(), _line(0.0, 0.0, 1.4, 0.0))
    )
    s = d.samples
    assert s is not None
    assert s.term_names == ("path_dist", "goal_dist", "occ_cost", "heading_diff")
    assert s.term_scales.tolist() == [0.6, 0.8, 0.01, 0.3]
    assert d.status is DecisionStatus.OK


@st.composite
def _scene(draw: st.DrawFn) -> tuple[Costmap, np.ndarray, tuple, tuple]:
    """A 2.5 m costmap with random inflated blobs, a random plan, pose and velocity."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    n = 50
    data = np.zeros((n, n), dtype=np.uint8)
    yy, xx = np.mgrid[0:n, 0:n]
    for _ in range(draw(st.integers(0, 4))):
        cx, cy = rng.uniform(0, n, 2)
        d = np.hypot(xx - cx, yy - cy) * 0.05 - rng.uniform(0.0, 0.15)
        inflated = np.where(d <= 0, 254, np.where(d <= 0.15, 253, 252 * np.exp(-10 * (d - 0.15))))
        data = np.maximum(data, np.where(d <= 0.4, inflated, 0).astype(np.uint8))
    if draw(st.booleans()):
        data[rng.integers(0, n, 20), rng.integers(0, n, 20)] = 255
    cm = Costmap(data, 0.05, -1.25, -1.25)
    f32 = lambda v: float(np.float32(v))  # noqa: E731 - the planner hands float32 to the search
    reach = draw(st.sampled_from([0.2, 0.9]))  # 0.9: near the edge, rollouts leave the map
    pose = (
        f32(rng.uniform(-reach, reach)),
        f32(rng.uniform(-reach, reach)),
        f32(rng.uniform(-3, 3)),
    )
    vel = (f32(rng.uniform(-0.1, 0.5)), f32(rng.uniform(-0.1, 0.1)), f32(rng.uniform(-1, 1)))
    k = int(rng.integers(2, 6))
    pts = np.cumsum(rng.uniform(-0.5, 0.5, (k, 2)), axis=0) + rng.uniform(-0.3, 0.3, 2)
    yaw = np.zeros(k)
    plan = np.column_stack([pts, yaw])
    return cm, plan, pose, vel


_params = st.fixed_dictionaries(
    {
        "holonomic_robot": st.booleans(),
        "dwa": st.booleans(),
        "meter_scoring": st.booleans(),
        "heading_scoring": st.booleans(),
        "simple_attractor": st.booleans(),
        "min_vel_x": st.sampled_from([0.0, 0.1]),
        "vx_samples": st.integers(1, 4),  # 1: the original's infinite step (planners.md)
        "vtheta_samples": st.integers(1, 5),
        "sim_time": st.sampled_from([0.6, 1.0]),
        "sim_granularity": st.sampled_from([0.05, 0.1]),
        "angular_sim_granularity": st.sampled_from([0.05, 0.1]),
        "xy_goal_tolerance": st.just(0.0),
        "prune_plan": st.booleans(),
    }
)
_flags = st.fixed_dictionaries(
    {name: st.booleans() for name in ("stuck_left", "stuck_right", "stuck_left_strafe",
                                      "stuck_right_strafe", "escaping", "rotating_left")}
)  # fmt: skip


@pytest.mark.parametrize("keep", [True, False], ids=["complete", "pruned"])
@pytest.mark.kernels
@settings(max_examples=100, deadline=None)
@given(scene=_scene(), over=_params, flags=_flags)
def test_search_matches_reference(scene: tuple, over: dict, flags: dict, keep: bool) -> None:
    """Complete: every total is the reference's. Pruned (no keep_rollouts): the same statuses
    and decision; a legal forward or holonomic sample may be left uncosted (NaN), and only if
    the reference costs it at least the chosen one's cost."""
    cm, plan, pose, vel = scene
    planner = _planner(keep=keep, **over)
    planner.set_state(flags)
    d = planner.plan(_input(cm, plan, pose, vel))
    local = transform_plan(plan, np.array(pose), cm)
    if over["prune_plan"]:
        local = prune_plan(local, np.array(pose))
    if local.shape[0] == 0:
        assert d.status is DecisionStatus.NO_PLAN
        return
    ref = tpref.ReferenceTP(planner._p, SQUARE.vertices, 0.05, tpref.Flags(**flags))
    plain_plan = [tuple(float(v) for v in row) for row in local]
    tried, best, cost = ref.find_best_path(
        cm, plain_plan, pose, vel, parse_y_vels(planner._p.y_vels)
    )
    s = d.samples
    assert s is not None
    assert len(s) == len(tried)
    for i, r in enumerate(tried):
        assert (s.vx[i], s.vy[i], s.omega[i]) == (r.vx, r.vy, r.w)
        assert s.group_names[s.group[i]] == r.group
        legal = s.status[i] in (SampleStatus.KEPT, SampleStatus.RULE, SampleStatus.OSCILLATION)
        assert legal == (r.cost >= 0)
        if r.cost == -2.0:
            assert s.status[i] == SampleStatus.NO_PATH
        if legal and not (np.isnan(s.total[i]) and not keep):
            assert s.total[i] == pytest.approx(r.cost, rel=1e-12, abs=1e-12)
        elif legal:
            assert r.group in ("forward", "holonomic")
            assert np.isnan(s.terms[i, 2])
            # pruned against the best so far: a later in-place sample may replace a best with
            # vy != 0 at a higher cost, so the chosen cost does not bound it
            blocks = ("forward", "holonomic")
            before = [t.cost for t in tried[:i] if t.cost >= 0 and t.group in blocks]
            assert before
            assert r.cost >= min(before)
    commanded = cost >= 0
    assert s.chosen == (best if commanded else -1)
    if commanded:
        assert d.cost == pytest.approx(cost, rel=1e-12)
        assert d.command[:2].tolist() == [tried[best].vx, tried[best].vy]
        assert d.command[2] == pytest.approx(tried[best].w, abs=1e-15)
        assert s.chosen_rollout is not None
        np.testing.assert_array_equal(s.chosen_rollout, np.reshape(tried[best].points, (-1, 3)))
    else:
        assert d.command.tolist() == [0.0, 0.0, 0.0]
    state = planner.get_state()
    for name, value in vars(ref.f).items():
        assert state[name] == value, name


@settings(max_examples=40, deadline=None)
@given(scene=_scene(), over=_params)
def test_forward_samples_in_window_and_chosen_never_lethal(scene: tuple, over: dict) -> None:
    cm, plan, pose, vel = scene
    planner = _planner(**over)
    d = planner.plan(_input(cm, plan, pose, vel))
    if d.samples is None:
        return
    s, p = d.samples, planner._p
    vx_lo, vx_hi, w_lo, w_hi = d.extras["window"]
    forward = s.group == 0
    kept = forward & (s.status == SampleStatus.KEPT)
    top = max(vx_lo, vx_hi) + 1e-12
    assert np.all(s.vx[kept] >= p.min_vel_x - 1e-12)
    assert np.all(s.vx[kept] <= top)
    assert np.all(s.vx[kept] <= max(p.max_vel_x, p.min_vel_x) + 1e-12)
    turning = kept & (s.omega != 0.0)
    assert np.all(s.omega[turning] >= min(w_lo, w_hi) - 1e-12)
    assert np.all(s.omega[turning] <= max(w_lo, w_hi) + 1e-12)
    assert np.all(s.vy[forward] == 0.0)
    if d.status is DecisionStatus.OK and d.mode != "escape":
        assert s.chosen_rollout is not None
        for x, y, th in s.chosen_rollout:
            assert (
                fpref.footprint_cost(
                    cm.data, cm.resolution, cm.origin_x, cm.origin_y, SQUARE.vertices, x, y, th
                )
                >= 0
            )


def test_step_counts_follow_the_original() -> None:
    # generateTrajectory: N = int(max(|v| T / g, |w| / g_theta) + 0.5); the angular term is not
    # multiplied by sim_time in the original (planners.md writes |w| T / g_theta).
    planner = _planner(keep=True, sim_time=1.7, vx_samples=3, vtheta_samples=3)
    d = planner.plan(_input(_costmap(), _line(0.0, 0.0, 1.4, 0.0)))
    s = d.samples
    assert s is not None
    assert s.rollouts is not None
    lengths = {(float(s.vx[i]), float(s.omega[i])): len(r) for i, r in enumerate(s.rollouts)}
    vmax = d.extras["window"][1]
    assert lengths[(vmax, 0.0)] == int(vmax * 1.7 / 0.025 + 0.5)
    assert lengths[(0.0, -1.0)] == 40  # |w| / 0.025 = 40, not 68
    assert lengths[(0.0, 0.0)] == 1  # the stand-still sample: one point
