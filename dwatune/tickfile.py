"""One planning cycle from a file of inputs (planners.md section 10): no recording needed.

The file gives the local costmap (a raw uint8 file, a ``.npy`` array or a ``.pgm`` image), the
footprint, the pose, the odometry velocity, the plan, the control rate and parameter overrides in
move_base layout. :func:`load_tick_file` turns it into a :class:`TickFile`; the planner's
parameters are resolved by the profile loader with the file's values as one layer.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dwatune.errors import ProfileError
from dwatune.planners.base import build_planner, load_planner
from dwatune.profiles import Profile, resolve_profile
from dwatune.types import F64, Costmap, Decision, PlannerInput

# Top-level keys of a tick file that are robot or costmap parameters, passed to the profile loader.
_PROFILE_KEYS = ("footprint", "robot_radius", "footprint_padding", "controller_frequency")
_KNOWN = {"costmap", "pose", "velocity", "plan", "params", "time_ns", *_PROFILE_KEYS}


@dataclass(frozen=True, slots=True)
class TickFile:
    """A tick file's inputs: the planner input and the parameters to merge (move_base layout)."""

    path: Path
    input: PlannerInput
    params: dict[str, Any]


def _fail(path: Path, what: str) -> ProfileError:
    return ProfileError(f"{path}: {what}")


def _vector(path: Path, doc: Mapping[str, Any], key: str, default: list[float] | None) -> F64:
    raw = doc.get(key, default)
    if raw is None:
        raise _fail(path, f"'{key}' is missing; expected [x, y, yaw]")
    try:
        arr = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as err:
        msg = f"{path}: '{key}' must be 3 numbers, got {raw!r}"
        raise ProfileError(msg) from err
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise _fail(path, f"'{key}' must be 3 finite numbers, got {raw!r}")
    return arr


def _plan(path: Path, raw: Any) -> F64 | None:
    if raw is None:
        return None
    try:
        pts = [list(map(float, p)) for p in raw]
    except (TypeError, ValueError) as err:
        msg = f"{path}: 'plan' must be a list of [x, y] or [x, y, yaw], got {raw!r}"
        raise ProfileError(msg) from err
    if not pts:
        return None
    if any(len(p) not in (2, 3) for p in pts):
        raise _fail(path, "'plan' points must be [x, y] or [x, y, yaw]")
    out = np.zeros((len(pts), 3))
    for i, p in enumerate(pts):
        out[i, : len(p)] = p
    if not np.all(np.isfinite(out)):
        raise _fail(path, "'plan' has a non-finite coordinate")
    return out


def _grid_file(path: Path, file: Path, size_x: int | None, size_y: int | None) -> np.ndarray:
    if not file.exists():
        raise _fail(path, f"costmap file {file} does not exist")
    suffix = file.suffix.lower()
    if suffix == ".npy":
        try:
            arr = np.load(file, allow_pickle=False)
        except (OSError, ValueError) as err:
            msg = f"{path}: cannot read costmap {file}: {err}"
            raise ProfileError(msg) from err
        if arr.ndim != 2:
            raise _fail(path, f"costmap {file} must be 2-D (size_y, size_x), got {arr.shape}")
        if arr.size and (arr.min() < 0 or arr.max() > 255):
            raise _fail(path, f"costmap {file} has values outside 0..255")
        return np.ascontiguousarray(arr, dtype=np.uint8)
    if suffix == ".pgm":
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(file) as img:
                arr = np.asarray(img.convert("L"), dtype=np.uint8)
        except (OSError, UnidentifiedImageError) as err:
            msg = f"{path}: cannot read costmap image {file}: {err}"
            raise ProfileError(msg) from err
        # An image's first row is its top, i.e. the highest y (as map_server reads maps).
        return np.ascontiguousarray(arr[::-1])
    if size_x is None or size_y is None:
        raise _fail(path, f"a raw costmap file ({file}) needs costmap.size_x and size_y")
    data = np.fromfile(file, dtype=np.uint8)
    if data.size != size_x * size_y:
        raise _fail(
            path,
            f"costmap {file} has {data.size} bytes, expected size_x * size_y = {size_x * size_y}",
        )
    return data.reshape(size_y, size_x)


def _costmap(path: Path, raw: Any) -> Costmap:
    if not isinstance(raw, Mapping):
        raise _fail(path, "'costmap' must be a mapping with file, resolution and origin")
    try:
        res = float(raw["resolution"])
        ox, oy = (float(v) for v in raw.get("origin", [0.0, 0.0])[:2])
        size_x = int(raw["size_x"]) if "size_x" in raw else None
        size_y = int(raw["size_y"]) if "size_y" in raw else None
        file = Path(str(raw["file"]))
    except KeyError as err:
        msg = f"{path}: costmap.{err.args[0]} is missing"
        raise ProfileError(msg) from err
    except (TypeError, ValueError) as err:
        msg = f"{path}: bad costmap entry ({err})"
        raise ProfileError(msg) from err
    if not file.is_absolute():
        file = path.parent / file
    data = _grid_file(path, file, size_x, size_y)
    if (size_x is not None and data.shape[1] != size_x) or (
        size_y is not None and data.shape[0] != size_y
    ):
        raise _fail(
            path,
            f"costmap {file} is {data.shape[1]} x {data.shape[0]} cells, "
            f"the file says {size_x} x {size_y}",
        )
    if not (res > 0.0 and np.isfinite(res)):
        raise _fail(path, f"costmap.resolution must be positive, got {res}")
    return Costmap(data, res, ox, oy, str(raw.get("frame_id", "odom")))


def load_tick_file(path: Path) -> TickFile:
    """Read a tick file. Raises ProfileError naming the file and key for anything malformed."""
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as err:
        msg = f"cannot read tick file {path}: {err.strerror or err}"
        raise ProfileError(msg) from err
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        msg = f"{path}{where}: not valid YAML ({getattr(err, 'problem', None) or err})"
        raise ProfileError(msg) from err
    if not isinstance(doc, Mapping):
        raise _fail(path, "a tick file must be a mapping (costmap, pose, velocity, plan, ...)")
    unknown = sorted(set(doc) - _KNOWN)
    if unknown:
        raise _fail(
            path,
            f"unknown key(s) {', '.join(map(str, unknown))}; known: {', '.join(sorted(_KNOWN))}",
        )
    if "costmap" not in doc:
        raise _fail(path, "'costmap' is missing")
    costmap = _costmap(path, doc["costmap"])
    params = doc.get("params") or {}
    if not isinstance(params, Mapping):
        raise _fail(path, "'params' must be a mapping in move_base layout")
    merged: dict[str, Any] = dict(params)
    merged.update({k: doc[k] for k in _PROFILE_KEYS if k in doc})
    inp = PlannerInput(
        costmap=costmap,
        pose=_vector(path, doc, "pose", None),
        velocity=_vector(path, doc, "velocity", [0.0, 0.0, 0.0]),
        plan=_plan(path, doc.get("plan")),
        time_ns=int(doc.get("time_ns", 0)),
        reset_costmap=functools.partial(_cleared, costmap),
    )
    return TickFile(path, inp, merged)


def _cleared(costmap: Costmap) -> Costmap:
    """A reset of the tick's costmap (eband's setPlan retry): every cell free, for the rest of
    this one cycle; the next tick file carries the costmap rebuilt from the scans."""
    zeros = np.zeros_like(costmap.data)
    return Costmap(zeros, costmap.resolution, costmap.origin_x, costmap.origin_y, costmap.frame_id)


def run_tick(
    tick: TickFile,
    planner: str,
    profiles: Sequence[Path] = (),
    sets: Sequence[str] = (),
    state: Mapping[str, Any] | None = None,
    keep_rollouts: bool = False,
) -> tuple[Decision, dict[str, Any], Profile[Any]]:
    """Run one planning cycle of ``planner`` on ``tick``.

    Parameters merge as defaults < ``profiles`` in order < the tick file's own < ``sets``. The
    planner starts fresh, or from ``state`` (what a previous call returned). Returns the
    decision, the planner's state after it, and the resolved profile.
    """
    cls = load_planner(planner)
    profile = resolve_profile(
        cls.Params, profiles, sets, inline=tick.params, inline_name=str(tick.path)
    )
    config = profile.config()
    instance = build_planner(cls, config, keep_rollouts)
    if state is not None:
        instance.set_state(dict(state))
    decision = instance.plan(tick.input)
    return decision, instance.get_state(), profile
