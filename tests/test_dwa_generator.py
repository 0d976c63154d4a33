"""SimpleTrajectoryGenerator as DWAPlanner drives it: window, samples, filter, steps, rollouts."""

import math
from dataclasses import replace

import numpy as np
import pytest

from dwatune.errors import PlannerError
from dwatune.planners.dwa import generator as gen
from dwatune.planners.dwa.params import DWAParams
from dwatune.types import SampleStatus

H = 0.05
ORIGIN = gen.as_f32([0.0, 0.0, 0.0])
FAR_GOAL = gen.as_f32([3.0, 0.0, 0.0])


def _from_rest(params: DWAParams | None = None):
    params = params or DWAParams()
    lo, hi = gen.velocity_window(params, ORIGIN, gen.as_f32([0, 0, 0]), FAR_GOAL, H)
    return lo, hi, gen.sample_velocities(lo, hi, gen.sample_counts(params))


def test_worked_example_693_candidates_from_rest() -> None:
    lo, hi, s = _from_rest()
    assert lo.dtype == np.float32
    assert s.dtype == np.float32
    np.testing.assert_allclose(lo, [0.0, -0.1, -0.16], atol=1e-6)
    np.testing.assert_allclose(hi, [0.125, 0.1, 0.16], atol=1e-6)
    vx, vy, w = (np.unique(s[:, i]) for i in range(3))
    np.testing.assert_allclose(vx, [0.0, 0.0625, 0.125], atol=1e-7)
    assert len(vy) == 11
    assert 0.0 in vy
    assert len(w) == 21
    assert 0.0 in w
    assert s.shape == (3 * 11 * 21, 3) == (693, 3)
    # x outermost, theta innermost
    assert s[0].tolist() == pytest.approx([0.0, -0.1, -0.16], abs=1e-6)
    assert s[1, 2] > s[0, 2]
    assert s[21, 1] > s[0, 1]
    assert s[231, 0] > s[0, 0]


def test_worked_example_speed_filter_drops_slow_non_turning_samples() -> None:
    _, _, s = _from_rest()
    status = gen.speed_status(DWAParams(), s)
    slow = status == SampleStatus.TOO_SLOW
    assert not np.any(status == SampleStatus.TOO_FAST)
    # Every |w| <= 0.16 < 0.4, so only |v| decides. vx = 0: only vy = +-0.1 survive;
    # vx = 0.0625: only vy = +-0.1 too (hypot(0.0625, 0.0778) = 0.0998); vx = 0.125: all.
    for vx, kept_vy in ((0.0, 2), (0.0625, 2), (0.125, 11)):
        rows = np.isclose(s[:, 0], vx)
        assert rows.sum() == 231
        kept = s[rows & ~slow]
        assert len(np.unique(kept[:, 1])) == kept_vy
        assert len(kept) == kept_vy * 21
    assert np.all(np.isclose(np.abs(s[~slow & (s[:, 0] < 0.1), 1]), 0.1))
    assert slow.sum() == 378
    assert (~slow).sum() == 315


def test_worked_example_nine_steps_at_full_x_speed() -> None:
    s = gen.as_f32([[0.125, 0.0, 0.0], [0.125, 0.0, 0.16], [0.0, 0.0, 0.0]])
    steps = gen.step_counts(DWAParams(), s)
    assert steps.tolist() == [9, 9, 0]  # ceil(0.125 * 1.7 / 0.025) = ceil(8.5)


def test_window_use_dwa_is_one_sim_period() -> None:
    p = DWAParams()
    vel = gen.as_f32([0.3, 0.0, 0.5])
    lo, hi = gen.velocity_window(p, ORIGIN, vel, FAR_GOAL, H)
    np.testing.assert_allclose(lo, [0.175, -0.1, 0.34], atol=1e-6)
    np.testing.assert_allclose(hi, [0.425, 0.1, 0.66], atol=1e-6)


def test_window_without_dwa_spans_sim_time_and_does_not_overshoot_the_goal() -> None:
    p = replace(DWAParams(), use_dwa=False)
    vel = gen.as_f32([0.3, 0.0, 0.5])
    lo, hi = gen.velocity_window(p, ORIGIN, vel, FAR_GOAL, H)
    np.testing.assert_allclose(lo, [0.0, -0.1, -1.0], atol=1e-6)
    np.testing.assert_allclose(hi, [0.55, 0.1, 1.0], atol=1e-6)
    near = gen.as_f32([0.3, 0.0, 0.0])
    lo, hi = gen.velocity_window(p, ORIGIN, vel, near, H)
    assert hi[0] == pytest.approx(0.3 / 1.7, abs=1e-6)
    assert hi[1] == pytest.approx(0.1, abs=1e-7)  # min(0.1, 0.176)
    # a goal under the robot: max = max(min(max_vel, 0), min_vel)
    lo, hi = gen.velocity_window(p, ORIGIN, vel, ORIGIN, H)
    assert hi[0] == 0.0
    assert hi[1] == 0.0
    q = replace(p, min_vel_x=0.05)
    assert gen.velocity_window(q, ORIGIN, vel, ORIGIN, H)[1][0] == pytest.approx(0.05)


def test_window_may_be_inverted_when_faster_than_the_limits() -> None:
    lo, hi = gen.velocity_window(DWAParams(), ORIGIN, gen.as_f32([0.9, 0, 0]), FAR_GOAL, H)
    assert lo[0] > hi[0]  # max(0, 0.775) > min(0.55, 1.025)
    s = gen.sample_velocities(lo, hi, (3, 1, 1))
    assert s[0, 0] == pytest.approx(0.775)
    assert s[-1, 0] == pytest.approx(0.55)


def test_too_fast_and_zero_motion() -> None:
    p = replace(DWAParams(), min_vel_trans=0.0, min_vel_theta=0.0)
    s = gen.as_f32([[0.55, 0.1, 0.0], [0.0, 0.0, 0.0], [0.55, 0.0, 0.0]])
    assert gen.speed_status(p, s).tolist() == [SampleStatus.TOO_FAST, 0, 0]
    assert gen.step_counts(p, s)[1] == 0
    # a negative minimum switches its check off: nothing is too slow
    q = replace(DWAParams(), min_vel_trans=-1.0)
    assert gen.speed_status(q, gen.as_f32([[0.0, 0.0, 0.0]])).tolist() == [0]


def test_granularity_must_be_positive() -> None:
    with pytest.raises(PlannerError, match="sim_granularity"):
        gen.step_counts(replace(DWAParams(), sim_granularity=0.0), gen.as_f32([[0.1, 0, 0]]))


def test_rollout_with_dwa_keeps_the_sample_and_never_stores_the_end_pose() -> None:
    p = DWAParams()
    s = gen.as_f32([[0.125, 0.0, 0.0], [0.0, 0.1, 0.5]])
    steps = gen.step_counts(p, s)
    r = gen.rollouts(
        p, gen.as_f32([1.0, 2.0, 0.3]), gen.as_f32([0, 0, 0]), s, steps, np.ones(2, bool)
    )
    assert r.offsets.tolist() == [0, 9, 9 + int(steps[1])]
    a = r.of(0)
    assert a[0].tolist() == pytest.approx([1.0, 2.0, 0.3], abs=1e-7)
    dt = 1.7 / 9
    assert a[-1, 0] == pytest.approx(1.0 + 8 * 0.125 * dt * math.cos(0.3), abs=1e-5)
    assert np.all(a == a.astype(np.float32))  # float32 values
    np.testing.assert_array_equal(r.commands, s)
    np.testing.assert_array_equal(r.trig[:, 0], np.cos(r.poses[:, 2]))
    # the lateral term uses cos/sin(pi/2 + th)
    b = r.of(1)
    dt = 1.7 / steps[1]
    x1 = np.float32(
        1.0 + (0.0 * math.cos(0.3) + float(np.float32(0.1)) * math.cos(math.pi / 2 + 0.3)) * dt
    )
    assert b[1, 0] == float(x1)


def test_rollout_without_dwa_commands_the_first_step_and_moves_with_the_second() -> None:
    p = replace(DWAParams(), use_dwa=False)
    s = gen.as_f32([[0.5, 0.0, 0.0]])
    steps = gen.step_counts(p, s)
    assert steps[0] == 34
    r = gen.rollouts(p, ORIGIN, gen.as_f32([0, 0, 0]), s, steps, np.ones(1, bool))
    assert r.commands[0, 0] == pytest.approx(0.125)  # 2.5 m/s^2 over dt = 0.05 s
    a = r.of(0)
    assert a[1, 0] == pytest.approx(0.25 * 0.05, abs=1e-7)  # v2, not v1
    assert a[2, 0] - a[1, 0] == pytest.approx(0.375 * 0.05, abs=1e-6)
    assert a[-1, 0] - a[-2, 0] == pytest.approx(0.5 * 0.05, abs=1e-6)  # reached the sample


def test_quaternion_yaw_wraps_fast_rotation() -> None:
    assert gen.quaternion_yaw(0.5) == pytest.approx(0.5, abs=1e-15)
    assert gen.quaternion_yaw(4.0) == pytest.approx(4.0 - 2 * math.pi)


def test_zero_sim_time_gives_no_trajectory() -> None:
    p = replace(DWAParams(), sim_time=0.0, use_dwa=False)
    lo, hi = gen.velocity_window(p, ORIGIN, gen.as_f32([0.2, 0, 0]), FAR_GOAL, H)
    assert hi[0] == pytest.approx(0.2)  # no goal clamp; the window is [v, v]
    s = gen.sample_velocities(lo, hi, gen.sample_counts(p))
    assert np.all(gen.step_counts(p, s) == 0)
