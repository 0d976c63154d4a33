"""The eband planner: window, ticks, both controllers, state, and command limits."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.errors import PlannerError
from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig, load_planner
from dwatune.planners.eband import EBandPlanner, plan_window
from dwatune.planners.eband.band import Bubble
from dwatune.planners.eband.controller import differential_command
from dwatune.planners.eband.holonomic import bubble_speed_cap, holonomic_command
from dwatune.planners.eband.params import EBandParams
from dwatune.types import Costmap, Decision, DecisionStatus, PlannerInput
from tests.test_eband_band import R_FREE, door_costmap, free_costmap

RC = Footprint.build(robot_radius=0.3).circumscribed_radius


def params(**kw: Any) -> EBandParams:
    return dataclasses.replace(EBandParams(), **kw)


def make_planner(**kw: Any) -> EBandPlanner:
    return EBandPlanner(PlannerConfig(params(**kw), Footprint.build(robot_radius=0.3)))


def straight_plan(x0: float, x1: float, y: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    xs = np.linspace(x0, x1, round(abs(x1 - x0) / 0.05) + 1)
    return np.stack([xs, np.full_like(xs, y), np.full_like(xs, yaw)], axis=1)


def tick(planner: EBandPlanner, costmap: Costmap, pose: Any, plan: np.ndarray | None) -> Decision:
    inp = PlannerInput(costmap, np.asarray(pose, dtype=np.float64), np.zeros(3), plan)
    return planner.plan(inp)


def drive(pose: np.ndarray, cmd: np.ndarray, dt: float = 0.1) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    vx, vy, w = cmd
    return pose + np.array([(vx * c - vy * s) * dt, (vx * s + vy * c) * dt, w * dt])


# --- protocol and window -----------------------------------------------------------------


def test_registered_under_its_name() -> None:
    assert load_planner("eband") is EBandPlanner
    assert EBandPlanner.name == "eband"
    assert EBandPlanner.Params is EBandParams


def test_bad_parameters_are_user_errors() -> None:
    with pytest.raises(PlannerError, match="costmap_weight"):
        make_planner(costmap_weight=0.0)
    with pytest.raises(PlannerError, match="virtual_mass"):
        make_planner(differential_drive=False, virtual_mass=0.0)


def test_window_starts_at_the_previous_start_and_includes_the_first_frame_beyond() -> None:
    cm = Costmap(np.zeros((80, 80), np.uint8), 0.05, -2.0, -2.0)  # R = 79.5 * 0.05 / 2
    plan = np.stack([np.arange(10.0), np.zeros(10), np.zeros(10)], axis=1)
    frames, counts = plan_window(plan, np.array([0.0, 0.0, 0.0]), cm, (10, 10))
    assert frames[:, 0].tolist() == [0.0, 1.0, 2.0]
    assert counts == (10, 8)
    frames, counts = plan_window(plan, np.array([3.5, 0.0, 0.0]), cm, counts)
    assert frames[:, 0].tolist() == [2.0, 3.0, 4.0, 5.0, 6.0]
    assert counts == (8, 4)
    frames, counts = plan_window(plan, np.array([0.0, 0.0, 0.0]), cm, (5, 4))
    assert frames.shape[0] == 0  # never searches backwards
    assert counts == (0, 0)


# --- the differential controller ---------------------------------------------------------


def band_of(*bubbles: tuple[float, float, float, float]) -> list[Bubble]:
    return list(bubbles)


def test_turn_in_place_beyond_the_bubble_angle() -> None:
    p = params()
    robot = (0.0, 0.0, 0.0, R_FREE)
    goal = (5.0, 0.0, 0.0, R_FREE)
    # Threshold atan2(0.7 r1, d1) = atan2(0.35, 1.0) = 0.3367; bearing atan2(0.4, 1) = 0.3805.
    cmd = differential_command(band_of(robot, (1.0, 0.4, 0.0, 0.5), goal), p, False)
    assert (cmd.mode, cmd.v, cmd.w) == ("rotate", 0.0, 1.0)  # k_prop * 0.38 capped at 1
    cmd = differential_command(band_of(robot, (1.0, -0.4, 0.0, 0.5), goal), p, False)
    assert (cmd.mode, cmd.w) == ("rotate", -1.0)
    slow = params(k_prop=0.5, min_in_place_vel_th=0.4)
    cmd = differential_command(band_of(robot, (1.0, 0.4, 0.0, 0.5), goal), slow, False)
    assert cmd.w == 0.4  # 0.5 * 0.38 raised to min_in_place_vel_th
    # Just inside the threshold: drive.
    cmd = differential_command(band_of(robot, (1.0, 0.33, 0.0, 0.5), goal), p, False)
    assert cmd.mode == "band"
    assert cmd.w == 1.0


@pytest.mark.parametrize(
    ("r0", "expected"),
    [(0.2, 2 * 0.7 * 0.2 * 0.75), (R_FREE, 2 * 0.7 * R_FREE * 0.75), (1.0, 0.75), (0.05, 0.1)],
)
def test_speed_from_the_robot_bubble(r0: float, expected: float) -> None:
    band = band_of((0.0, 0.0, 0.0, r0), (0.3, 0.0, 0.0, 0.3), (5.0, 0.0, 0.0, R_FREE))
    cmd = differential_command(band, params(), False)
    assert cmd.mode == "band"
    assert cmd.v == pytest.approx(expected)
    assert cmd.w == 0.0


def test_speed_falls_with_the_bearing() -> None:
    band = band_of((0.0, 0.0, 0.2, 0.2), (1.0, 0.0, 0.0, R_FREE), (5.0, 0.0, 0.0, R_FREE))
    cmd = differential_command(band, params(), False)
    assert cmd.v == pytest.approx(2 * 0.7 * 0.2 * 0.75 * math.cos(-0.2))
    assert cmd.w == pytest.approx(-0.8)


@pytest.mark.parametrize(("max_vel", "cap"), [(0.75, 0.375), (0.25, 0.15)])
def test_slow_down_within_075_m_of_the_goal(max_vel: float, cap: float) -> None:
    p = params(max_vel_lin=max_vel, min_vel_lin=0.0)
    near = band_of((0.0, 0.0, 0.0, 0.2), (0.3, 0.0, 0.0, 0.2), (0.7, 0.0, 0.0, 0.2))
    far = band_of((0.0, 0.0, 0.0, 0.2), (0.3, 0.0, 0.0, 0.2), (0.8, 0.0, 0.0, 0.2))
    assert differential_command(near, p, False).v == pytest.approx(2 * 0.7 * 0.2 * cap)
    assert differential_command(far, p, False).v == pytest.approx(2 * 0.7 * 0.2 * max_vel)


def test_final_turn_then_goal_reached() -> None:
    p = params()
    robot = (0.0, 0.0, 0.0, R_FREE)
    cmd = differential_command(band_of(robot, (0.05, 0.03, 0.1, R_FREE)), p, False)
    assert (cmd.mode, cmd.v, cmd.final_turn) == ("final_turn", 0.0, True)
    assert cmd.w == pytest.approx(4.0 * float(np.float32(0.1)))  # float32 in the original
    cmd = differential_command(band_of(robot, (0.05, 0.0, -2.0, R_FREE)), p, False)
    assert cmd.w == -1.0
    cmd = differential_command(band_of(robot, (0.05, 0.03, 0.04, R_FREE)), p, True)
    assert (cmd.mode, cmd.goal_reached, cmd.final_turn, cmd.w) == ("goal_reached", True, False, 0)


def test_final_turn_hysteresis() -> None:
    robot = (0.0, 0.0, 0.0, R_FREE)
    between = band_of(robot, (0.08, 0.0, 0.5, R_FREE))  # 0.6 tol < 0.08 <= tol
    outside = band_of(robot, (0.12, 0.0, 0.5, R_FREE))
    assert differential_command(between, params(), False).mode != "final_turn"
    assert differential_command(between, params(), True).mode == "final_turn"
    assert differential_command(outside, params(), True).mode != "final_turn"
    sticky = params(disallow_hysteresis=True)
    assert differential_command(outside, sticky, True).mode == "final_turn"


# --- the holonomic controller ------------------------------------------------------------


def test_holonomic_moves_sideways_within_its_acceleration_limit() -> None:
    p = params(differential_drive=False, rotation_correction_threshold=10.0, min_vel_lin=0.0)
    band = band_of((0.0, 0.0, 0.0, R_FREE), (0.0, 1.0, 0.0, R_FREE), (0.0, 3.0, 0.0, R_FREE))
    out = holonomic_command(band, p, RC, (0.0, 0.0, 0.0))
    assert out.command == pytest.approx((0.0, 0.05, 0.0))  # 0.5 m/s^2 over 1/10 s
    out = holonomic_command(band, p, RC, out.velocity)
    assert out.command == pytest.approx((0.0, 0.1, 0.0))
    assert not out.goal_reached
    facing = [(b[0], b[1], math.pi / 2, b[3]) for b in band]
    turned = holonomic_command(facing, p, RC, out.velocity)
    assert turned.command == pytest.approx((0.15, 0.0, 0.0))  # the same motion, robot frame


@pytest.mark.parametrize("fix", [False, True])
def test_holonomic_rotational_acceleration_limit(fix: bool) -> None:
    p = params(
        differential_drive=False,
        min_vel_lin=0.0,
        max_vel_th=10.0,
        max_vel_lin=5.0,
        fix_rot_acc_limit=fix,
    )
    band = band_of((0.0, 0.0, 0.0, R_FREE), (0.0, 1.0, 0.0, R_FREE), (0.0, 3.0, 0.0, R_FREE))
    out = holonomic_command(band, p, RC, (0.0, 0.0, 0.0))
    # Deviation (0, 0.7 r0 (1 - (pi/2) / 10), pi/2); the acceleration keeps its direction and
    # is scaled to 0.5 m/s^2 in translation, so a_w = 0.5 (pi/2) / dev_y > 1.5.
    dev_y = 0.7 * R_FREE * (1.0 - (math.pi / 2) / 10.0)
    a_w = 0.5 * (math.pi / 2) / dev_y
    assert a_w > 1.5
    factor = 1.5 / a_w if fix else a_w / 1.5
    assert out.command == pytest.approx((0.0, 0.05 * factor, a_w * factor / 10.0))
    if not fix:
        assert out.command[1] > 0.05  # amplified beyond max_translational_acceleration


def test_holonomic_goal_reached_resets_its_velocity() -> None:
    p = params(differential_drive=False)
    band = band_of((0.0, 0.0, 0.0, R_FREE), (0.05, -0.02, 0.03, R_FREE))
    out = holonomic_command(band, p, RC, (0.3, 0.1, 0.2))
    assert out.goal_reached
    assert out.command == (0.0, 0.0, 0.0)
    assert out.velocity == (0.0, 0.0, 0.0)


def test_bubble_speed_cap() -> None:
    band = band_of((0.0, 0.0, 0.0, 0.5), (0.2, 0.0, 0.0, 0.02), (1.0, 0.0, 0.0, 0.5))
    assert bubble_speed_cap(band, 2, 0.5, RC) == 0.0
    assert bubble_speed_cap(band, 1, 0.5, RC) == pytest.approx(math.sqrt(2 * 0.02 * 0.5))
    # Bubble 1's centre lies inside bubble 0 and allows less: its cap plus sqrt(2 d a).
    expected = math.sqrt(2 * 0.02 * 0.5) + math.sqrt(2 * 0.2 * 0.5)
    assert bubble_speed_cap(band, 0, 0.5, RC) == pytest.approx(expected)


# --- whole ticks -------------------------------------------------------------------------


def test_no_plan() -> None:
    planner = make_planner()
    for plan in (None, np.zeros((0, 3))):
        d = tick(planner, free_costmap(), [0.0, 0.0, 0.0], plan)
        assert d.status == DecisionStatus.NO_PLAN
        assert d.command.tolist() == [0.0, 0.0, 0.0]


def test_decision_carries_the_bubbles_and_a_timing() -> None:
    d = tick(make_planner(), free_costmap(), [0.0, 0.0, 0.0], straight_plan(0.0, 4.0))
    assert d.status == DecisionStatus.OK
    bubbles = d.extras["bubbles"]
    assert bubbles.dtype == np.float64
    assert bubbles.shape[1] == 3
    assert bubbles[0].tolist() == [0.0, 0.0, R_FREE]
    assert bubbles[-1, :2].tolist() == [4.0, 0.0]
    assert d.timings["plan"] > 0.0
    assert math.isnan(d.cost)


def test_robot_in_an_obstacle_gives_no_valid_trajectory() -> None:
    cm = free_costmap()
    cm.data[100, 100] = 254
    d = tick(make_planner(), cm, [0.01, 0.01, 0.0], straight_plan(0.0, 2.0, y=0.5))
    assert d.status == DecisionStatus.NO_VALID_TRAJECTORY
    assert d.command.tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("differential", [True, False])
def test_through_a_door(differential: bool) -> None:
    plan = straight_plan(-1.6, 1.6)
    assert tick(make_planner(), door_costmap(4), [-1.6, 0.0, 0.0], plan).status == (
        DecisionStatus.NO_VALID_TRAJECTORY
    )
    planner = make_planner(differential_drive=differential)
    pose = np.array([-1.6, 0.0, 0.0])
    statuses = []
    for _ in range(250):
        d = tick(planner, door_costmap(12), pose, plan)
        statuses.append(d.status)
        if d.status != DecisionStatus.OK:
            break
        if differential:
            assert d.command[1] == 0.0
        pose = drive(pose, d.command)
    assert statuses[-1] == DecisionStatus.GOAL_REACHED
    assert pose[0] > 1.4
    # Done until a new plan.
    assert tick(planner, door_costmap(12), [0.0, 0.0, 0.0], plan).mode == "goal_reached"
    assert tick(planner, door_costmap(12), [0.0, 0.0, 0.0], plan[:-1]).status == (DecisionStatus.OK)


def test_new_frames_are_appended_as_they_enter_the_window() -> None:
    cm = Costmap(np.zeros((80, 80), np.uint8), 0.05, -2.0, -2.0)
    plan = straight_plan(0.0, 6.0)
    planner = make_planner()
    first = tick(planner, cm, [0.0, 0.0, 0.0], plan).extras["bubbles"]
    assert first[-1, 0] == pytest.approx(2.0)  # the first frame beyond R = 1.9875 m
    later = tick(planner, cm, [1.0, 0.0, 0.0], plan).extras["bubbles"]
    assert later[-1, 0] == pytest.approx(3.0)
    assert later[0, 0] == 1.0


def test_a_plan_id_keeps_the_band_while_the_plan_shifts_in_odom() -> None:
    # The same global plan moved into odom with a drifting map -> odom is not a new plan: the
    # band is updated, not set again; without ids, other contents are a new plan.
    cm = Costmap(np.zeros((80, 80), np.uint8), 0.05, -2.0, -2.0)
    moved, shifted = np.array([0.4, 0.0, 0.0]), straight_plan(0.0, 6.0, y=0.03)
    bubbles = {}
    for first_id, second_id in ((1, 1), (1, 2), (None, None)):
        planner = make_planner()
        planner.plan(
            PlannerInput(cm, np.zeros(3), np.zeros(3), straight_plan(0.0, 6.0), plan_id=first_id)
        )
        d = planner.plan(PlannerInput(cm, moved, np.zeros(3), shifted, plan_id=second_id))
        bubbles[second_id] = d.extras["bubbles"]
    np.testing.assert_array_equal(bubbles[2], bubbles[None])
    assert bubbles[1].shape != bubbles[2].shape or not np.array_equal(bubbles[1], bubbles[2])


@pytest.mark.parametrize("differential", [True, False])
def test_state_survives_json(differential: bool) -> None:
    plan = straight_plan(-1.6, 1.6, y=0.15)
    a = make_planner(differential_drive=differential)
    b = make_planner(differential_drive=differential)
    pose = np.array([-1.6, 0.1, 0.3])
    for _ in range(40):
        da = tick(a, door_costmap(12), pose, plan)
        state = json.loads(json.dumps(b.get_state()))
        b = make_planner(differential_drive=differential)
        b.set_state(state)
        db = tick(b, door_costmap(12), pose, plan)
        assert (da.status, da.mode) == (db.status, db.mode)
        assert da.command.tolist() == db.command.tolist()
        np.testing.assert_array_equal(da.extras["bubbles"], db.extras["bubbles"])
        pose = drive(pose, da.command)
    with pytest.raises(PlannerError, match="state"):
        b.set_state({"band": None})


def _scene(seed: int) -> Costmap:
    rng = np.random.default_rng(seed)
    data = np.zeros((60, 60), np.uint8)
    for _ in range(rng.integers(0, 6)):
        y, x = rng.integers(0, 60, 2)
        data[max(0, y - 4) : y + 4, max(0, x - 4) : x + 4] = rng.integers(1, 200)
    return Costmap(data, 0.05, -1.5, -1.5)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    goal=st.tuples(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(-3.1, 3.1)),
    yaw=st.floats(-3.1, 3.1),
    differential=st.booleans(),
    max_lin=st.floats(0.1, 1.5),
    lin_frac=st.floats(0.0, 1.0),
    max_th=st.floats(0.2, 3.0),
    th_frac=st.floats(0.0, 1.0),
    in_place_frac=st.floats(0.0, 1.0),
    k_prop=st.floats(0.5, 8.0),
)
def test_commands_respect_the_speed_limits(
    seed: int,
    goal: tuple[float, float, float],
    yaw: float,
    differential: bool,
    max_lin: float,
    lin_frac: float,
    max_th: float,
    th_frac: float,
    in_place_frac: float,
    k_prop: float,
) -> None:
    planner = make_planner(
        differential_drive=differential,
        max_vel_lin=max_lin,
        min_vel_lin=lin_frac * max_lin,
        max_vel_th=max_th,
        min_vel_th=th_frac * max_th,
        min_in_place_vel_th=in_place_frac * max_th,
        k_prop=k_prop,
    )
    n = max(2, round(math.hypot(goal[0], goal[1]) / 0.05) + 1)
    plan = np.stack(
        [np.linspace(0.0, goal[0], n), np.linspace(0.0, goal[1], n), np.full(n, goal[2])], axis=1
    )
    pose = np.array([0.0, 0.0, yaw])
    cm = _scene(seed)
    for _ in range(4):
        d = tick(planner, cm, pose, plan)
        vx, vy, w = d.command.tolist()
        assert math.hypot(vx, vy) <= max_lin * (1.0 + 1e-9)
        assert abs(w) <= max_th * (1.0 + 1e-9)
        if differential:
            assert vy == 0.0
        pose = drive(pose, d.command)
