"""`simulate REC`: a recording's own world (its /map, or a map of its scans), start and goal."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy import ndimage
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.recording import open_recording
from dwatune.recording.writer import RecordingWriter
from dwatune.simulate.mapping import recorded_task, scan_map
from tests.test_simulate_run import ROOT

DOOR = ROOT / "recordings" / "door_ridgeback.bag"
DWA = ROOT / "profiles" / "ridgeback_dwa.yaml"


def run(*args: object) -> object:
    return CliRunner().invoke(app, [str(a) for a in args])


def test_the_door_recordings_task_from_its_map() -> None:
    task = recorded_task([DOOR])
    assert (task.world_from, task.frame, task.goal_from) == (
        "/map",
        "map",
        "goal on /move_base_simple/goal",
    )
    # The samples' start and goal (dwatune/samples/door_run.py), the start through map -> odom.
    np.testing.assert_allclose(task.start, [1.0, 1.2, np.pi / 2], atol=2e-3)
    np.testing.assert_allclose(task.goal, [6.8, 1.5, -np.pi / 2], atol=1e-9)
    # Its laser: 541 beams over 270 degrees, 0.3 m ahead of the base centre.
    assert task.laser.beams == 541
    assert task.laser.pose == pytest.approx((0.3, 0.0, 0.0), abs=1e-6)
    assert task.laser.fov_deg == pytest.approx(270.0, abs=1e-4)
    assert task.laser.rate == pytest.approx(10.0, rel=0.01)


def test_a_map_of_the_scans_matches_the_recorded_map() -> None:
    rec = open_recording([DOOR])
    built = scan_map(rec, "map", 0.05)
    assert rec.map is not None
    truth = rec.map.data == 100
    # Each occupied cell of the built map, on the recorded map's grid (same resolution).
    rows, cols = np.nonzero(built.data == 100)
    x = built.origin[0] + (cols + 0.5) * 0.05 - rec.map.origin[0]
    y = built.origin[1] + (rows + 0.5) * 0.05 - rec.map.origin[1]
    i, j = np.floor(x / 0.05).astype(int), np.floor(y / 0.05).astype(int)
    inside = (i >= 0) & (i < truth.shape[1]) & (j >= 0) & (j < truth.shape[0])
    near = ndimage.binary_dilation(truth, iterations=1)
    assert inside.mean() > 0.99
    assert near[j[inside], i[inside]].mean() > 0.95, "built walls are where the map has them"
    # Most of the map's walls were seen: the room's outline and the door's wall.
    seen = ndimage.binary_dilation(built.data == 100, iterations=1)
    bi = np.floor(
        (np.nonzero(truth)[1] * 0.05 + rec.map.origin[0] + 0.025 - built.origin[0]) / 0.05
    )
    bj = np.floor(
        (np.nonzero(truth)[0] * 0.05 + rec.map.origin[1] + 0.025 - built.origin[1]) / 0.05
    )
    ok = (bi >= 0) & (bi < built.width) & (bj >= 0) & (bj < built.height)
    hit = seen[bj[ok].astype(int), bi[ok].astype(int)]
    assert hit.mean() > 0.5
    # The recorded path is free in the built map, the far corners unknown.
    odom = rec.require_odom()
    for k in range(0, odom.t.shape[0], 25):
        pose = rec.tf.lookup("map", "base_link", int(odom.t[k]))
        cell = built.cell_of(pose)
        assert cell is not None
        assert built.data[cell[1], cell[0]] == 0
    assert built.data[0, 0] == -1
    # At a coarser resolution: the same walls, in cells of 0.1 m.
    coarse = scan_map(rec, "map", 0.1)
    assert coarse.resolution == 0.1
    assert abs(coarse.width - built.width / 2) <= 1
    rows, cols = np.nonzero(coarse.data == 100)
    x = coarse.origin[0] + (cols + 0.5) * 0.1 - rec.map.origin[0]
    y = coarse.origin[1] + (rows + 0.5) * 0.1 - rec.map.origin[1]
    i, j = np.floor(x / 0.05).astype(int), np.floor(y / 0.05).astype(int)
    inside = (i >= 0) & (i < truth.shape[1]) & (j >= 0) & (j < truth.shape[0])
    near2 = ndimage.binary_dilation(truth, iterations=2)
    assert near2[j[inside], i[inside]].mean() > 0.95


@pytest.mark.parametrize("world", ["map", "scans"])
def test_simulate_rec_reports_an_outcome(world: str) -> None:
    result = run("simulate", DOOR, "--planner", "dwa", "--profile", DWA, "--world", world,
                 "--timeout", "3")  # fmt: skip
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    src = "/map" if world == "map" else "scans"
    assert lines[0].startswith(f"world          {src} of door_ridgeback.bag")
    assert "(its first pose)" in lines[1]
    assert "(goal on /move_base_simple/goal)" in lines[2]
    assert lines[3] == "outcome        timed_out (no outcome within 3 s)"


def odom_only(path: Path) -> Path:
    with RecordingWriter(path, "ros1") as w:
        for k in range(20):
            t = 1_700_000_000_000_000_000 + k * 50_000_000
            w.odometry("/odom", t, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=[0.01 * k, 0.0, 0.0], twist=[0.2, 0.0, 0.0])  # fmt: skip
    return path


def walled(folder: Path) -> Path:
    img = np.full((60, 100), 255, dtype=np.uint8)
    img[0, :] = img[-1, :] = img[:, 0] = img[:, -1] = 0
    img[:, 50] = 0
    Image.fromarray(img, "L").save(folder / "walled.png")
    (folder / "walled.yaml").write_text(
        "image: walled.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return folder / "walled.yaml"


@pytest.mark.parametrize(
    ("case", "match"),
    [
        ("neither", r"neither a map \(/map\) nor laser scans"),
        ("no map", r"no map \(nav_msgs/OccupancyGrid on /map\)"),
        ("start inside", r"the start \(3.3, 0.8\) is inside an obstacle"),
        ("goal off", r"the goal \(20, 1\) is off the map"),
        ("no path", r"no path .* to the goal \(4, 1.5\)"),
        ("bad map", "not a map_server map.yaml"),
        ("both", "give a recording \\(REC\\) or --map, not both"),
        ("resolution", "--resolution 0.0: expected a positive number"),
    ],
)
def test_errors_are_one_line_before_simulating(tmp_path: Path, case: str, match: str) -> None:
    record = tmp_path / "never.bag"
    common = ["--planner", "dwa", "--profile", DWA, "--record", record]
    if case == "neither":
        args = [odom_only(tmp_path / "odom.bag")]
    elif case == "no map":
        args = [odom_only(tmp_path / "odom.bag"), "--world", "map"]
    elif case == "start inside":  # the first room's cabinet
        args = [DOOR, "--start", "3.3,0.8,0"]
    elif case == "goal off":
        args = [DOOR, "--goal", "20,1"]
    elif case == "no path":
        args = ["--map", walled(tmp_path), "--start", "1,1.5,0", "--goal", "4,1.5"]
    elif case == "bad map":
        (tmp_path / "bad.yaml").write_text("image: [unclosed\n")
        args = ["--map", tmp_path / "bad.yaml", "--start", "1,1,0", "--goal", "2,1"]
    elif case == "resolution":
        args = [DOOR, "--world", "scans", "--resolution", "0"]
    else:
        args = [DOOR, "--map", walled(tmp_path)]
    result = run("simulate", *args, *common)
    assert result.exit_code == 2, result.output
    assert re.search(match, result.output), result.output
    assert len(result.output.strip().splitlines()) == 1
    assert "outcome" not in result.output
    assert not record.exists()
