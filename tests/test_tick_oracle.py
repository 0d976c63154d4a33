"""``dwatune tick`` reproduces the original C++ planners' decisions from tick files.

The full 200-tick comparison runs through the library in test_oracle_*.py; here a sample of the
oracle's ticks goes through the user's path (a YAML file, a raw costmap, the CLI's JSON), so that
what a user writes in a bug report reproduces the decision exactly.
"""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dwatune.cli.app import app

ORACLE = Path(__file__).parent / "data" / "cpp-decisions.npz"
FOOTPRINT = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]
PLANNERS = {"tp": ("trajectory", "TrajectoryPlannerROS"), "dwa": ("dwa", "DWAPlannerROS")}

runner = CliRunner()


def _oracle():
    data = np.load(ORACLE)
    return data["grids"], json.loads(str(data["meta"]))


GRIDS, META = _oracle()
SAMPLE = list(range(0, len(META), 9))


@pytest.mark.parametrize("index", SAMPLE)
def test_tick_file_reproduces_the_cpp_decision(tmp_path, index):
    tick = META[index]
    planner, namespace = PLANNERS[tick["planner"]]
    GRIDS[index].tofile(tmp_path / "costmap.raw")
    doc = {
        "costmap": {
            "file": "costmap.raw",
            "size_x": tick["n"],
            "size_y": tick["n"],
            "resolution": tick["res"],
            "origin": [-3.0, -3.0],
        },
        "footprint": FOOTPRINT,
        "footprint_padding": 0.01,
        "pose": tick["pose"],
        "velocity": tick["vel"],
        "plan": tick["plan"],
        "controller_frequency": 20.0,
        "params": {namespace: tick["params"]},
    }
    path = tmp_path / "tick.yaml"
    path.write_text(yaml.safe_dump(doc))
    result = runner.invoke(app, ["tick", str(path), "--planner", planner, "--json"])
    assert result.exit_code == 0, result.output
    got = json.loads(result.stdout)
    command = [got["command"][k] for k in ("vx", "vy", "omega")]
    if tick["cpp_valid"]:
        assert got["status"] == "ok"
        assert command == pytest.approx(tick["cpp"], abs=1e-4)
        assert got["cost"] == pytest.approx(tick["cpp_cost"], rel=1e-4, abs=1e-4)
    else:
        assert got["status"] == "no_valid_trajectory"
        assert command == [0.0, 0.0, 0.0]
