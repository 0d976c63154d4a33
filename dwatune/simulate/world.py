"""Worlds: occupancy grids, read from ROS map_server maps (``map.yaml`` + PGM/PNG).

A map follows map_server's ``image_loader.cpp`` (ros-planning/navigation noetic): the mean of a
pixel's channels (the alpha channel counted in ``trinary`` mode, left out otherwise), inverted
with ``negate``, becomes ``occ = (255 - mean) / 255``; ``occ > occupied_thresh`` is 100,
``occ < free_thresh`` is 0, and in between is -1 in ``trinary`` mode (and wherever the alpha
byte, the last channel of a multi-channel image, is 0), else ``1 + 98 * ratio`` in ``scale``
mode; ``raw`` keeps the (negated) mean as a byte. The image's top row is the map's last row.

The grid has its own frame, the pose ``origin`` of cell (0, 0)'s corner in the map frame (the
yaw included, which most of ROS ignores); cell ``(i, j)`` covers ``[i res, (i + 1) res) x
[j res, (j + 1) res)`` there. The robot, the laser and the planners work in the map frame;
:meth:`OccupancyMap.to_grid` moves poses into the grid frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from dwatune.errors import DwatuneError
from dwatune.geometry import compose, inverse
from dwatune.types import F64, Cost, Costmap

MapMode = Literal["trinary", "scale", "raw"]
OCCUPIED = 100
"""A cell at or above this value is an obstacle (costmap_2d's static layer's default
``lethal_cost_threshold``): the laser stops there and the footprint may not overlap it."""


class MapError(DwatuneError):
    """A map file or its image is missing, does not parse, or says something impossible."""


@dataclass(frozen=True, slots=True, eq=False)
class OccupancyMap:
    """An occupancy grid: int8 ``data`` (rows, cols) of -1 (unknown) or 0..100, row 0 at the
    grid frame's y = 0; ``origin`` the grid frame in the map frame ``[x, y, yaw]``."""

    data: NDArray[np.int8]
    resolution: float
    origin: F64
    source: str = ""

    def __post_init__(self) -> None:
        if self.data.ndim != 2 or self.data.dtype != np.int8 or self.data.size == 0:
            msg = f"map data must be a non-empty int8 (rows, cols) array, got {self.data.shape}"
            raise ValueError(msg)
        if not (math.isfinite(self.resolution) and self.resolution > 0.0):
            msg = f"map resolution must be positive, got {self.resolution}"
            raise ValueError(msg)
        if self.origin.shape != (3,) or not np.all(np.isfinite(self.origin)):
            msg = f"map origin must be 3 finite numbers [x, y, yaw], got {self.origin!r}"
            raise ValueError(msg)

    @property
    def width(self) -> int:
        """Cells along the grid's x."""
        return int(self.data.shape[1])

    @property
    def height(self) -> int:
        """Cells along the grid's y."""
        return int(self.data.shape[0])

    @property
    def occupied(self) -> NDArray[np.bool_]:
        """True where a cell is an obstacle (value >= :data:`OCCUPIED`)."""
        return self.data >= OCCUPIED

    def to_grid(self, pose: ArrayLike) -> F64:
        """``pose`` (``[x, y, yaw]`` or ``[x, y]`` in the map frame, or an (n, 3) or (n, 2)
        array of them) in the grid frame; a pose without yaw has yaw 0."""
        p = np.asarray(pose, dtype=np.float64)
        if p.shape[-1] == 2:
            p = np.concatenate([p, np.zeros((*p.shape[:-1], 1))], axis=-1)
        return compose(inverse(self.origin), p)

    def from_grid(self, pose: ArrayLike) -> F64:
        """``pose`` (``[x, y, yaw]`` in the grid frame) in the map frame."""
        return compose(self.origin, np.asarray(pose, dtype=np.float64))

    def cell_of(self, pose: ArrayLike) -> tuple[int, int] | None:
        """``(col, row)`` of the cell holding ``pose`` (map frame), or None off the map."""
        g = self.to_grid(pose)
        i, j = math.floor(g[0] / self.resolution), math.floor(g[1] / self.resolution)
        if 0 <= i < self.width and 0 <= j < self.height:
            return i, j
        return None

    def static_costs(self) -> Costmap:
        """The grid as costmap_2d's static layer reads it (``track_unknown_space`` and
        ``trinary_costmap`` true, its defaults): -1 unknown (255), >= 100 lethal, else free;
        a Costmap in the grid frame."""
        cost = np.zeros(self.data.shape, dtype=np.uint8)
        cost[self.data == -1] = Cost.UNKNOWN
        cost[self.occupied] = Cost.LETHAL
        return Costmap(cost, self.resolution, 0.0, 0.0, "map")


def _need(doc: dict[str, Any], key: str, path: Path) -> Any:
    if key not in doc or doc[key] is None:
        msg = f"{path}: the map has no {key!r} (map_server needs image, resolution, origin,"
        msg += " negate, occupied_thresh and free_thresh)"
        raise MapError(msg)
    return doc[key]


def _number(doc: dict[str, Any], key: str, path: Path) -> float:
    value = _need(doc, key, path)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        msg = f"{path}: {key} must be a number, found {value!r}"
        raise MapError(msg)
    return float(value)


def load_map(path: Path | str) -> OccupancyMap:
    """Read a map_server ``map.yaml`` and its image (a path relative to the yaml's folder).

    Raises MapError (one line, naming the file and the key) for a missing or unparsable file,
    a missing or invalid key, an unknown ``mode`` or an unreadable image.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        msg = f"{path}: no such map file"
        raise MapError(msg) from err
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        msg = f"{path}: not a map_server map.yaml ({first})"
        raise MapError(msg) from err
    if not isinstance(doc, dict):
        msg = f"{path}: not a map_server map.yaml (expected a mapping, found {type(doc).__name__})"
        raise MapError(msg)
    resolution = _number(doc, "resolution", path)
    if resolution <= 0.0:
        msg = f"{path}: resolution must be positive, found {resolution}"
        raise MapError(msg)
    origin = _need(doc, "origin", path)
    if not (
        isinstance(origin, list)
        and len(origin) == 3
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in origin)
    ):
        msg = f"{path}: origin must be [x, y, yaw], found {origin!r}"
        raise MapError(msg)
    negate = _need(doc, "negate", path)
    if isinstance(negate, bool):
        negate = int(negate)
    if not isinstance(negate, int):
        msg = f"{path}: negate must be 0 or 1, found {negate!r}"
        raise MapError(msg)
    occ_th = _number(doc, "occupied_thresh", path)
    free_th = _number(doc, "free_thresh", path)
    mode = str(doc.get("mode", "trinary"))
    if mode not in ("trinary", "scale", "raw"):
        msg = f"{path}: mode must be trinary, scale or raw, found {mode!r}"
        raise MapError(msg)
    image = Path(str(_need(doc, "image", path)))
    if not image.is_absolute():
        image = path.parent / image
    try:
        channels, has_alpha = read_image(image)
    except MapError as err:
        msg = f"{path}: {err}"
        raise MapError(msg) from err
    data = occupancy_from_pixels(channels, has_alpha, bool(negate), occ_th, free_th, mode)  # type: ignore[arg-type]
    return OccupancyMap(data, resolution, np.asarray(origin, dtype=np.float64), str(path))


def read_image(path: Path) -> tuple[NDArray[np.uint8], bool]:
    """The pixels (rows, cols, channels) of an image as SDL_image hands them to map_server,
    top row first, and whether the last channel is alpha. Palette images give their indices
    (SDL's 8-bit surface), grey with alpha becomes RGBA, other modes 8-bit grey or RGB."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as img:
            if img.mode in ("L", "P"):
                pixels = np.asarray(img)[..., None]
                alpha = False
            elif img.mode in ("RGBA", "LA", "PA"):
                pixels, alpha = np.asarray(img.convert("RGBA")), True
            elif img.mode == "RGB":
                pixels, alpha = np.asarray(img), False
            elif img.mode == "1":
                pixels, alpha = np.asarray(img.convert("L"))[..., None], False
            else:
                pixels, alpha = np.asarray(img.convert("RGB")), False
    except FileNotFoundError as err:
        msg = f"{path}: no such map image"
        raise MapError(msg) from err
    except (OSError, UnidentifiedImageError, ValueError) as err:
        msg = f"{path}: cannot read the map image ({err})"
        raise MapError(msg) from err
    return np.ascontiguousarray(pixels, dtype=np.uint8), alpha


def occupancy_from_pixels(
    pixels: NDArray[np.uint8],
    has_alpha: bool,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
    mode: MapMode = "trinary",
) -> NDArray[np.int8]:
    """map_server's pixel rule (module docstring) on ``pixels`` (rows, cols, channels), top
    row first; returns the int8 grid with row 0 at the bottom."""
    n = pixels.shape[2]
    used = n if (mode == "trinary" or not has_alpha) else n - 1
    mean = pixels[..., :used].astype(np.int64).sum(axis=2) / float(used)
    alpha = np.ones(mean.shape) if n == 1 else pixels[..., n - 1].astype(np.float64)
    if negate:
        mean = 255.0 - mean
    if mode == "raw":
        out = mean.astype(np.uint8).view(np.int8)
    else:
        occ = (255.0 - mean) / 255.0
        ratio = (
            (occ - free_thresh) / (occupied_thresh - free_thresh)
            if occupied_thresh != free_thresh
            else np.zeros_like(occ)
        )
        scaled = (1.0 + 98.0 * ratio).astype(np.int64).astype(np.uint8).view(np.int8)
        unknown = (mode == "trinary") | (alpha < 1.0)
        out = np.where(unknown, np.int8(-1), scaled)
        out = np.where(occ < free_thresh, np.int8(0), out)
        out = np.where(occ > occupied_thresh, np.int8(OCCUPIED), out).astype(np.int8)
    return np.ascontiguousarray(out[::-1])
