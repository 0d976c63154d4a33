"""The simulated base and the profile's ``dwatune:`` block."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dwatune.errors import ProfileError
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.profiles import resolve_profile
from dwatune.simulate.config import sim_config
from dwatune.simulate.robot import Base, BaseSpec

ROOT = Path(__file__).resolve().parents[1]


def run(base: Base, cmd: list[float], seconds: float) -> None:
    base.command(cmd)
    for _ in range(round(seconds / base.spec.step_s)):
        base.step()


def test_acceleration_limits_and_integration() -> None:
    base = Base(
        BaseSpec("holonomic", (1.0, 0.5, 2.0), 0.005), [1.0, 2.0, 0.0], np.random.default_rng(0)
    )
    run(base, [0.5, 0.5, 1.0], 0.2)
    np.testing.assert_allclose(base.velocity, [0.2, 0.1, 0.4], atol=1e-12)
    run(base, [0.5, 0.5, 1.0], 1.0)
    np.testing.assert_allclose(base.velocity, [0.5, 0.5, 1.0])
    # Exact odometry: map -> odom stays the start pose.
    np.testing.assert_allclose(base.map_to_odom, [1.0, 2.0, 0.0], atol=1e-12)
    assert math.hypot(base.pose[0] - 1.0, base.pose[1] - 2.0) > 0.5
    np.testing.assert_allclose(base.pose, base.odom + np.array([1.0, 2.0, 0.0]), atol=1e-12)


def test_differential_base_drops_lateral_commands() -> None:
    base = Base(
        BaseSpec("differential", (10.0, 10.0, 10.0)),
        [0.0, 0.0, math.pi / 2],
        np.random.default_rng(0),
    )
    run(base, [0.4, 0.3, 0.0], 1.0)
    assert base.velocity[1] == 0.0
    np.testing.assert_allclose(base.pose[:2], [0.0, 0.4 - 0.4**2 / 20.0], atol=2e-3)


def test_command_delay_and_first_order_response() -> None:
    rng = np.random.default_rng(0)
    delayed = Base(BaseSpec(acceleration=(100.0, 100.0, 100.0), command_delay=0.1), [0, 0, 0], rng)
    run(delayed, [1.0, 0.0, 0.0], 0.095)
    assert delayed.velocity[0] == 0.0
    run(delayed, [1.0, 0.0, 0.0], 0.01)
    assert delayed.velocity[0] > 0.0
    lag = Base(BaseSpec(acceleration=(100.0, 100.0, 100.0), time_constant=0.2), [0, 0, 0], rng)
    run(lag, [1.0, 0.0, 0.0], 0.2)
    assert lag.velocity[0] == pytest.approx(1.0 - math.exp(-1.0), abs=0.01)


def test_odometry_noise_is_seeded_and_drifts() -> None:
    def drive(seed: int) -> np.ndarray:
        base = Base(BaseSpec(odometry_noise=0.1), [0, 0, 0], np.random.default_rng(seed))
        run(base, [0.5, 0.0, 0.2], 2.0)
        return base.map_to_odom

    a, b = drive(3), drive(3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, drive(4))
    assert np.abs(a).max() > 1e-4  # map -> odom moves once odometry is wrong


def test_dwatune_block(tmp_path: Path) -> None:
    f = tmp_path / "sim.yaml"
    f.write_text(
        "oscillation_timeout: 10.0\nrecovery_behavior_enabled: false\n"
        "dwatune:\n  kinematics: holonomic\n  acceleration: [1, 2, 3]\n"
        "  laser: {pose: [0.2, 0, 3.14], beams: 11, fov_deg: 180, rate: 5}\n"
        "  realism: {odometry_noise: 0.01, scan_noise: 0.02, seed: 7}\n"
    )
    cfg = sim_config([f], TrajectoryParams())
    assert cfg.base.kinematics == "holonomic"
    assert cfg.base.acceleration == (1.0, 2.0, 3.0)
    assert cfg.base.odometry_noise == 0.01
    assert cfg.laser.pose == (0.2, 0.0, 3.14)
    assert cfg.laser.angle_min == pytest.approx(-math.pi / 2)
    assert cfg.laser.angle_increment == pytest.approx(math.pi / 10)
    assert cfg.laser.scan_noise == 0.02
    assert cfg.seed == 7
    assert cfg.supervisor.oscillation_timeout == 10.0
    assert not cfg.supervisor.recovery_behavior_enabled
    # Without the block: the planner decides the kinematics and the limits.
    plain = sim_config([], DWAParams(max_vel_y=0.5, acc_lim_x=1.5))
    assert plain.base.kinematics == "holonomic"
    assert plain.base.acceleration[0] == 1.5
    assert sim_config([], TrajectoryParams(holonomic_robot=False)).base.kinematics == "differential"
    assert sim_config([], DWAParams(max_vel_y=0.0, min_vel_y=0.0)).base.kinematics == "differential"


@pytest.mark.parametrize(
    ("block", "match"),
    [
        ("kinematic: holonomic", "did you mean 'kinematics'"),
        ("kinematics: tracked", "holonomic or differential"),
        ("laser: {beams: 0}", "whole number >= 1"),
        ("laser: {range_min: 5, range_max: 2}", "must exceed range_min"),
        ("realism: {delay: 1}", "not a dwatune simulation key"),
        ("acceleration: [1, 2]", r"expected \[x, y, yaw\]"),
    ],
)
def test_bad_dwatune_block(tmp_path: Path, block: str, match: str) -> None:
    f = tmp_path / "sim.yaml"
    f.write_text(f"dwatune:\n  {block}\n")
    with pytest.raises(ProfileError, match=match):
        sim_config([f], TrajectoryParams())


def test_shipped_sim_profiles_are_read_without_warnings() -> None:
    for name in ("ridgeback.yaml", "jackal.yaml"):
        path = ROOT / "profiles" / "sim" / name
        prof = resolve_profile(DWAParams, [ROOT / "profiles" / "ridgeback_dwa.yaml", path])
        assert not [w for w in prof.warnings if "dwatune" in w]
    jackal = sim_config([ROOT / "profiles" / "sim" / "jackal.yaml"], TrajectoryParams())
    assert (jackal.base.kinematics, jackal.laser.beams, jackal.laser.range_max) == (
        "differential",
        720,
        30.0,
    )
    assert jackal.laser.fov_deg == 270.0
    ridgeback = sim_config([ROOT / "profiles" / "sim" / "ridgeback.yaml"], DWAParams())
    assert ridgeback.base.kinematics == "holonomic"
    assert ridgeback.laser.pose == (0.3, 0.0, 0.0)
