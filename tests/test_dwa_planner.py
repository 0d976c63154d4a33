"""The DWAPlanner cycle: goal approach, latch, new plans, pruning, state, use_dwa off."""

import json
from dataclasses import replace

import numpy as np
import pytest

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig, load_planner
from dwatune.planners.dwa import DWAParams, DWAPlanner
from dwatune.types import Costmap, DecisionStatus, PlannerInput, SampleStatus

SQUARE = Footprint.build([[-0.2, -0.2], [-0.2, 0.2], [0.2, 0.2], [0.2, -0.2]], padding=0.0)


def _costmap() -> Costmap:
    return Costmap(np.zeros((100, 100), dtype=np.uint8), 0.05, -2.5, -2.5)


def _plan(x_end: float, yaw: float = 0.0, start: float = 0.0) -> np.ndarray:
    xs = np.arange(start, x_end + 1e-9, 0.05)
    return np.stack([xs, np.zeros_like(xs), np.full_like(xs, yaw)], axis=1)


def _planner(**overrides) -> DWAPlanner:
    return DWAPlanner(PlannerConfig(replace(DWAParams(), **overrides), SQUARE, 20.0))


def _tick(planner, plan, pose=(0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0), costmap=None):
    cm = costmap if costmap is not None else _costmap()
    return planner.plan(PlannerInput(cm, np.array(pose, float), np.array(vel, float), plan))


def test_registered_under_its_name() -> None:
    assert load_planner("dwa") is DWAPlanner
    assert DWAPlanner.name == "dwa"
    assert DWAPlanner.Params is DWAParams


def test_sampling_far_from_the_goal() -> None:
    d = _tick(_planner(), _plan(2.0))
    assert d.status == DecisionStatus.OK
    assert d.mode == "sampling"
    assert d.command[0] > 0.0
    s = d.samples
    assert s is not None
    assert len(s) == 693
    assert s.term_names == (
        "oscillation",
        "obstacle",
        "goal_front",
        "alignment",
        "path",
        "goal",
        "twirling",
    )
    np.testing.assert_allclose(s.term_scales, [1.0, 0.01, 0.04, 0.03, 0.03, 0.04, 0.0])
    assert s.chosen_rollout is not None
    assert s.rollouts is None
    assert d.cost == s.total[s.chosen]
    assert s.count(SampleStatus.TOO_SLOW) == 378


def test_goal_reached_needs_position_yaw_and_stopped() -> None:
    d = _tick(_planner(), _plan(0.05))
    assert d.status == DecisionStatus.GOAL_REACHED
    assert d.mode == "goal_reached"
    assert d.command.tolist() == [0.0, 0.0, 0.0]
    moving = _tick(_planner(), _plan(0.05), vel=(0.3, 0.0, 0.0))
    assert moving.status == DecisionStatus.OK
    assert moving.mode == "stop"


def test_stop_slows_down_at_the_acceleration_limit() -> None:
    d = _tick(_planner(), _plan(0.05, yaw=1.0), vel=(0.3, 0.0, -0.5))
    assert d.mode == "stop"
    assert d.status == DecisionStatus.OK
    assert d.command.tolist() == pytest.approx([0.3 - 2.5 * 0.05, 0.0, -0.5 + 3.2 * 0.05], abs=1e-6)


def test_rotate_to_goal_once_stopped_and_keeps_rotating() -> None:
    planner = _planner()
    d = _tick(planner, _plan(0.05, yaw=1.0))
    # |d| = 1 -> accel band [0, 0.16] -> min_vel_theta 0.4 wins
    assert d.mode == "rotate_to_goal"
    assert d.command.tolist() == pytest.approx([0.0, 0.0, 0.4])
    again = _tick(planner, _plan(0.05, yaw=1.0), vel=(0.2, 0.0, 0.4))
    assert again.mode == "rotate_to_goal"  # rotating: no stop phase although moving
    assert again.command[2] == pytest.approx(min(1.0, 0.4 + 0.16))
    right = _tick(_planner(), _plan(0.05, yaw=-0.3))
    assert right.command[2] == pytest.approx(-0.4)


def test_yaw_reached_while_moving_commands_zero() -> None:
    d = _tick(_planner(), _plan(0.05), vel=(0.05, 0.0, 0.2))
    assert d.status == DecisionStatus.OK
    assert d.mode == "stop"
    assert d.command.tolist() == [0.0, 0.0, 0.0]


def test_stop_command_in_collision_commands_zero_but_a_too_slow_one_passes() -> None:
    cm = _costmap()
    cm.data[50, 54] = 254  # on the square's right edge, robot at the origin
    d = _tick(_planner(), _plan(0.05, yaw=1.0), vel=(0.4, 0.0, 0.0), costmap=cm)
    assert d.mode == "stop"
    assert d.status == DecisionStatus.NO_VALID_TRAJECTORY
    assert d.command.tolist() == [0.0, 0.0, 0.0]
    assert d.samples is not None
    assert d.samples.status.tolist() == [SampleStatus.COLLISION]
    # 0.15 -> 0.025 m/s: the generator refuses it, the empty trajectory scores 0
    slow = _tick(_planner(), _plan(0.05, yaw=1.0), vel=(0.15, 0.0, 0.0), costmap=cm)
    assert slow.status == DecisionStatus.OK
    assert slow.command.tolist() == pytest.approx([0.025, 0.0, 0.0])
    assert slow.cost == 0.0


def test_stop_rotate_checks_reuse_the_last_sampling_grids() -> None:
    # A fresh planner's map grids hold DBL_MAX: the check passes at a huge cost.
    fresh = _tick(_planner(), _plan(0.05, yaw=1.0))
    assert fresh.cost > 1e300
    planner = _planner()
    _tick(planner, _plan(1.0, yaw=1.0))  # samples: prepares the grids
    near = _tick(planner, _plan(1.0, yaw=1.0), pose=(0.98, 0.0, 0.0))
    assert near.mode == "rotate_to_goal"
    assert near.cost < 10.0


def test_latch_keeps_stop_rotate_after_drifting_off_the_goal() -> None:
    plan = _plan(0.05, yaw=1.0)
    latched = _planner(latch_xy_goal_tolerance=True)
    assert _tick(latched, plan).mode == "rotate_to_goal"
    assert _tick(latched, plan, pose=(0.3, 0.0, 0.0)).mode == "rotate_to_goal"
    plain = _planner()
    assert _tick(plain, plan).mode == "rotate_to_goal"
    assert _tick(plain, plan, pose=(0.3, 0.0, 0.0)).mode == "sampling"
    # a new plan clears the latch
    assert _tick(latched, _plan(0.1, yaw=1.0), pose=(0.3, 0.0, 0.0)).mode == "sampling"


def test_new_plan_clears_the_oscillation_flags() -> None:
    planner = _planner()
    planner.critic("oscillation").flags["forward_pos_only"] = True
    _tick(planner, _plan(2.0))
    assert planner.get_state()["oscillation"]["flags"]["forward_pos_only"] is False


def test_one_plan_id_is_one_plan_whatever_its_odom_coordinates() -> None:
    # A moving map -> odom shifts the same global plan in odom from tick to tick: move_base
    # calls setPlan only for a new plan, so only a new plan_id clears the flags.
    planner, cm = _planner(), _costmap()
    first = PlannerInput(cm, np.zeros(3), np.zeros(3), _plan(2.0), plan_id=7)
    planner.plan(first)
    planner.critic("oscillation").flags["forward_pos_only"] = True
    shifted = _plan(2.0) + np.array([0.0, 0.02, 0.0])
    planner.plan(PlannerInput(cm, np.zeros(3), np.zeros(3), shifted, plan_id=7))
    assert planner.get_state()["oscillation"]["flags"]["forward_pos_only"] is True
    planner.plan(PlannerInput(cm, np.zeros(3), np.zeros(3), shifted, plan_id=8))
    assert planner.get_state()["oscillation"]["flags"]["forward_pos_only"] is False


def test_pruning_applies_to_later_ticks_of_the_same_plan() -> None:
    plan = _plan(2.0, start=-1.5)
    planner = _planner(prune_plan=True)
    cm = _costmap()
    planner.plan(PlannerInput(cm, np.zeros(3), np.zeros(3), plan, plan_id=1))
    erased = planner.get_state()["pruned"]
    planner.plan(PlannerInput(cm, np.array([0.5, 0.0, 0.0]), np.zeros(3), plan, plan_id=1))
    # the second tick prunes the stored plan further, from where the first left it
    assert planner.get_state()["pruned"] == int(np.argmax(plan[:, 0] > -0.5))
    assert planner.get_state()["pruned"] > erased


def test_prune_plan_trims_the_stored_plan() -> None:
    plan = _plan(2.0, start=-1.5)
    planner = _planner(prune_plan=True)
    d = _tick(planner, plan)
    assert d.mode == "sampling"
    pruned = planner.get_state()["pruned"]
    assert pruned > 0
    assert plan[pruned, 0] > -1.0 >= plan[pruned - 1, 0]
    unpruned = _planner()
    _tick(unpruned, plan)
    assert unpruned.get_state()["pruned"] == 0


def test_no_plan_and_a_plan_outside_the_window() -> None:
    assert _tick(_planner(), None).status == DecisionStatus.NO_PLAN
    far = _plan(12.0, start=10.0)
    assert _tick(_planner(), far).status == DecisionStatus.NO_PLAN


def test_state_round_trips_through_json() -> None:
    plan = _plan(0.05, yaw=1.0)
    planner = _planner(latch_xy_goal_tolerance=True)
    _tick(planner, plan)
    planner.critic("oscillation").flags["rot_neg_only"] = True
    state = json.loads(json.dumps(planner.get_state()))
    other = _planner(latch_xy_goal_tolerance=True)
    other.set_state(state)
    assert other.get_state() == planner.get_state()
    assert _tick(other, plan, pose=(0.3, 0.0, 0.0)).mode == "rotate_to_goal"  # latched


def test_without_dwa_the_command_is_the_first_step_velocity() -> None:
    d = _tick(_planner(use_dwa=False), _plan(2.0), vel=(0.2, 0.0, 0.0))
    s = d.samples
    assert d.status == DecisionStatus.OK
    assert s is not None
    sample = s.vx[s.chosen]
    assert sample > d.command[0] > 0.2  # ramped toward the sample by one step
    assert len(s) == 3 * 11 * 21


def test_keep_rollouts_returns_every_trajectory() -> None:
    planner = DWAPlanner(PlannerConfig(DWAParams(), SQUARE), keep_rollouts=True)
    d = _tick(planner, _plan(2.0))
    s = d.samples
    assert s is not None
    assert s.rollouts is not None
    assert len(s.rollouts) == len(s)
    kept = s.status == SampleStatus.KEPT
    assert all(len(r) > 0 for r, k in zip(s.rollouts, kept, strict=True) if k)
    assert all(len(r) == 0 for r, k in zip(s.rollouts, kept, strict=True) if not k)
    np.testing.assert_array_equal(s.rollouts[s.chosen], s.chosen_rollout)
