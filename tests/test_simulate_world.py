"""Worlds: map_server maps read as image_loader.cpp reads them, and their errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from dwatune.simulate.world import MapError, OccupancyMap, load_map

BARN = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "barn"
if not BARN.is_dir():
    BARN = Path("/work/shared/benchmarks/barn")


def write_map(folder: Path, image: Image.Image, name: str = "map.png", **keys: object) -> Path:
    image.save(folder / name)
    doc = {
        "image": name,
        "resolution": 0.1,
        "origin": [1.0, -2.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    doc.update(keys)
    path = folder / "map.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


GREYS = np.array([[0, 100, 128, 200], [254, 255, 180, 30]], dtype=np.uint8)  # top row first


def test_trinary_thresholds_and_row_order(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, Image.fromarray(GREYS, "L"), "map.pgm"))
    # Row 0 is the image's bottom row. occ = (255 - grey) / 255: 254 -> 0.004 (free),
    # 180 -> 0.29 (unknown), 30 -> 0.88 (100); 0 -> 1.0 (100), 100 -> 0.61, 200 -> 0.22.
    assert m.data.tolist() == [[0, 0, -1, 100], [100, -1, -1, -1]]
    assert m.resolution == 0.1
    np.testing.assert_array_equal(m.origin, [1.0, -2.0, 0.0])


def test_negate_and_scale(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, Image.fromarray(GREYS, "L"), negate=1, mode="scale"))
    # negate: occ = grey / 255; 100 -> 0.392, scaled 1 + 98 (0.392 - 0.196) / 0.454 = 43.3;
    # 128 -> 0.502: 67.1; 180 -> 0.706 and above: occupied; 30 -> 0.118: free.
    assert m.data.tolist() == [[100, 100, 100, 0], [0, 43, 67, 100]]


def test_raw_keeps_the_mean_as_a_byte(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, Image.fromarray(GREYS, "L"), mode="raw"))
    assert m.data.view(np.uint8).tolist() == [[254, 255, 180, 30], [0, 100, 128, 200]]


def test_alpha_in_scale_mode_is_unknown_where_transparent(tmp_path: Path) -> None:
    rgba = np.zeros((1, 3, 4), dtype=np.uint8)
    rgba[0, :, :3] = 150  # occ 0.41: between the thresholds
    rgba[0, :, 3] = [255, 0, 255]
    rgba[0, 2, :3] = [255, 255, 0]  # mean 170 over RGB
    m = load_map(write_map(tmp_path, Image.fromarray(rgba, "RGBA"), mode="scale"))
    ratio = ((255 - 150) / 255 - 0.196) / (0.65 - 0.196)
    assert m.data.tolist() == [
        [int(1 + 98 * ratio), -1, int(1 + 98 * (((255 - 170) / 255 - 0.196) / 0.454))]
    ]
    # trinary mode averages the alpha channel in: (150 * 3 + 0) / 4 = 112.5 -> occ 0.56.
    t = load_map(write_map(tmp_path, Image.fromarray(rgba, "RGBA"), mode="trinary"))
    assert t.data.tolist() == [[-1, -1, -1]]


def test_origin_yaw_moves_cells(tmp_path: Path) -> None:
    img = np.full((10, 20), 255, dtype=np.uint8)
    img[9, 0] = 0  # bottom-left cell occupied
    m = load_map(write_map(tmp_path, Image.fromarray(img, "L"), origin=[1.0, 2.0, math.pi / 2]))
    assert m.data[0, 0] == 100
    # The grid's x axis points along the map's y: cell (3, 0) is at map (1 - 0.05, 2.35).
    assert m.cell_of([0.95, 2.35]) == (3, 0)
    assert m.cell_of([1.05, 2.35]) is None
    np.testing.assert_allclose(m.from_grid(m.to_grid([0.3, 2.9, 0.2])), [0.3, 2.9, 0.2])
    # Many poses at once (the collision check's steps between two ticks): each as alone.
    poses = np.column_stack([np.linspace(0.0, 1.0, 7), np.linspace(2.0, 3.0, 7), np.zeros(7)])
    poses[:, 2] = np.linspace(-3.0, 3.0, 7)
    many = m.to_grid(poses)
    assert many.shape == (7, 3)
    np.testing.assert_allclose(many, [m.to_grid(p) for p in poses], atol=1e-12)
    np.testing.assert_allclose(m.to_grid(poses[:, :2]), [m.to_grid(p[:2]) for p in poses])


GOOD = {
    "image": "map.png",
    "resolution": 0.1,
    "origin": [0, 0, 0],
    "negate": 0,
    "occupied_thresh": 0.65,
    "free_thresh": 0.1,
}


def _doc(**change: object) -> str:
    doc = {k: v for k, v in {**GOOD, **change}.items() if v is not None}
    return yaml.safe_dump(doc)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("image: [unclosed", "not a map_server map.yaml"),
        ("- a list", "expected a mapping"),
        (_doc(free_thresh=None), "no 'free_thresh'"),
        (_doc(resolution=-1), "resolution must be positive"),
        (_doc(origin=[0, 0]), r"origin must be \[x, y, yaw\]"),
        (_doc(negate="yes"), "negate must be 0 or 1"),
        (_doc(mode="fancy"), "mode must be trinary, scale or raw"),
        (_doc(image="gone.png"), "no such map image"),
    ],
)
def test_bad_maps_are_one_line_errors(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "map.yaml"
    path.write_text(text)
    with pytest.raises(MapError, match=match) as err:
        load_map(path)
    assert "\n" not in str(err.value)
    assert str(path) in str(err.value)


def test_missing_map_and_unreadable_image(tmp_path: Path) -> None:
    with pytest.raises(MapError, match="no such map file"):
        load_map(tmp_path / "none.yaml")
    path = write_map(tmp_path, Image.new("L", (2, 2)))
    (tmp_path / "map.png").write_bytes(b"not an image")
    with pytest.raises(MapError, match="cannot read the map image"):
        load_map(path)


def test_occupancy_map_checks_its_arrays() -> None:
    with pytest.raises(ValueError, match="int8"):
        OccupancyMap(np.zeros((2, 2), np.uint8), 0.1, np.zeros(3))
    with pytest.raises(ValueError, match="resolution"):
        OccupancyMap(np.zeros((2, 2), np.int8), 0.0, np.zeros(3))


@pytest.mark.skipif(not BARN.is_dir(), reason=f"the BARN worlds are not at {BARN}")
def test_barn_worlds_load_with_start_and_goal_free() -> None:
    scenarios = yaml.safe_load((BARN / "scenarios.yaml").read_text())["worlds"]
    assert len(scenarios) == 300
    for sc in scenarios:
        m = load_map(BARN / sc["map"])
        assert m.data.shape == (320, 150)
        assert set(np.unique(m.data).tolist()) <= {0, 100}
        for point in (sc["start"], sc["goal"]):
            cell = m.cell_of(point)
            assert cell is not None
            assert not m.occupied[cell[1], cell[0]], (sc["name"], point)
