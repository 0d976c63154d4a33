"""The four scenarios dwatune ships (``recordings/scenarios/``), written by :func:`generate`.

Each world is a box of walls one cell thick with rectangles of obstacles in it, written as a
map_server map (an 8-bit grey PNG, 0 occupied and 254 free, and its ``map.yaml``); the scenario
files name the shipped Ridgeback profiles by relative path. Everything is computed from the
constants here, so a second run writes the same bytes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dwatune.errors import UsageError
from dwatune.simulate.world import OCCUPIED

Box = tuple[float, float, float, float]  # x0, y0, x1, y1 (m, map frame)

ROBOT_WIDTH = 0.793  # the Ridgeback's footprint, 0.96 m x 0.793 m
CIRCUMSCRIBED_DIAMETER = 2.0 * math.hypot(0.48, 0.3965)  # 1.245 m unpadded
DOOR_RES = 0.01
DOOR_WIDTHS = tuple(
    round(math.ceil((ROBOT_WIDTH + 0.05) / DOOR_RES) * DOOR_RES + 0.1 * k, 2) for k in range(6)
)  # 0.85 ... 1.35: the robot's width + 5 cm up to the circumscribed diameter + 10 cm
PROFILES = "../../../profiles"


def _cell(v: float, res: float) -> int:
    return math.floor(v / res + 0.5 + 1e-9)


def grid(bounds: Box, res: float, boxes: list[Box]) -> np.ndarray:
    """An int8 grid (row 0 at ``bounds``' bottom) of ``bounds`` at ``res``: walls one cell
    thick around, and every box occupied (its edges rounded to the nearest cell edge)."""
    x0, y0, x1, y1 = bounds
    w, h = _cell(x1 - x0, res), _cell(y1 - y0, res)
    data = np.zeros((h, w), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = OCCUPIED
    for bx0, by0, bx1, by1 in boxes:
        i0, i1 = max(0, _cell(bx0 - x0, res)), min(w, _cell(bx1 - x0, res))
        j0, j1 = max(0, _cell(by0 - y0, res)), min(h, _cell(by1 - y0, res))
        data[j0:j1, i0:i1] = OCCUPIED
    return data


def write_map(
    folder: Path, stem: str, data: np.ndarray, res: float, origin: tuple[float, float]
) -> None:
    """Write ``stem.png`` (8-bit grey) and ``stem.yaml``; map_server's trinary reading gives
    ``data`` back."""
    from PIL import Image

    pixels = np.where(data[::-1] >= OCCUPIED, 0, 254).astype(np.uint8)
    Image.fromarray(pixels, mode="L").save(folder / f"{stem}.png", optimize=True)
    doc = {
        "image": f"{stem}.png",
        "resolution": res,
        "origin": [origin[0], origin[1], 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "mode": "trinary",
    }
    (folder / f"{stem}.yaml").write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")


def _profiles(planner: str, *extra: str) -> list[str]:
    return [f"{PROFILES}/ridgeback_{planner}.yaml", f"{PROFILES}/sim/ridgeback.yaml", *extra]


def _write_scenario(folder: Path, doc: dict[str, Any], header: str) -> None:
    text = yaml.safe_dump(doc, sort_keys=False, width=100, allow_unicode=False)
    (folder / "scenario.yaml").write_text(header + text, encoding="utf-8")


HEADER = "# Written by `dwatune scenarios DIR --generate` (dwatune/simulate/scenario_worlds.py).\n"


def door(folder: Path) -> None:
    """A wall across a 6 m x 4 m room with a door centred on the robot's line, one map per
    width of :data:`DOOR_WIDTHS`; the Ridgeback faces it 1.5 m away, the goal 2 m behind it."""
    bounds: Box = (-1.5, -2.0, 4.5, 2.0)
    worlds = []
    for width in DOOR_WIDTHS:
        n = _cell(width, DOOR_RES)
        # The door's cells, centred on y = 0 within half a cell: exactly n cells wide.
        lo = _cell(0.0 - bounds[1], DOOR_RES) - n // 2
        data = grid(bounds, DOOR_RES, [(1.5, -2.0, 1.6, 2.0)])
        data[lo : lo + n, :] = grid(bounds, DOOR_RES, [])[lo : lo + n, :]
        stem = f"door_{width:.2f}"
        write_map(folder, stem, data, DOOR_RES, (bounds[0], bounds[1]))
        worlds.append({"label": f"{width:.2f} m", "map": f"{stem}.yaml", "door_width": width})
    doc = {
        "name": "door",
        "finding": "eband cannot pass a door narrower than the circle around the robot; a"
        " planner that checks the real footprint can (figure 5.10)",
        "measure": "narrowest_door",
        "start": [0.0, 0.0, 0.0],
        "goal": [3.5, 0.0],
        "timeout": 15.0,
        "pass_x": 1.6 + 0.5,  # the wall's far side plus the robot's half-length and a bit
        "worlds": worlds,
        "runs": [
            {"label": p, "planner": p, "profiles": _profiles(p)}
            for p in ("trajectory", "revisited-dwa", "eband")
        ],
        "picture": "0.95 m",
    }
    _write_scenario(folder, doc, HEADER)


def wall_behind(folder: Path) -> None:
    """The Ridgeback in a 1 m corridor, 6 cm from a block ahead and 8 cm from a wall behind;
    the way on is a 0.84 m opening in the left wall, narrower than the robot is long and in
    a corridor too narrow to turn in, so nothing but backing up moves it."""
    res, gap = 0.01, 0.84
    bounds: Box = (-1.5, -1.0, 1.5, 3.0)
    boxes: list[Box] = [
        (-3.0, -3.0, 3.0, -0.5), (-3.0, 0.5, -gap / 2, 0.6), (gap / 2, 0.5, 3.0, 0.6),
        (-3.0, -3.0, -0.48 - 0.08, 3.0), (0.48 + 0.06, -3.0, 3.0, 0.5),
    ]  # fmt: skip
    write_map(folder, "map", grid(bounds, res, boxes), res, (bounds[0], bounds[1]))
    laser = {
        "dwatune": {
            "laser": {"pose": [0.0, 0.0, 0.0], "range_min": 0.05, "range_max": 10.0,
                      "fov_deg": 360.0, "beams": 720, "rate": 10.0, "frame_id": "laser"},
        },
    }  # fmt: skip
    note = "# A 360-degree laser at the base centre, so the local costmap holds the wall behind.\n"
    (folder / "laser_360.yaml").write_text(note + yaml.safe_dump(laser, sort_keys=False))
    tp_escape = ["TrajectoryPlannerROS.min_vel_x=0.1"]
    doc = {
        "name": "wall_behind",
        "finding": "trajectory's escape backs into the wall behind; revisited-dwa's escape"
        " search does not",
        "measure": "escape",
        "start": [0.0, 0.0, 0.0],
        "goal": [0.0, 2.2],
        "timeout": 6.0,
        "worlds": [{"label": "corridor", "map": "map.yaml"}],
        "runs": [
            {"label": "trajectory, front laser", "planner": "trajectory",
             "profiles": _profiles("trajectory"), "set": tp_escape},
            {"label": "revisited-dwa, front laser", "planner": "revisited-dwa",
             "profiles": _profiles("revisited-dwa")},
            {"label": "trajectory, 360 laser", "planner": "trajectory",
             "profiles": _profiles("trajectory", "laser_360.yaml"), "set": tp_escape},
            {"label": "revisited-dwa, 360 laser", "planner": "revisited-dwa",
             "profiles": _profiles("revisited-dwa", "laser_360.yaml")},
            {"label": "trajectory, min_vel_x 0", "planner": "trajectory",
             "profiles": _profiles("trajectory")},
        ],
    }  # fmt: skip
    _write_scenario(folder, doc, HEADER)


def local_minimum(folder: Path) -> None:
    """A cup open toward the robot 1.6 m ahead, the goal 8 m away: the plan goes round the
    cup and the local goal, on the 10 m costmap's edge, lies behind it (figure 5.12)."""
    res = 0.05
    bounds: Box = (-1.0, -3.5, 9.5, 3.5)
    boxes: list[Box] = [(2.5, -1.2, 2.6, 1.2), (1.6, 1.1, 2.6, 1.2), (1.6, -1.2, 2.6, -1.1)]
    write_map(folder, "map", grid(bounds, res, boxes), res, (bounds[0], bounds[1]))
    ns = "RevisitedDWAPlannerROS.goal_distance"
    doc = {
        "name": "local_minimum",
        "finding": "with the goal distance along the plan revisited-dwa reaches the goal; the"
        " original goal distance (from the local goal alone) makes a local minimum",
        "measure": "goal",
        "start": [0.0, 0.0, 0.0],
        "goal": [8.0, 0.0],
        "timeout": 35.0,
        "worlds": [{"label": "cup", "map": "map.yaml"}],
        "runs": [
            {"label": "revisited-dwa, along plan", "planner": "revisited-dwa",
             "profiles": _profiles("revisited-dwa"), "set": [f"{ns}=along_plan"]},
            {"label": "revisited-dwa, local goal", "planner": "revisited-dwa",
             "profiles": _profiles("revisited-dwa"), "set": [f"{ns}=local_goal"]},
        ],
    }  # fmt: skip
    _write_scenario(folder, doc, HEADER)


def diagonal(folder: Path) -> None:
    """An open room and a goal at 24 degrees off the robot's heading (the direction of the
    rectangle's corner, atan(MAX_Vy / MAX_Vx)), 4.4 m away."""
    res = 0.05
    bounds: Box = (-1.0, -1.5, 6.0, 3.5)
    write_map(folder, "map", grid(bounds, res, []), res, (bounds[0], bounds[1]))
    ns = "RevisitedDWAPlannerROS.admissible_set"
    doc = {
        "name": "diagonal",
        "finding": "with the rectangular admissible set the speed exceeds MAX_Vx on a diagonal"
        " leg; with the ellipse it never exceeds the ellipse bound",
        "measure": "speed",
        "start": [0.0, 0.0, 0.0],
        "goal": [4.0, 1.8],
        "timeout": 15.0,
        "worlds": [{"label": "room", "map": "map.yaml"}],
        "runs": [
            {"label": "revisited-dwa, rectangle", "planner": "revisited-dwa",
             "profiles": _profiles("revisited-dwa"), "set": [f"{ns}=rectangle"]},
            {"label": "revisited-dwa, ellipse", "planner": "revisited-dwa",
             "profiles": _profiles("revisited-dwa"), "set": [f"{ns}=ellipse"]},
        ],
    }  # fmt: skip
    _write_scenario(folder, doc, HEADER)


SCENARIOS = {"door": door, "wall_behind": wall_behind, "local_minimum": local_minimum,
             "diagonal": diagonal}  # fmt: skip


def generate(folder: Path | str) -> list[Path]:
    """Write every shipped scenario into ``folder/<name>/``; returns the scenario files."""
    root = Path(folder)
    written = []
    for name, make in SCENARIOS.items():
        sub = root / name
        try:
            sub.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            msg = f"{sub}: cannot create the scenario folder ({err.strerror})"
            raise UsageError(msg) from err
        make(sub)
        written.append(sub / "scenario.yaml")
    return written
