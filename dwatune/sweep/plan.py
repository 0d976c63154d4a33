"""A sweep's definition (from the command line or a YAML file) checked and expanded into runs.

Everything is checked before any run starts, each configuration by resolving its profile once
(the profile files read once per planner, each configuration's values put on top; the runs
carry their resolved profiles, so no worker reads a profile file): an unknown key (with the
nearest name), an empty or reversed range, a value outside the parameter's range, a value of
the wrong type, a recording that does not open.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from dwatune import __version__
from dwatune.errors import DwatuneError, UsageError
from dwatune.profiles import Profile
from dwatune.recording.identity import RecordingFiles
from dwatune.replay import ReplayOptions
from dwatune.replay.results import profile_dict
from dwatune.sweep import scenarios as scenario_inputs
from dwatune.sweep.grid import Axis, configurations, parse_axis, set_value
from dwatune.sweep.runner import Task, recording_name

#: Metrics every ``--objective`` expression may use (a run's flattened summary); the default
#: objective: fewest predicted collisions, then fewest no-valid ticks, then best agreement.
DEFAULT_OBJECTIVE = "predicted_collisions, no_valid_share, agreement_rmse"


@dataclass(frozen=True, slots=True)
class PlannerChoice:
    """One planner of the sweep and the profile files it resolves (in order)."""

    name: str
    profiles: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class SweepSpec:
    """What to sweep, as given: planners, recordings, axes (``KEY=SPEC`` strings) and options."""

    planners: tuple[PlannerChoice, ...]
    recordings: tuple[tuple[str, ...], ...]
    grid: tuple[str, ...]
    zip: bool = False
    random: int | None = None
    seed: int = 0
    sets: tuple[str, ...] = ()
    objective: str = DEFAULT_OBJECTIVE
    options: ReplayOptions = field(default_factory=ReplayOptions)
    scenarios: tuple[str, ...] = ()
    """Map scenarios instead of recordings (``barn:DIR[:WORLDS]``, :mod:`.scenarios`), each
    world run ``scenario_runs`` times."""
    scenario_runs: int = 1

    def definition(self) -> dict[str, Any]:
        """The sweep's definition, JSON-ready (the manifest's; it fixes the fingerprint)."""
        o = self.options
        # Only a scenario sweep says so: a recording sweep's fingerprint stays as it was.
        scenarios = (
            {"scenarios": list(self.scenarios), "scenario_runs": self.scenario_runs}
            if self.scenarios
            else {}
        )
        return {
            **scenarios,
            "planners": [{"name": p.name, "profiles": list(p.profiles)} for p in self.planners],
            "recordings": [list(r) for r in self.recordings],
            "grid": list(self.grid),
            "zip": self.zip,
            "random": self.random,
            "seed": self.seed,
            "sets": list(self.sets),
            "objective": self.objective,
            "replay": {
                "from_s": o.start_s,
                "to_s": o.end_s,
                "plan": o.plan,
                "costmap": o.costmap,
                "read": repr(o.read),
            },
        }


@dataclass(frozen=True, slots=True)
class Sweep:
    """A checked sweep: its runs (configuration x recording), axes and manifest."""

    spec: SweepSpec
    axes: tuple[Axis, ...]
    configs: tuple[dict[str, Any], ...]
    tasks: tuple[Task, ...]
    recording_names: tuple[str, ...]
    manifest: dict[str, Any]

    @property
    def costmap_swept(self) -> bool:
        """Whether a costmap key is swept (each configuration then builds its own costmaps)."""
        return any(a.key.startswith("local_costmap.") for a in self.axes)


def load_config(path: Path) -> dict[str, Any]:
    """A sweep file (YAML: planner(s), profiles, recordings, grid, objective, ...), its paths
    made relative to the file's folder. Raises UsageError for an unreadable or malformed file."""
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        msg = f"--config {path}: cannot read it ({err})"
        raise UsageError(msg) from err
    if not isinstance(doc, dict):
        msg = f"--config {path}: expected a mapping (planner:, recordings:, grid:, ...)"
        raise UsageError(msg)
    known = {"planner", "planners", "profiles", "recordings", "grid", "zip", "random", "seed"}
    known |= {"set", "objective", "from", "to", "plan", "costmap", "scenarios"}
    unknown = sorted(set(doc) - known)
    if unknown:
        near = difflib.get_close_matches(unknown[0], sorted(known), n=1)
        hint = f" (did you mean {near[0]}?)" if near else ""
        msg = f"--config {path}: unknown key {unknown[0]!r}{hint}"
        raise UsageError(msg)
    base = path.parent

    def rel(p: Any) -> str:
        q = Path(str(p))
        return str(q if q.is_absolute() else base / q)

    out = dict(doc)
    for key in ("profiles", "recordings"):
        if key in out:
            out[key] = [rel(p) for p in _as_list(out[key])]
    if "scenarios" in out:
        kinds = [str(s).partition(":") for s in _as_list(out["scenarios"])]
        out["scenarios"] = [f"{k}:{rel(rest)}" if sep else k for k, sep, rest in kinds]
    planners = _as_list(out.pop("planners", [])) + _as_list(out.pop("planner", []))
    out["planners"] = [
        {"name": str(p["name"]), "profiles": [rel(f) for f in _as_list(p.get("profiles", []))]}
        if isinstance(p, dict)
        else {"name": str(p), "profiles": []}
        for p in planners
    ]
    grid = out.get("grid", {})
    if isinstance(grid, dict):
        out["grid"] = [f"{k}={_spec_text(v)}" for k, v in grid.items()]
    return out


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value]


def _spec_text(value: Any) -> str:
    if isinstance(value, list):
        return ",".join(set_value(v) for v in value)
    return str(value) if isinstance(value, str) else set_value(value)


def _nearest(key: str, names: Sequence[str]) -> str:
    near = difflib.get_close_matches(key, names, n=1, cutoff=0.5)
    if not near:
        tail = key.rsplit(".", 1)[-1]
        near = [n for n in names if n.rsplit(".", 1)[-1] == tail][:1]
    return f" (did you mean {near[0]}?)" if near else ""


def _check_value(key: str, value: Any, entry: Any) -> None:
    rng = entry.range
    numeric = isinstance(value, int | float) and not isinstance(value, bool)
    if rng is not None and numeric and not rng[0] <= value <= rng[1]:
        lo, hi = rng
        top = "inf" if hi >= 2**31 - 1 else f"{hi:g}"
        msg = f"--grid {key}: {value} is outside the parameter's range [{lo:g}, {top}]"
        raise UsageError(msg)


def plan_sweep(
    spec: SweepSpec,
    argv: Sequence[str] | None = None,
    before_open: Callable[[], None] | None = None,
) -> Sweep:
    """Check ``spec`` and expand it into runs. Raises a DwatuneError (one line) for any of the
    mistakes in this module's docstring, before anything runs. ``before_open`` is called once
    the cheap checks passed, before the recordings are opened (the CLI starts the workers
    then, so that they start up while the recordings are checked)."""
    from dwatune.planners.base import load_planner
    from dwatune.profiles import resolve_profile

    if not spec.planners:
        raise UsageError("no planner: give --planner NAME (or planner: in the --config file)")
    if not spec.recordings and not spec.scenarios:
        raise UsageError("no recordings: give one or more recordings (or recordings: in --config)")
    if spec.recordings and spec.scenarios:
        raise UsageError("give recordings or --scenarios, not both: their metrics differ")
    if spec.scenarios and spec.objective == DEFAULT_OBJECTIVE:
        spec = replace(spec, objective=scenario_inputs.OBJECTIVE)
    axes = [parse_axis(text) for text in spec.grid]
    seen = [a.key for a in axes]
    if len(set(seen)) != len(seen):
        dup = next(k for k in seen if seen.count(k) > 1)
        msg = f"--grid {dup}: given twice"
        raise UsageError(msg)
    bases = {}
    names: dict[str, set[str]] = {}
    for p in spec.planners:
        cls = load_planner(p.name)
        bases[p.name] = resolve_profile(cls.Params, p.profiles, spec.sets)
        names[p.name] = {e.name for e in bases[p.name].entries}
    every = sorted(set().union(*names.values()))
    for a in axes:
        if not any(a.key in n for n in names.values()):
            planners = ", ".join(p.name for p in spec.planners)
            msg = f"--grid {a.key}: no such parameter of {planners}{_nearest(a.key, every)}"
            raise UsageError(msg)
    configs: list[dict[str, Any]] = []
    runs: list[tuple[int, PlannerChoice, tuple[str, ...], dict[str, Any], Profile[Any]]] = []
    for p in spec.planners:
        mine = [a for a in axes if a.key in names[p.name]]
        for values in configurations(mine, spec.zip, spec.random, spec.seed):
            sets = (*spec.sets, *(f"{k}={set_value(v)}" for k, v in values.items()))
            try:
                profile = bases[p.name].with_values(values, source="--grid")
            except DwatuneError as err:
                shown = ", ".join(f"{k}={v}" for k, v in values.items())
                msg = f"configuration {shown}: {err}"
                raise UsageError(msg) from err
            for key, value in values.items():
                _check_value(key, value, profile.entry(key))
            runs.append((len(configs), p, sets, values, profile))
            configs.append({"config": len(configs), "planner": p.name, **values})
    # Opened last: the checks above are cheap, opening a recording is not.
    if before_open is not None:
        before_open()
    worlds: list[scenario_inputs.Target] = []
    if spec.scenarios:
        worlds = scenario_inputs.targets(spec.scenarios, spec.scenario_runs)
        recordings = [(t.paths, t.name) for t in worlds]
    else:
        recordings = _unique([_open(paths, spec) for paths in spec.recordings])
    tasks = [
        Task(
            config,
            p.name,
            p.profiles,
            sets,
            paths,
            name,
            spec.options,
            values,
            index,
            profile=profile,
            scenario=worlds[index].world if spec.scenarios else None,
        )
        for config, p, sets, values, profile in runs
        for index, (paths, name) in enumerate(recordings)
    ]
    definition = spec.definition()
    files = [
        [f.as_dict() for f in RecordingFiles([Path(f) for f in paths]).files]
        for paths, _ in recordings
    ]
    fingerprint = hashlib.sha256(
        json.dumps(
            {"definition": definition, "files": [[f["sha256"] for f in r] for r in files]},
            sort_keys=True,
        ).encode()
    ).hexdigest()
    manifest = {
        "dwatune_version": __version__,
        "command_line": list(sys.argv if argv is None else argv),
        "definition": definition,
        "fingerprint": fingerprint,
        "axes": [{"key": a.key, "spec": a.spec, "random": a.random} for a in axes],
        "runs": len(tasks),
        "configurations": configs,
        "recordings": [
            {"name": name, "paths": list(paths), "files": f}
            for (paths, name), f in zip(recordings, files, strict=True)
        ],
        "profiles": {name: profile_dict(profile) for name, profile in bases.items()},
    }
    if spec.scenarios:
        manifest["sensitivity_metrics"] = list(scenario_inputs.SENSITIVITY)
        manifest["pareto_pairs"] = [list(pair) for pair in scenario_inputs.PARETO]
    return Sweep(
        spec,
        tuple(axes),
        tuple(configs),
        tuple(tasks),
        tuple(name for _, name in recordings),
        manifest,
    )


def _unique(recordings: list[tuple[tuple[str, ...], str]]) -> list[tuple[tuple[str, ...], str]]:
    """The recordings with names made unique (a second ``run.bag`` becomes ``run.bag#2``)."""
    out = []
    for i, (paths, name) in enumerate(recordings):
        n = sum(1 for _, other in recordings[:i] if other == name)
        out.append((paths, f"{name}#{n + 1}" if n else name))
    return out


def _open(paths: tuple[str, ...], spec: SweepSpec) -> tuple[tuple[str, ...], str]:
    first = spec.planners[0]
    name = recording_name(paths, first.name, first.profiles, spec.sets, spec.options)
    return paths, name
