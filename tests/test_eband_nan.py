"""eband's holonomic limitTwist at a zero translation: NaN in the original, 0 by default.

eband_trajectory_controller.cpp's limitTwist computes ``min_vel_lin / |v|``; at |v| = 0 that is
+inf and ``0 * inf`` NaN, which survives unless ``in_place_trans_vel`` zeroes the translation,
and the controller keeps it in its velocity for the next cycles. ``fix_zero_speed_nan`` (true by
default) keeps 0 instead.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest

from dwatune.footprint import Footprint
from dwatune.planners.eband.holonomic import holonomic_command
from dwatune.planners.eband.params import EBandParams
from dwatune.profiles import resolve_profile
from tests.test_eband_band import R_FREE

RC = Footprint.build(robot_radius=0.3).circumscribed_radius
# The robot on its goal position, a quarter turn from the goal's yaw: a pure rotation.
TURN = [(0.0, 0.0, 0.0, R_FREE), (0.0, 0.0, math.pi / 2, R_FREE)]


def params(**kw: Any) -> EBandParams:
    return dataclasses.replace(EBandParams(), differential_drive=False, **kw)


def test_the_fix_keeps_a_zero_translation_zero() -> None:
    p = params()
    assert p.fix_zero_speed_nan  # the default
    out = holonomic_command(TURN, p, RC, (0.0, 0.0, 0.0))
    assert not out.goal_reached
    assert out.command[:2] == (0.0, 0.0)
    assert out.command[2] > 0.0
    again = holonomic_command(TURN, p, RC, out.velocity)
    assert all(math.isfinite(v) for v in again.command)


def test_the_original_commands_nan_and_keeps_it() -> None:
    p = params(fix_zero_speed_nan=False)
    out = holonomic_command(TURN, p, RC, (0.0, 0.0, 0.0))
    assert not out.goal_reached
    assert math.isnan(out.command[0])
    assert math.isnan(out.command[1])
    fixed = holonomic_command(TURN, params(), RC, (0.0, 0.0, 0.0))
    assert out.command[2] == fixed.command[2]  # the rotation is computed as before
    again = holonomic_command(TURN, p, RC, out.velocity)
    assert math.isnan(again.command[0])  # through the kept velocity
    assert math.isnan(again.command[1])
    assert again.command[2] == pytest.approx(fixed.command[2])  # NaN compares false: unscaled


@pytest.mark.parametrize(("min_vel_lin", "in_place_trans_vel"), [(0.0, 0.0), (0.1, 0.05)])
def test_the_original_has_no_nan_without_a_minimum_or_with_an_in_place_band(
    min_vel_lin: float, in_place_trans_vel: float
) -> None:
    # min_vel_lin 0: 0 / 0 is NaN, which is not > 1; in_place_trans_vel > 0: zeroed after.
    p = params(
        fix_zero_speed_nan=False, min_vel_lin=min_vel_lin, in_place_trans_vel=in_place_trans_vel
    )
    out = holonomic_command(TURN, p, RC, (0.0, 0.0, 0.0))
    assert out.command[:2] == (0.0, 0.0)


def test_profile_show_says_what_the_original_does() -> None:
    entry = resolve_profile(EBandParams).entry("EBandPlannerROS.fix_zero_speed_nan")
    assert entry.value is True
    assert "NaN" in entry.note
