"""``dwatune bench barn`` on a folder in BARN's layout, written in tmp_path."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.simulate import barn
from dwatune.simulate.config import _documents, global_costmap_spec, sim_config

ROOT = Path(__file__).resolve().parents[1]
PROFILES = [ROOT / "profiles" / "ridgeback_dwa.yaml", ROOT / "profiles" / "sim" / "ridgeback.yaml"]


def write_barn(folder: Path) -> Path:
    """Two worlds on one 8 m room: one reachable goal, one inside the wall."""
    img = np.full((160, 160), 255, dtype=np.uint8)
    img[0, :] = img[-1, :] = img[:, 0] = img[:, -1] = 0
    Image.fromarray(img, "L").save(folder / "room.pgm")
    (folder / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    (folder / "scenarios.yaml").write_text(
        "worlds:\n"
        "  - {name: open, map: room.yaml, start: [0.0, 2.0, 0.0], goal: [4.0, 2.0],"
        " path_length: 4.0}\n"
        "  - {name: walled, map: room.yaml, start: [0.0, 2.0, 0.0], goal: [6.98, 2.0],"
        " path_length: 7.0}\n"
    )
    return folder


def barn_score_of(row: dict[str, str]) -> float:
    t_opt = 4.0 / 2.0
    return t_opt / min(max(float(row["time_s"]), 2 * t_opt), 8 * t_opt)


def test_bench_barn_table_and_csv(tmp_path: Path) -> None:
    folder = write_barn(tmp_path)
    out = tmp_path / "worlds.csv"
    args = ["bench", "barn", str(folder), "--planner", "dwa", "--jobs", "2", "--csv", str(out)]
    args += [a for p in PROFILES for a in ("--profile", str(p))]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    rows = {r["world"]: r for r in csv.DictReader(out.open())}
    assert set(rows) == {"open", "walled"}
    # BARN's rule: within 1 m of the goal is a success, long before the planner's own check.
    assert rows["open"]["status"] == "succeeded"
    assert rows["open"]["reason"] == "within 1 m of the goal"
    assert 2.5 < float(rows["open"]["path_length_m"]) < 3.5
    assert rows["walled"]["status"] == "error"
    assert "is inside an obstacle" in rows["walled"]["reason"]
    assert "success rate    0.500" in result.output
    assert "error rate      0.500" in result.output
    assert math.isclose(float(rows["open"]["barn_score"]), barn_score_of(rows["open"]))


def test_world_selection_and_summary() -> None:
    worlds = [{"name": f"w{i}"} for i in range(300)]
    picked = barn.select(worlds, "0:300:6")
    assert len(picked) == 50
    assert picked[1]["name"] == "w6"
    assert barn.select(worlds, "7") == [{"name": "w7"}]
    rows = [
        {"status": "succeeded", "time_s": 10.0, "barn_score": 0.2},
        {"status": "collided", "time_s": 3.0, "barn_score": 0.0},
        {"status": "stuck", "time_s": 40.0, "barn_score": 0.0},
        {"status": "timed_out", "time_s": 100.0, "barn_score": 0.0},
    ]
    s = barn.summary(rows)
    assert (s["success_rate"], s["collision_rate"], s["timeout_rate"]) == (0.25, 0.25, 0.5)
    assert (s["mean_time_s"], s["mean_score"]) == (10.0, 0.05)


def test_bad_worlds_spec_is_one_line(tmp_path: Path) -> None:
    folder = write_barn(tmp_path)
    args = ["bench", "barn", str(folder), "--planner", "dwa", "--worlds", "5:9"]
    args += [a for p in PROFILES for a in ("--profile", str(p))]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert result.output.strip() == "error: --worlds 5:9 picks none of the 2 worlds"


BARN_PARAMS = sorted((ROOT / "tests" / "data" / "barn_params").glob("*.yaml"))


def test_barns_costmaps_as_move_base_builds_them() -> None:
    cfg = sim_config(BARN_PARAMS, TrajectoryParams())
    g = cfg.global_costmap
    # costmap_common's plugins (obstacles_layer, inflater_layer) are loaded into both costmaps
    # and costmap_2d then ignores static_map: true, so the global costmap is the laser's.
    assert g.sensed
    assert (g.width, g.height, g.resolution, g.origin_x, g.origin_y) == (40, 40, 0.05, -20, -20)
    assert g.update_frequency == 10.0
    # clear_costmap_recovery clears layers named "obstacles": BARN's resets clear nothing.
    assert (g.clearable_local, g.clearable_global) == ((False, False), (False, False))
    rot = cfg.rotation
    assert (rot.acc_lim_theta, rot.max_vel_theta, rot.min_in_place_vel_theta) == (20, 1.57, 0.314)
    assert rot.yaw_goal_tolerance == 0.157


def test_which_layers_a_reset_clears_and_a_static_layer(tmp_path: Path) -> None:
    f = tmp_path / "costmaps.yaml"
    f.write_text(
        "plugins: [{name: obstacles, type: 'costmap_2d::ObstacleLayer'}]\n"
        "aggressive_reset: {layer_names: [other]}\n"
        "global_costmap:\n  plugins:\n    - {name: static_layer, type: 'costmap_2d::StaticLayer'}\n"
        "    - {name: obstacles, type: 'costmap_2d::VoxelLayer'}\n"
    )
    g = global_costmap_spec(_documents([f]))
    assert not g.sensed
    assert (g.clearable_local, g.clearable_global) == ((True, False), (True, False))
    # Without plugins, static_map decides (and the layer is costmap_2d's obstacle_layer).
    f.write_text("global_costmap: {static_map: false}\n")
    g = global_costmap_spec(_documents([f]))
    assert g.sensed
    assert (g.clearable_local, g.clearable_global) == ((False, False), (False, False))
    assert not global_costmap_spec(_documents(PROFILES)).sensed
