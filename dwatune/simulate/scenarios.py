"""The design chapter's findings as closed-loop scenarios (``recordings/scenarios/``).

A scenario is a folder with a ``scenario.yaml`` and its map_server maps:

```yaml
name: door
finding: the chapter's claim, in a sentence
measure: narrowest_door     # narrowest_door | escape | goal | speed
start: [0.0, 0.0, 0.0]      # x, y, yaw (map frame)
goal: [3.5, 0.0]            # x, y[, yaw]
timeout: 12.0               # simulated seconds per run
recovery: true              # move_base's recoveries (default true)
worlds:                     # one or more maps; door_width (m) for narrowest_door
  - {label: "0.85 m", map: door_0.85.yaml, door_width: 0.85}
runs:                       # planners and profiles (paths relative to the folder)
  - {label: trajectory, planner: trajectory, profiles: [a.yaml, b.yaml], set: [KEY=VALUE]}
picture: "0.95 m"           # the world the picture shows (default the first)
pass_x: 2.1                 # narrowest_door: passed once x >= pass_x without a collision
```

:func:`run_scenario` simulates every run in every world (or the chosen ones) and
:func:`findings` sums the measure up per run: the narrowest door passed (``narrowest_door``:
the true pose got to ``pass_x`` without a collision, or the run succeeded),
whether the run backed into a wall (``escape``: it collided while commanding vx < 0),
its outcome (``goal``), the largest speed and the largest ellipse ratio
``(vx / MAX_Vx)^2 + (vy / MAX_Vy)^2`` of the commands (``speed``, MIN_Vx below zero).
:func:`generate` writes the four scenarios dwatune ships, byte for byte the same each time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dwatune.errors import DwatuneError
from dwatune.simulate.world import OccupancyMap, load_map

MEASURES = ("narrowest_door", "escape", "goal", "speed")
FILE = "scenario.yaml"


class ScenarioError(DwatuneError):
    """A scenario file is missing, does not parse, or has a bad field."""


@dataclass(frozen=True, slots=True)
class World:
    """One map of a scenario."""

    label: str
    map: Path
    door_width: float | None = None


@dataclass(frozen=True, slots=True)
class Run:
    """One planner with its profiles."""

    label: str
    planner: str
    profiles: tuple[Path, ...]
    sets: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class Scenario:
    """A scenario file read (module docstring)."""

    path: Path
    name: str
    finding: str
    measure: str
    start: tuple[float, float, float]
    goal: tuple[float, ...]
    timeout: float
    worlds: tuple[World, ...]
    runs: tuple[Run, ...]
    picture: str
    recovery: bool = True
    pass_x: float | None = None


@dataclass(slots=True)
class RunOutcome:
    """One simulated run of a scenario: its row of the table, and the result for pictures."""

    scenario: str
    world: str
    run: str
    row: dict[str, Any]
    result: Any = None  # SimulationResult, or None when the run could not start
    footprint: Any = None
    map: OccupancyMap | None = None
    extra: dict[str, Any] = field(default_factory=dict)


# -- reading ----------------------------------------------------------------------------------


def _fail(path: Path, where: str, what: str) -> ScenarioError:
    return ScenarioError(f"{path}: {where}: {what}")


def _numbers(path: Path, doc: dict[str, Any], key: str, counts: tuple[int, ...]) -> list[float]:
    value = doc.get(key)
    ok = isinstance(value, list) and len(value) in counts
    if ok:
        assert isinstance(value, list)
        ok = all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    if not ok:
        shape = " or ".join(f"{n} numbers" for n in counts)
        raise _fail(path, key, f"expected a list of {shape}, found {value!r}")
    assert isinstance(value, list)
    return [float(v) for v in value]


def _text(path: Path, doc: dict[str, Any], key: str, where: str) -> str:
    value = doc.get(key)
    if not isinstance(value, str) or not value.strip():
        raise _fail(path, where, f"expected a non-empty string, found {value!r}")
    return value


def _world(path: Path, i: int, w: Any) -> World:
    where = f"worlds[{i}]"
    if not isinstance(w, dict):
        raise _fail(path, where, f"expected a mapping with label and map, found {w!r}")
    label = _text(path, w, "label", f"{where}.label")
    map_name = _text(path, w, "map", f"{where}.map")
    width = w.get("door_width")
    if width is not None and (isinstance(width, bool) or not isinstance(width, int | float)):
        raise _fail(path, f"{where}.door_width", f"expected a number, found {width!r}")
    return World(label, path.parent / map_name, None if width is None else float(width))


def _run(path: Path, i: int, r: Any) -> Run:
    where = f"runs[{i}]"
    if not isinstance(r, dict):
        raise _fail(path, where, f"expected a mapping with label, planner, profiles, found {r!r}")
    label = _text(path, r, "label", f"{where}.label")
    planner = _text(path, r, "planner", f"{where}.planner")
    profiles = r.get("profiles")
    if not isinstance(profiles, list) or not all(isinstance(p, str) for p in profiles):
        raise _fail(path, f"{where}.profiles", f"expected a list of files, found {profiles!r}")
    sets = r.get("set", [])
    if not isinstance(sets, list) or not all(isinstance(s, str) and "=" in s for s in sets):
        raise _fail(path, f"{where}.set", f"expected a list of KEY=VALUE, found {sets!r}")
    for p in profiles:
        if not (path.parent / p).is_file():
            raise _fail(path, f"{where}.profiles", f"no such profile {p!r}")
    return Run(label, planner, tuple(path.parent / p for p in profiles), tuple(sets))


def load_scenario(path: Path | str) -> Scenario:
    """Read a scenario file (or a folder holding ``scenario.yaml``).

    Raises ScenarioError naming the file and the field for a missing file, a file that does
    not parse, a missing or bad field, or a map file that does not exist.
    """
    path = Path(path)
    if path.is_dir():
        path = path / FILE
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        msg = f"{path}: no such scenario file"
        raise ScenarioError(msg) from err
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        msg = f"{path}: not a scenario file ({first})"
        raise ScenarioError(msg) from err
    if not isinstance(doc, dict):
        msg = f"{path}: not a scenario file (expected a mapping, found {type(doc).__name__})"
        raise ScenarioError(msg)
    name = _text(path, doc, "name", "name")
    finding = str(doc.get("finding", ""))
    measure = doc.get("measure")
    if measure not in MEASURES:
        raise _fail(path, "measure", f"expected one of {', '.join(MEASURES)}, found {measure!r}")
    start = _numbers(path, doc, "start", (3,))
    goal = _numbers(path, doc, "goal", (2, 3))
    timeout = doc.get("timeout", 30.0)
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not timeout > 0:
        raise _fail(path, "timeout", f"expected a positive number of seconds, found {timeout!r}")
    recovery = doc.get("recovery", True)
    if not isinstance(recovery, bool):
        raise _fail(path, "recovery", f"expected true or false, found {recovery!r}")
    worlds_doc, runs_doc = doc.get("worlds"), doc.get("runs")
    if not isinstance(worlds_doc, list) or not worlds_doc:
        raise _fail(path, "worlds", f"expected a non-empty list, found {worlds_doc!r}")
    if not isinstance(runs_doc, list) or not runs_doc:
        raise _fail(path, "runs", f"expected a non-empty list, found {runs_doc!r}")
    worlds = tuple(_world(path, i, w) for i, w in enumerate(worlds_doc))
    runs = tuple(_run(path, i, r) for i, r in enumerate(runs_doc))
    for i, w in enumerate(worlds):
        if not w.map.is_file():
            raise _fail(path, f"worlds[{i}].map", f"no such map file {w.map.name!r}")
        if measure == "narrowest_door" and w.door_width is None:
            raise _fail(path, f"worlds[{i}].door_width", "narrowest_door needs each world's width")
    labels = [w.label for w in worlds]
    picture = str(doc.get("picture", labels[0]))
    if picture not in labels:
        raise _fail(path, "picture", f"names no world (worlds: {', '.join(labels)})")
    pass_x = doc.get("pass_x")
    if pass_x is not None and (isinstance(pass_x, bool) or not isinstance(pass_x, int | float)):
        raise _fail(path, "pass_x", f"expected a number (m), found {pass_x!r}")
    return Scenario(
        path, name, finding, str(measure), (start[0], start[1], start[2]), tuple(goal),
        float(timeout), worlds, runs, picture, recovery,
        None if pass_x is None else float(pass_x),
    )  # fmt: skip


def find_scenarios(folder: Path | str) -> list[Path]:
    """The scenario files of ``folder``: its own ``scenario.yaml``, else those of its
    subfolders, sorted; raises ScenarioError when there are none."""
    folder = Path(folder)
    if folder.is_file():
        return [folder]
    if not folder.is_dir():
        msg = f"{folder}: no such scenario folder"
        raise ScenarioError(msg)
    if (folder / FILE).is_file():
        return [folder / FILE]
    found = sorted(folder.glob(f"*/{FILE}"))
    if not found:
        msg = f"{folder}: no {FILE} in it or in its subfolders"
        raise ScenarioError(msg)
    return found


# -- running ----------------------------------------------------------------------------------


def _limits(run: Run) -> dict[str, float]:
    """MAX_Vx, MIN_Vx and MAX_Vy of ``run``'s planner as resolved from its profiles."""
    from dwatune.planners.base import load_planner
    from dwatune.profiles import resolve_profile

    params = resolve_profile(load_planner(run.planner).Params, list(run.profiles), list(run.sets))
    p = params.params
    max_vx = float(getattr(p, "max_vel_x", getattr(p, "max_vel_lin", math.nan)))
    return {
        "max_vx": max_vx,
        "min_vx": float(getattr(p, "min_vel_x", 0.0)),
        "max_vy": float(getattr(p, "max_vel_y", math.nan)),
    }


def _speed_figures(command: np.ndarray, lim: dict[str, float]) -> dict[str, float]:
    speed = np.hypot(command[:, 0], command[:, 1]) if command.size else np.zeros(0)
    back = lim["min_vx"] if lim["min_vx"] < 0.0 else -lim["max_vx"]
    axis_x = np.where(command[:, 0] >= 0.0, lim["max_vx"], abs(back)) if command.size else 0.0
    ratio = (command[:, 0] / axis_x) ** 2 + (command[:, 1] / lim["max_vy"]) ** 2
    return {
        "max_speed": float(speed.max()) if speed.size else 0.0,
        "max_ellipse": float(ratio.max())
        if command.size and math.isfinite(lim["max_vy"])
        else math.nan,
    }


def run_one(scenario: Scenario, world: World, run: Run) -> RunOutcome:
    """Simulate ``run`` in ``world``; a run that cannot start (no path, a bad placement) is a
    row with status ``no_path`` or ``error`` and the reason."""
    from dwatune.footprint import Footprint
    from dwatune.planners.base import load_planner
    from dwatune.profiles import resolve_profile
    from dwatune.simulate.navfn import NoPathError
    from dwatune.simulate.run import run_simulation

    grid = load_map(world.map)
    row: dict[str, Any] = {
        "scenario": scenario.name, "world": world.label, "run": run.label,
        "planner": run.planner, "door_width": world.door_width,
    }  # fmt: skip
    prof = resolve_profile(load_planner(run.planner).Params, list(run.profiles), list(run.sets))
    body = Footprint.build(prof.costmap.footprint, prof.costmap.robot_radius, 0.0)
    out = RunOutcome(scenario.name, world.label, run.label, row, map=grid)
    out.footprint = np.asarray(body.vertices, dtype=np.float64)
    try:
        result = run_simulation(
            grid, scenario.start, scenario.goal, run.planner, list(run.profiles),
            list(run.sets), scenario.timeout, recovery=scenario.recovery,
        )  # fmt: skip
    except NoPathError as err:
        row.update(status="no_path", reason=str(err))
        return out
    except DwatuneError as err:
        row.update(status="error", reason=str(err))
        return out
    o = result.outcome
    cmd = np.asarray(result.trace.command, dtype=np.float64).reshape(-1, 3)
    moving = cmd[np.any(cmd != 0.0, axis=1)]
    last_vx = float(moving[-1, 0]) if moving.size else 0.0
    row.update(
        status=o.status, reason=o.reason, time_s=o.time_s, path_length_m=o.path_length_m,
        min_clearance_m=o.min_clearance_m, recoveries=o.recoveries,
        min_cmd_vx=float(cmd[:, 0].min()) if cmd.size else 0.0,
        backed_into_wall=bool(o.status == "collided" and last_vx < 0.0),
    )  # fmt: skip
    poses = np.asarray(result.trace.pose, dtype=np.float64).reshape(-1, 3)
    reached = scenario.pass_x is not None and bool(poses[:, 0].max() >= scenario.pass_x)
    row["passed"] = o.status == "succeeded" or (o.status != "collided" and reached)
    row.update(_speed_figures(cmd, _limits(run)))
    out.result = result
    return out


def run_scenario(
    scenario: Scenario,
    worlds: Sequence[str] | None = None,
    runs: Sequence[str] | None = None,
    on_row: Callable[[RunOutcome], None] | None = None,
) -> list[RunOutcome]:
    """Every run of ``scenario`` in every world (or those labelled in ``worlds`` / ``runs``),
    world by world; ``on_row`` is called as each run ends."""
    chosen_w = [w for w in scenario.worlds if worlds is None or w.label in worlds]
    chosen_r = [r for r in scenario.runs if runs is None or r.label in runs]
    outcomes = []
    for w in chosen_w:
        for r in chosen_r:
            one = run_one(scenario, w, r)
            outcomes.append(one)
            if on_row is not None:
                on_row(one)
    return outcomes


def findings(scenario: Scenario, outcomes: Sequence[RunOutcome]) -> list[dict[str, Any]]:
    """One line per run label: what the scenario's measure says about it (module docstring)."""
    lines = []
    for run in scenario.runs:
        rows = [o.row for o in outcomes if o.run == run.label]
        if not rows:
            continue
        text: str
        value: Any
        if scenario.measure == "narrowest_door":
            passed = [r["door_width"] for r in rows if r.get("passed")]
            tried = sorted(r["door_width"] for r in rows)
            value = min(passed) if passed else None
            text = f"narrowest door passed {value:.2f} m" if value is not None else "passed no door"
            text += f" (of {', '.join(f'{t:.2f}' for t in tried)} m)"
        elif scenario.measure == "escape":
            value = any(bool(r.get("backed_into_wall")) for r in rows)
            statuses = ", ".join(str(r.get("status")) for r in rows)
            text = "backed into the wall" if value else "did not back into the wall"
            text += f" ({statuses})"
        elif scenario.measure == "goal":
            value = all(r.get("status") == "succeeded" for r in rows)
            text = "; ".join(f"{r.get('status')}: {r.get('reason')}" for r in rows)
        else:
            value = max(float(r.get("max_speed", math.nan)) for r in rows)
            ratio = max(float(r.get("max_ellipse", math.nan)) for r in rows)
            text = f"max speed {value:.3f} m/s, max (vx/MAX_Vx)^2+(vy/MAX_Vy)^2 {ratio:.3f}"
        lines.append({"scenario": scenario.name, "run": run.label, "value": value, "finding": text})
    return lines
