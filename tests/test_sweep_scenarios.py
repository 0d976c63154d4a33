"""``dwatune sweep --scenarios barn:DIR``: configurations over BARN-layout worlds in closed loop,
ranked by the benchmark's score, resumable; and ``bench barn`` as a sweep of one configuration.
The worlds are a real BARN-layout folder written in tmp_path."""

from __future__ import annotations

import csv
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.plots.sweep import heatmap_table, plot_sweep
from dwatune.sweep import PlannerChoice, SweepSpec, plan_sweep, read_log, read_results, run_sweep
from dwatune.sweep.report import means_over
from dwatune.sweep.store import TIMING, read_manifest

ROOT = Path(__file__).resolve().parents[1]
PROFILES = [ROOT / "profiles" / "ridgeback_dwa.yaml", ROOT / "profiles" / "sim" / "ridgeback.yaml"]
PROFILE_ARGS = [a for p in PROFILES for a in ("--profile", str(p))]
VX, VT = "DWAPlannerROS.max_vel_x", "DWAPlannerROS.max_vel_trans"


def write_barn(folder: Path) -> Path:
    """Three worlds on one 8 m room (BARN's layout: map_server maps and scenarios.yaml)."""
    folder.mkdir(parents=True, exist_ok=True)
    img = np.full((160, 160), 255, dtype=np.uint8)
    img[0, :] = img[-1, :] = img[:, 0] = img[:, -1] = 0
    Image.fromarray(img, "L").save(folder / "room.pgm")
    (folder / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    (folder / "scenarios.yaml").write_text(
        "worlds:\n"
        "  - {name: east, map: room.yaml, start: [0.0, 2.0, 0.0], goal: [4.0, 2.0],"
        " path_length: 4.0}\n"
        "  - {name: north, map: room.yaml, start: [0.0, 0.0, 1.5708], goal: [0.0, 3.5],"
        " path_length: 3.5}\n"
        "  - {name: short, map: room.yaml, start: [0.0, 2.0, 0.0], goal: [1.6, 2.0],"
        " path_length: 1.6}\n"
    )
    return folder


def cli(*args: object) -> object:
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def barn_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_barn(tmp_path_factory.mktemp("barn"))


def test_a_grid_over_two_worlds_is_ranked_plotted_and_resumes(barn_dir, tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", "--scenarios", f"barn:{barn_dir}:0:2", "--planner", "dwa", *PROFILE_ARGS]
    args += ["--grid", f"{VX}=0.6,1.1", "--grid", f"{VT}=0.6,1.1", "--zip", "--jobs", 2]
    result = cli(*args, "--out", out)
    assert result.exit_code == 0, result.output
    assert "2 configurations x 2 worlds = 4 runs" in result.stdout
    results = read_results(out)
    assert len(results) == 4
    assert set(results["status"]) == {"ok"}
    assert set(results["outcome"]) == {"succeeded"}
    assert set(results["world"]) == {"east", "north"}
    slow, fast = (results[results[VX] == v] for v in (0.6, 1.1))
    # BARN's score: t_opt / clip(t, 2 t_opt, 8 t_opt), t_opt = path_length / 2 m/s.
    t_opt = slow["reference_length_m"] / 2.0
    expected = t_opt / np.clip(slow["time_s"], 2 * t_opt, 8 * t_opt)
    np.testing.assert_allclose(slow["barn_score"], expected)
    assert fast["barn_score"].mean() > slow["barn_score"].mean()
    # Ranked by the mean BARN score (higher is better): the fast configuration first.
    assert "objective: -barn_score, -succeeded, collided; lower is better" in result.stdout
    ranked = result.stdout.split("best configurations")[1].splitlines()
    first = ranked[3].split()
    assert first[:2] == ["1", str(int(fast["config"].iloc[0]))]
    assert "over 2 worlds" in result.stdout
    sensitivity = result.stdout.split("sensitivity (")[1].splitlines()
    assert sensitivity[1].split()[:3] == ["key", "barn_score", "succeeded"]
    # The heatmap's cells are the results' mean scores, means over the worlds.
    over = means_over(read_manifest(out))
    assert over == "worlds"
    fig = plot_sweep(results, VX, "barn_score", VT, best=int(fast["config"].iloc[0]), over=over)
    drawn = np.asarray(fig.axes[0].images[0].get_array())
    np.testing.assert_array_equal(drawn, heatmap_table(results, VX, VT, "barn_score").to_numpy())
    assert fig.axes[1].get_ylabel() == "barn_score (mean over worlds)"
    axes = ("--x", "max_vel_x", "--y", "max_vel_trans")
    plotted = cli("plot-sweep", out, *axes, "--metric", "barn_score", "--out", out / "score.png")
    assert plotted.exit_code == 0, plotted.output
    # With no --metric, a scenario sweep draws its first metric, the BARN score.
    default = cli("plot-sweep", out, *axes)
    assert default.exit_code == 0, default.output
    assert (out / "sweep.png").read_bytes() == (out / "score.png").read_bytes()
    # A lost part: --resume runs it alone, nothing twice.
    lost = sorted((out / "runs").glob("*.json"))[-1]
    lost.unlink()
    again = cli(*args, "--out", out, "--resume")
    assert again.exit_code == 0, again.output
    assert "1 runs done (0 failed, 3 skipped as done)" in again.stdout
    log = read_log(out)
    assert [line["run"] for line in log].count(lost.stem) == 2
    assert len(log) == 5
    assert len(read_results(out)) == 4


def test_a_dask_local_cluster_gives_the_local_processes_results(barn_dir, tmp_path):
    args = ["sweep", "--scenarios", f"barn:{barn_dir}:0:2", "--planner", "dwa", *PROFILE_ARGS]
    args += ["--grid", f"{VX}=1.1"]
    tables = []
    for name, executor in (("local", ("--jobs", 2)), ("dask", ("--scheduler", "local"))):
        result = cli(*args, *executor, "--out", tmp_path / name)
        assert result.exit_code == 0, result.output
        table = read_results(tmp_path / name)
        tables.append(table.drop(columns=[c for c in TIMING if c in table]))
    assert len(tables[0]) == 2
    pd.testing.assert_frame_equal(*tables)


def test_a_configuration_that_raises_is_an_error_row_and_the_sweep_goes_on(barn_dir, tmp_path):
    out = tmp_path / "failing"
    result = cli(
        "sweep", "--scenarios", f"barn:{barn_dir}:2", "--planner",
        "tests.plugins.failing:FailingPlanner", "--profile", PROFILES[1],
        "--grid", "FailingPlannerROS.fail_at=3,100000", "--set", "FailingPlannerROS.how=error",
        "--jobs", 1, "--out", out,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    table = read_results(out).set_index("FailingPlannerROS.fail_at")
    assert table.loc[3, "status"] == "error"
    assert "PlannerError: tick 3" in table.loc[3, "error"]
    assert table.loc[100000, "status"] == "ok"
    assert table.loc[100000, "outcome"] == "succeeded"
    assert "failed runs" in result.stdout
    ranked = result.stdout.split("best configurations")[1].splitlines()
    assert ranked[3].split()[:2] == ["1", str(int(table.loc[100000, "config"]))]


def test_a_killed_worker_costs_only_its_run(barn_dir, tmp_path):
    spec = SweepSpec(
        (PlannerChoice("dwa", tuple(str(p) for p in PROFILES)),),
        (),
        (f"{VX}=0.9:1.1:0.1",),
        scenarios=(f"barn:{barn_dir}:0",),
    )
    sweep = plan_sweep(spec)
    out = tmp_path / "kill"
    killed = []

    def kill_one_worker() -> None:
        while not list((out / "runs").glob("*.json")):
            time.sleep(0.01)
        # A worker of this sweep (the log names it), busy with its next run.
        pid = int(read_log(out)[0]["worker"].rsplit(":", 1)[1])
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    killer = threading.Thread(target=kill_one_worker, daemon=True)
    killer.start()
    outcome = run_sweep(sweep, out, jobs=2)
    killer.join(timeout=60)
    assert killed
    assert (outcome.ran, outcome.failed) == (3, 0)
    log = read_log(out)
    assert sorted(line["run"] for line in log) == sorted(t.run_id for t in sweep.tasks)
    assert set(read_results(out)["outcome"]) == {"succeeded"}


def test_bench_barn_keeps_its_runs_in_a_sweep_folder_and_resumes(barn_dir, tmp_path):
    out, table = tmp_path / "bench", tmp_path / "worlds.csv"
    args = ["bench", "barn", barn_dir, "--planner", "dwa", *PROFILE_ARGS, "--worlds", "0:3:2"]
    args += ["--out", out, "--csv", table]
    first = cli(*args)
    assert first.exit_code == 0, first.output
    rows = list(csv.DictReader(table.open()))
    assert [r["world"] for r in rows] == ["east", "short"]
    assert {r["status"] for r in rows} == {"succeeded"}
    assert len(read_log(out)) == 2
    again = cli(*args, "--resume")
    assert again.exit_code == 0, again.output
    assert len(read_log(out)) == 2
    assert list(csv.DictReader(table.open())) == rows
    assert "success rate    1.000" in again.stdout
    # The folder is a sweep's: sweep-report ranks its one configuration.
    report = cli("sweep-report", out)
    assert "1 configurations over 2 worlds" in report.stdout


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--scenarios", "gazebo:x"], "--scenarios 'gazebo:x': expected barn:DIR[:WORLDS]"),
        (["--scenarios", "barn:/nonexistent"], "/nonexistent/scenarios.yaml: not a BARN"),
        (["--scenarios", "barn:{dir}:7:9"], "--worlds 7:9 picks none of the 3 worlds"),
        (["--scenarios", "barn:{dir}", "rec.bag"], "give recordings or --scenarios, not both"),
        (["--scenarios", "barn:{dir}", "--objective", "agreement_rmse"], "no metric"),
    ],
)
def test_bad_scenario_sweeps_fail_before_any_run_in_one_line(barn_dir, tmp_path, args, needle):
    given = [a.replace("{dir}", str(barn_dir)) for a in args]
    result = cli("sweep", *given, "--planner", "dwa", *PROFILE_ARGS, "--out", tmp_path / "o")
    assert result.exit_code == 2, result.output
    assert needle in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_sweep_file_names_scenarios_relative_to_itself(barn_dir, tmp_path):
    from dwatune.sweep.plan import load_config

    (tmp_path / "sweep.yaml").write_text(
        "planner: dwa\nscenarios: [barn:worlds:0:2]\ngrid: {DWAPlannerROS.max_vel_x: [0.6, 1.1]}\n"
    )
    doc = load_config(tmp_path / "sweep.yaml")
    assert doc["scenarios"] == [f"barn:{tmp_path / 'worlds'}:0:2"]
    spec = SweepSpec(
        (PlannerChoice("dwa", tuple(str(p) for p in PROFILES)),),
        (),
        ("DWAPlannerROS.max_vel_x=0.6,1.1",),
        scenarios=(f"barn:{barn_dir}:0:2",),
        scenario_runs=2,
    )
    sweep = plan_sweep(spec)
    # 2 configurations x 2 worlds x 2 runs; the manifest holds each world's map with its sha256.
    assert [t.recording_name for t in sweep.tasks[:4]] == ["east#0", "east#1", "north#0", "north#1"]
    assert len({t.run_id for t in sweep.tasks}) == 8
    assert sweep.spec.objective == "-barn_score, -succeeded, collided"
    files = sweep.manifest["recordings"][0]["files"]
    assert [Path(f["path"]).name for f in files] == ["room.yaml", "room.pgm"]
    assert all(len(f["sha256"]) == 64 for f in files)
