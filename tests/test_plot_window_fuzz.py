"""plot-window never ends in a traceback: random profiles and velocities for every planner.

Each example runs the CLI on one made-up tick (an empty costmap, or a map image with a wall)
with ``--set`` overrides drawn at random (zero acceleration limits, reversed and one-sided
velocity limits, few samples) and checks it either writes the figure or refuses in one line
with exit code 2.
"""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

ROBOTS = ("ridgeback", "turtlebot3_burger")
ACC = st.sampled_from([0.0, 0.0, 0.05, 0.5, 2.5]) | st.floats(0.0, 5.0)
VEL = st.floats(-1.5, 1.5, allow_nan=False).map(lambda v: round(v, 3))
POS = st.floats(0.0, 1.5).map(lambda v: round(v, 3))
SMALL = st.integers(1, 4)

#: per planner: its namespace and the overrides drawn for it (few samples, short rollouts)
KEYS = {
    "dwa": ("DWAPlannerROS", {
        "acc_lim_x": ACC, "acc_lim_y": ACC, "acc_lim_theta": ACC,
        "max_vel_x": VEL, "min_vel_x": VEL, "max_vel_y": VEL, "min_vel_y": VEL,
        "max_vel_trans": POS, "min_vel_trans": POS, "max_vel_theta": POS, "min_vel_theta": POS,
        "use_dwa": st.booleans(), "vx_samples": SMALL, "vy_samples": SMALL, "vth_samples": SMALL,
    }),
    "trajectory": ("TrajectoryPlannerROS", {
        "acc_lim_x": ACC, "acc_lim_y": ACC, "acc_lim_theta": ACC,
        "max_vel_x": POS, "min_vel_x": POS, "max_vel_theta": POS,
        "min_vel_theta": POS.map(lambda v: -v), "holonomic_robot": st.booleans(),
        "dwa": st.booleans(), "escape_vel": VEL,
        "vx_samples": st.integers(2, 4), "vtheta_samples": st.integers(2, 4),
    }),
    "revisited-dwa": ("RevisitedDWAPlannerROS", {
        "acc_lim_x": ACC, "acc_lim_y": ACC, "acc_lim_theta": ACC,
        "max_vel_x": POS, "min_vel_x": VEL, "max_vel_y": POS, "max_vel_theta": POS,
        "min_vel_theta": POS.map(lambda v: -v),
        "admissible_set": st.sampled_from(["ellipse", "rectangle"]),
        "vx_samples": SMALL, "vy_samples": SMALL, "vtheta_samples": SMALL,
    }),
    "eband": ("EBandPlannerROS", {
        "max_vel_lin": POS, "min_vel_lin": POS, "max_vel_th": POS,
        "differential_drive": st.booleans(),
    }),
}  # fmt: skip


def _robots(planner: str) -> list[str]:
    """The shipped robots with a profile for ``planner``."""
    return [r for r in ROBOTS if (ROOT / "profiles" / f"{r}_{planner}.yaml").is_file()]


@st.composite
def cases(draw, planner):
    ns, keys = KEYS[planner]
    chosen = draw(st.lists(st.sampled_from(sorted(keys)), unique=True, max_size=len(keys)))
    sets = [f"{ns}.{k}={str(draw(keys[k])).lower()}" for k in chosen]
    if planner != "eband":
        sets.append(f"{ns}.sim_time={draw(st.sampled_from([0.3, 1.0]))}")
    velocity = ",".join(str(draw(VEL)) for _ in range(3))
    return (
        draw(st.sampled_from(_robots(planner))),
        sets,
        velocity,
        draw(st.sampled_from([None, "vx-vy", "vx-omega"])),
        draw(st.booleans()),
    )


@pytest.fixture(scope="module")
def wall(tmp_path_factory) -> Path:
    """A 3 m map image with a wall 0.6 m ahead of its middle."""
    pixels = np.full((60, 60), 254, dtype=np.uint8)
    pixels[:, 42:44] = 0
    path = tmp_path_factory.mktemp("fuzz") / "wall.pgm"
    Image.fromarray(pixels).save(path)
    return path


@pytest.mark.parametrize("planner", sorted(KEYS))
def test_no_plot_ends_in_a_traceback(planner, wall, tmp_path_factory):
    out = tmp_path_factory.mktemp("fuzz") / "w.png"

    @settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(case=cases(planner))
    def check(case):
        robot, sets, velocity, view, walled = case
        args = ["plot-window", "--velocity", velocity, "--planner", planner, "--profile",
                str(ROOT / "profiles" / f"{robot}_{planner}.yaml"), "--out", str(out),
                "--dpi", "15"]  # fmt: skip
        for s in sets:
            args += ["--set", s]
        if view is not None:
            args += ["--view", view]
        if walled:
            args += ["--costmap", str(wall), "--resolution", "0.05"]
        out.unlink(missing_ok=True)
        result = runner.invoke(app, args)
        assert result.exception is None or isinstance(result.exception, SystemExit), (
            args,
            result.exception,
        )
        assert result.exit_code in (0, 2), (args, result.output)
        assert "Traceback" not in result.output
        if result.exit_code == 0:
            with Image.open(out) as img:
                assert img.format == "PNG"
        else:
            assert len(result.stderr.strip().splitlines()) == 1, (args, result.stderr)

    check()
