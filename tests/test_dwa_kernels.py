"""The DWA kernels against the plain-Python reference (tests/reference/dwa.py).

Random small costmaps, states and parameters: the planner (array scoring, shortcut footprint
checks) must give the reference's sequential decision, every sample's status and complete
cost, and the same rollouts. Small inputs, so that NUMBA_DISABLE_JIT=1 stays fast.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.dwa import DWAParams, DWAPlanner
from dwatune.planners.dwa import generator as gen
from dwatune.planners.dwa.critics import obstacle_costs
from dwatune.planners.dwa.generator import quaternion_yaw
from dwatune.planners.shared.plan import plan_key
from dwatune.types import Costmap, DecisionStatus, PlannerInput, SampleStatus
from tests.reference import dwa as ref

pytestmark = pytest.mark.kernels

SIZE, RES, ORIGIN = 30, 0.1, -1.5
FOOTPRINT = Footprint.build([[-0.25, -0.2], [-0.25, 0.2], [0.25, 0.2], [0.25, -0.2]])
FILTERED = {
    "too_slow": SampleStatus.TOO_SLOW,
    "too_fast": SampleStatus.TOO_FAST,
    "no_motion": SampleStatus.NO_MOTION,
}
CODES = {-2.0: 6, -3.0: 6, -4.0: 5, -5.0: 7, -6.0: 4, -7.0: 4}
FLAGS = ("forward_pos_only", "forward_neg_only", "strafe_pos_only", "rot_pos_only", "rot_neg_only")


@st.composite
def cases(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    data = np.zeros((SIZE, SIZE), dtype=np.uint8)
    for _ in range(draw(st.integers(0, 12))):
        x, y = rng.integers(0, SIZE, 2)
        r = rng.integers(0, 3)
        data[max(0, y - r) : y + r + 1, max(0, x - r) : x + r + 1] = rng.choice(
            [100, 200, 253, 254, 255]
        )
    data[rng.integers(0, SIZE, 20), rng.integers(0, SIZE, 20)] = rng.integers(0, 253, 20)
    pose = (draw(st.floats(-1.4, 1.4)), draw(st.floats(-1.4, 1.4)), draw(st.floats(-3.2, 3.2)))
    heading = draw(st.floats(-math.pi, math.pi))
    length = draw(st.floats(0.3, 1.1))
    t = np.arange(0.0, length, 0.1)
    plan = np.stack(
        [pose[0] + t * math.cos(heading), pose[1] + t * math.sin(heading), np.zeros_like(t)], 1
    )
    params = replace(
        DWAParams(),
        vx_samples=draw(st.integers(1, 3)),
        vy_samples=draw(st.integers(1, 3)),
        vth_samples=draw(st.integers(2, 5)),
        use_dwa=draw(st.booleans()),
        sim_time=draw(st.sampled_from([0.6, 1.0])),
        sim_granularity=0.1,
        angular_sim_granularity=0.3,
        min_vel_x=draw(st.sampled_from([0.0, -0.1])),
        twirling_scale=draw(st.sampled_from([0.0, 0.5])),
        occdist_scale=draw(st.sampled_from([0.01, 0.0])),
        forward_point_distance=draw(st.sampled_from([0.325, 0.0])),
        sum_scores=draw(st.booleans()),
    )
    vel = (draw(st.floats(-0.1, 0.55)), draw(st.floats(-0.1, 0.1)), draw(st.floats(-1.0, 1.0)))
    flags = {f: draw(st.booleans()) for f in FLAGS} if draw(st.booleans()) else {}
    return data, pose, plan, params, vel, flags


def _run(data, pose, plan, params, vel, flags):
    cm = Costmap(data, RES, ORIGIN, ORIGIN)
    planner = DWAPlanner(PlannerConfig(params, FOOTPRINT, 20.0), keep_rollouts=True)
    inp = PlannerInput(cm, np.array(pose), np.array(vel), plan)
    state = planner.get_state()
    state["oscillation"]["flags"].update(flags)
    state["plan_key"] = plan_key(inp)  # not a new plan: the flags stay
    planner.set_state(state)
    return cm, planner.plan(inp)


def _compare(case):
    data, pose, plan, params, vel, flags = case
    _cm, d = _run(data, pose, plan, params, vel, flags)
    assert d.mode == "sampling"
    rcm = ref.Costmap(data, RES, ORIGIN, ORIGIN)
    odom = (vel[0], vel[1], quaternion_yaw(vel[2]))
    args = (rcm, FOOTPRINT.vertices, params, pose, odom, plan, 0.05, flags)
    full = ref.find_best_path(*args, early_stop=False)
    seq = ref.find_best_path(*args, early_stop=True)
    s = d.samples
    assert s is not None
    assert s.rollouts is not None
    assert list(zip(s.vx, s.vy, s.omega, strict=True)) == full.samples
    for i, outcome in enumerate(full.outcome):
        if isinstance(outcome, str):
            assert s.status[i] == FILTERED[outcome]
            assert np.isnan(s.total[i])
        elif outcome < 0:
            assert s.status[i] == CODES[outcome]
            assert s.total[i] == outcome
        else:
            assert s.status[i] == SampleStatus.KEPT
            assert s.total[i] == pytest.approx(outcome, rel=1e-12, abs=0.0)
    # the decision is the sequential one (early stop, strict <, first of equal costs)
    assert s.chosen == seq.best == full.best
    if seq.best < 0:
        assert d.status == DecisionStatus.NO_VALID_TRAJECTORY
        return s
    assert d.cost == seq.cost
    expect = (seq.command[0], seq.command[1], quaternion_yaw(seq.command[2]))
    assert d.command.tolist() == pytest.approx(expect, abs=1e-12)
    return s


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases())
def test_planner_matches_the_sequential_reference(case) -> None:
    _compare(case)


def test_off_the_map_and_no_path_match_the_reference() -> None:
    data = np.zeros((SIZE, SIZE), dtype=np.uint8)
    data[:, 20] = 254  # a wall at x = 0.5 .. 0.6, crossed by the plan
    t = np.arange(0.0, 1.1, 0.1)
    plan = np.stack([0.3 + t, np.zeros_like(t), np.zeros_like(t)], 1)
    params = replace(DWAParams(), occdist_scale=0.0, vx_samples=3, vy_samples=2, vth_samples=3)
    near_wall = _compare((data, (0.3, 0.0, 0.0), plan, params, (0.5, 0.0, 0.0), {}))
    assert near_wall.count(SampleStatus.NO_PATH) > 0
    edge = np.zeros((SIZE, SIZE), dtype=np.uint8)
    at_edge = _compare((edge, (1.2, 0.0, 0.0), plan, params, (0.5, 0.0, 0.0), {}))
    assert at_edge.count(SampleStatus.OFF_MAP) > 0


@settings(max_examples=25, deadline=None)
@given(cases())
def test_rollouts_match_the_reference_bit_for_bit(case) -> None:
    data, pose, plan, params, vel, flags = case
    _, d = _run(data, pose, plan, params, vel, flags)
    s = d.samples
    assert s is not None
    assert s.rollouts is not None
    pos = [ref.f32(v) for v in pose]
    odom = [ref.f32(v) for v in (vel[0], vel[1], quaternion_yaw(vel[2]))]
    for i, sample in enumerate(zip(s.vx, s.vy, s.omega, strict=True)):
        _why, traj = ref.generate(params, pos, odom, sample)
        if traj is None:
            assert len(s.rollouts[i]) == 0
            continue
        poses, _ = traj
        got = s.rollouts[i]
        if s.status[i] == SampleStatus.OSCILLATION or len(got):
            assert got.tolist() == [list(p) for p in poses]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_obstacle_costs_match_the_reference(seed, sum_scores) -> None:
    rng = np.random.default_rng(seed)
    data = rng.integers(0, 253, (SIZE, SIZE)).astype(np.uint8)
    data[rng.integers(0, SIZE, 25), rng.integers(0, SIZE, 25)] = rng.choice([254, 255], 25)
    cm = Costmap(data, RES, ORIGIN, ORIGIN)
    # 12 trajectories of 6 poses around a common start: many placements repeat
    trajs = []
    for _ in range(12):
        x, y, th = rng.uniform(-1.6, 1.6), rng.uniform(-1.6, 1.6), rng.uniform(-3.2, 3.2)
        steps = rng.normal(0.0, 0.02, (6, 3)).cumsum(axis=0)
        trajs.append([(x + a, y + b, th + c) for a, b, c in steps])
    poses = np.array([p for t in trajs for p in t])
    offsets = np.arange(0, 6 * 13, 6, dtype=np.int64)
    trig = np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], axis=1)
    commands = rng.uniform(-0.6, 0.6, (12, 3)).astype(np.float32)
    rolled = gen.Rollouts(poses, trig, offsets, commands)
    p = replace(DWAParams(), sum_scores=sum_scores)
    alive = rng.random(12) < 0.9
    got = obstacle_costs(cm, FOOTPRINT, rolled, alive, 0.25, 0.55, 0.2, sum_scores)
    rcm = ref.Costmap(data, RES, ORIGIN, ORIGIN)
    for i, traj in enumerate(trajs):
        if not alive[i]:
            assert np.isnan(got[i])
            continue
        cmd = [float(v) for v in commands[i]]
        assert got[i] == ref.obstacle(rcm, p, FOOTPRINT.vertices, traj, cmd)
