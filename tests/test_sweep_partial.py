"""A recording whose later part is bad (its localization, map -> odom, stops part-way): the
runs on it plan every tick before that and are error rows naming the cause, as a fresh replay
stops; the other recordings' runs are untouched."""

from pathlib import Path

import pandas as pd
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.planners.base import load_planner
from dwatune.profiles import resolve_profile
from dwatune.recording.writer import RecordingWriter
from dwatune.replay import ReplayOptions, open_for_replay, prepare_inputs, run_config, run_replay
from dwatune.sweep import read_log, read_results
from dwatune.sweep.store import TIMING

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / "recordings" / "door_ridgeback.bag"
PROFILE = ROOT / "profiles" / "ridgeback_dwa.yaml"
S = 1_000_000_000
LOST = "no transform from 'map' to 'odom'"


def write_lost(path: Path, map_until_s: float, seconds: float = 3.5) -> Path:
    """The robot drives along x at 0.5 m/s, its plan in ``map``; map -> odom is published
    only up to ``map_until_s`` after the start (the localization dies then)."""
    with RecordingWriter(path, "ros1") as w:
        w.tf("/tf_static", S, [(S, "base_link", "laser", (0.2, 0.0, 0.0))])
        for k in range(round(seconds * 20) + 1):
            t, x = S + k * S // 20, 0.025 * k
            w.odometry("/odom", t, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=(x, 0.0, 0.0), twist=(0.5, 0.0, 0.0))  # fmt: skip
            tfs = [(t, "odom", "base_link", (x, 0.0, 0.0))]
            if k / 20 <= map_until_s:
                tfs.append((t, "map", "odom", (0.0, 0.0, 0.0)))
            w.tf("/tf", t, tfs)
            w.twist("/cmd_vel", t + S // 100, (0.5, 0.0, 0.0))
            if k % 2 == 0:
                w.laser_scan("/scan", t, stamp_ns=t, frame_id="laser", angle_min=-1.0,
                             angle_increment=0.05, range_min=0.1, range_max=10.0,
                             ranges=[1.5 + 0.01 * i for i in range(41)])  # fmt: skip
            if k % 10 == 0:
                plan = [[x + 0.1 * i, 0.0, 0.0] for i in range(40)]
                w.path("/plan", t, stamp_ns=t, frame_id="map", poses=plan)
    return path


def test_prepared_inputs_stop_where_a_fresh_replay_stops(tmp_path):
    bad = write_lost(tmp_path / "late.bag", map_until_s=1.5)
    options = ReplayOptions(0.5, 3.0)
    base = resolve_profile(load_planner("dwa").Params, [PROFILE])
    fresh = run_replay([bad], "dwa", [PROFILE], (), options)
    assert fresh.stopped is not None
    assert LOST in fresh.stopped
    with prepare_inputs(open_for_replay([bad], options), base, options) as prepared:
        assert prepared.stopped is not None
        for values in ({}, {"DWAPlannerROS.vx_samples": 4}, {"local_costmap.width": 2.5}):
            shared = run_config(prepared, "dwa", base.with_values(values))
            alone = run_replay(
                [bad], "dwa", [PROFILE], [f"{k}={v}" for k, v in values.items()], options
            )
            assert shared.stopped == alone.stopped
            keep = [c for c in alone.ticks if not c.endswith("_ms")]
            assert len(shared.ticks) == len(alone.ticks) > 10
            pd.testing.assert_frame_equal(shared.ticks[keep], alone.ticks[keep])


def test_a_recording_bad_part_way_gives_error_rows_for_it_alone(tmp_path):
    late = write_lost(tmp_path / "late.bag", map_until_s=2.4)
    # Lost before the span starts: its first tick fails, so its runs have no ticks at all.
    early = write_lost(tmp_path / "early.bag", map_until_s=0.5)
    out = tmp_path / "sweep"
    result = CliRunner().invoke(app, [str(a) for a in (
        "sweep", late, BAG, early, "--planner", "dwa", "--profile", PROFILE,
        "--grid", "DWAPlannerROS.vx_samples=3,6", "--from", "2", "--to", "3",
        "--jobs", "2", "--out", out,
    )])  # fmt: skip
    assert result.exit_code == 0, result.output
    table = read_results(out).set_index(["recording", "DWAPlannerROS.vx_samples"])
    assert len(table) == 6
    assert set(table.loc["door_ridgeback.bag", "status"]) == {"ok"}
    assert (
        set(table.loc["late.bag", "status"]) == set(table.loc["early.bag", "status"]) == {"error"}
    )
    for rec in ("late.bag", "early.bag"):
        assert table.loc[rec, "error"].str.contains(LOST).all()
    # The ticks before the localization was lost are kept, as a fresh replay keeps them.
    fresh = run_replay([late], "dwa", [PROFILE], ["DWAPlannerROS.vx_samples=3"],
                       ReplayOptions(2.0, 3.0))  # fmt: skip
    assert fresh.stopped is not None
    assert LOST in fresh.stopped
    row = table.loc[("late.bag", 3)]
    assert row["ticks"] == len(fresh.ticks) > 5
    assert row["error"] == fresh.stopped
    assert table.loc["early.bag", "ticks"].isna().all()
    assert "4 failed" in result.stdout
    assert len(read_log(out)) == 6
    assert all(c in table for c in TIMING)
