"""Scenario files: the shipped ones regenerate byte for byte, bad files are named one-line
errors, and `dwatune scenarios` prints a whole table and writes its CSV, JSON and pictures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.simulate.scenario_worlds import DOOR_WIDTHS, generate
from dwatune.simulate.scenarios import ScenarioError, find_scenarios, load_scenario
from dwatune.simulate.world import load_map

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "recordings" / "scenarios"


def cli(*args: object, columns: str | None = None) -> object:
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": columns})


def test_the_shipped_scenarios_are_what_generate_writes(tmp_path: Path) -> None:
    written = generate(tmp_path)
    assert [p.parent.name for p in written] == ["door", "wall_behind", "local_minimum", "diagonal"]
    ours = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    shipped = sorted(p.relative_to(SHIPPED) for p in SHIPPED.rglob("*") if p.is_file())
    assert ours == shipped
    for rel in ours:
        if rel.suffix == ".png":  # compared as pixels: zlib's bytes may change across versions
            a, b = Image.open(tmp_path / rel), Image.open(SHIPPED / rel)
            assert a.mode == b.mode == "L"
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
        else:
            assert (tmp_path / rel).read_bytes() == (SHIPPED / rel).read_bytes(), rel
    # A second run writes the same bytes.
    again = tmp_path / "again"
    generate(again)
    for rel in ours:
        assert (again / rel).read_bytes() == (tmp_path / rel).read_bytes(), rel


def test_the_door_maps_have_doors_of_their_width() -> None:
    sc = load_scenario(SHIPPED / "door")
    assert [w.door_width for w in sc.worlds] == list(DOOR_WIDTHS)
    assert DOOR_WIDTHS[0] >= 0.793 + 0.05
    assert DOOR_WIDTHS[-1] >= 1.245 + 0.1
    for w in sc.worlds:
        grid = load_map(w.map)
        column = grid.data[:, int((1.55 - grid.origin[0]) / grid.resolution)]
        free = np.flatnonzero(column[1:-1] == 0)
        # One opening, as wide as the label says (in whole cells).
        assert np.all(np.diff(free) == 1)
        assert free.size * grid.resolution == pytest.approx(w.door_width)


def test_find_scenarios_lists_the_four() -> None:
    names = [load_scenario(p).name for p in find_scenarios(SHIPPED)]
    assert names == ["diagonal", "door", "local_minimum", "wall_behind"]
    assert find_scenarios(SHIPPED / "door") == [SHIPPED / "door" / "scenario.yaml"]


def _scenario(tmp_path: Path, **changes: object) -> Path:
    """The shipped diagonal scenario copied to tmp_path with ``changes`` to its fields."""
    folder = tmp_path / "diag"
    folder.mkdir(exist_ok=True)
    doc = yaml.safe_load((SHIPPED / "diagonal" / "scenario.yaml").read_text())
    for name in ("map.yaml", "map.png"):
        (folder / name).write_bytes((SHIPPED / "diagonal" / name).read_bytes())
    for run in doc["runs"]:
        run["profiles"] = [str((SHIPPED / "diagonal" / p).resolve()) for p in run["profiles"]]
    doc.update(changes)
    (folder / "scenario.yaml").write_text(yaml.safe_dump(doc))
    return folder


@pytest.mark.parametrize(
    ("changes", "named"),
    [
        ({"measure": "fastest"}, "measure: expected one of"),
        ({"start": [0, 0]}, "start: expected a list of 3 numbers"),
        ({"goal": "far"}, "goal: expected a list of 2 numbers or 3 numbers"),
        ({"timeout": -1}, "timeout: expected a positive number"),
        ({"worlds": [{"label": "room"}]}, "worlds[0].map: expected a non-empty string"),
        ({"worlds": [{"label": "room", "map": "nowhere.yaml"}]}, "worlds[0].map: no such map"),
        ({"runs": [{"label": "a", "planner": "dwa", "profiles": ["no.yaml"]}]},
         "runs[0].profiles: no such profile"),
        ({"runs": [{"label": "a", "planner": "dwa", "profiles": [], "set": ["x"]}]},
         "runs[0].set: expected a list of KEY=VALUE"),
        ({"picture": "garden"}, "picture: names no world"),
        ({"name": None}, "name: expected a non-empty string"),
    ],
)  # fmt: skip
def test_a_bad_field_is_named(tmp_path: Path, changes: dict[str, object], named: str) -> None:
    folder = _scenario(tmp_path, **changes)
    with pytest.raises(ScenarioError, match=None) as err:
        load_scenario(folder)
    assert named in str(err.value)
    assert str(folder / "scenario.yaml") in str(err.value)
    result = cli("scenarios", folder, "--out", tmp_path / "out")
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert named in lines[0], result.stderr
    assert "Traceback" not in result.output


def test_missing_and_unparsable_files_are_one_line(tmp_path: Path) -> None:
    result = cli("scenarios", tmp_path / "none")
    assert result.exit_code == 2
    assert "no such scenario folder" in result.stderr
    (tmp_path / "empty").mkdir()
    result = cli("scenarios", tmp_path / "empty")
    assert result.exit_code == 2
    assert "no scenario.yaml" in result.stderr
    bad = tmp_path / "bad" / "scenario.yaml"
    bad.parent.mkdir()
    bad.write_text("name: [unclosed\n")
    result = cli("scenarios", bad.parent)
    assert result.exit_code == 2
    assert "not a scenario file" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    # A map that names a missing image: the map's error, one line.
    folder = _scenario(tmp_path)
    (folder / "map.png").unlink()
    result = cli("scenarios", folder, "--out", tmp_path / "out")
    assert result.exit_code == 2
    assert "no such map image" in result.stderr


@pytest.mark.parametrize(("columns", "markdown"), [(None, False), ("40", False), ("40", True)])
def test_the_command_prints_a_whole_table_and_writes_the_files(
    tmp_path: Path, columns: str | None, markdown: bool
) -> None:
    # The diagonal scenario cut to 2 simulated seconds and the ellipse run: a fast real run.
    folder = _scenario(tmp_path, timeout=2.0)
    out = tmp_path / "out"
    flags = ["--markdown"] if markdown else []
    result = cli("scenarios", folder, "--out", out, "--run", "revisited-dwa, ellipse", *flags,
                 columns=columns)  # fmt: skip
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert "…" not in text
    if markdown:
        lines = text.splitlines()
        assert lines[0].startswith("| scenario | world | run | outcome |")
        assert lines[2].startswith("| diagonal | room | revisited-dwa, ellipse | timed_out |")
        assert "| scenario | run | what it really does |" in lines
    row = next(
        line
        for line in text.splitlines()
        if "revisited-dwa, ellipse" in line and "timed_out" in line
    )
    assert "diagonal" in row
    assert "room" in row
    assert any("max speed" in line and "(vx/MAX_Vx)^2" in line for line in text.splitlines())
    frame = pd.read_csv(out / "results.csv")
    assert list(frame["run"]) == ["revisited-dwa, ellipse"]
    assert frame.loc[0, "status"] == "timed_out"
    assert frame.loc[0, "max_ellipse"] <= 1.0 + 1e-9
    doc = json.loads((out / "results.json").read_text())
    assert doc["findings"][0]["scenario"] == "diagonal"
    picture = out / "scenario_diagonal.png"
    assert doc["pictures"] == [str(picture)]
    with Image.open(picture) as img:
        assert img.format == "PNG"
        assert img.size[0] > 300
        colours = np.unique(np.asarray(img.convert("RGB")).reshape(-1, 3), axis=0)
        assert colours.shape[0] > 5
    # Each run is a simulation folder that plot-run draws.
    runs = list((out / "runs").rglob("trace.parquet"))
    assert len(runs) == 1
    drawn = cli("plot-run", runs[0].parent, "--out", tmp_path / "run.png")
    assert drawn.exit_code == 0, drawn.output
    assert (tmp_path / "run.png").stat().st_size > 10_000
