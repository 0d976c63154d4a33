"""A replay read a window of ticks at a time gives exactly the ticks of one read in full, and
its memory does not grow with the recording."""

import gc
import math
import tracemalloc

import numpy as np
import pandas as pd
import pytest

from dwatune.errors import RecordingError, UsageError
from dwatune.recording.writer import RecordingWriter
from dwatune.replay import ReplayOptions, prepare_replay
from tests import scenario
from tests.scenes import LASER, corridor, ray_cast

S = 1_000_000_000
T0 = 100 * S
DELTA = 40 * 365 * 86400 * S  # receive times decades after the stamps
PLUGIN = "tests.plugins.straight:StraightPlanner"


def _pose(t: float) -> tuple[float, float, float]:
    """A slow S-curve along the corridor: odom-future plans bend, so they differ per tick."""
    return (0.3 * t, 0.3 * math.sin(0.4 * t), 0.12 * math.cos(0.4 * t))


def write_drifting(path, seconds, *, blind=0, drift=0.03, plan_points=60, plan_every=30):
    """The corridor with the robot on an S-curve; odometry, tf and scans stamped on simulation
    time, received decades later on a clock that runs ``drift`` faster (so the offset drifts);
    the commands are plain Twists, placed only by that drifting offset. ``blind > 0``: scans of
    that many beams that see nothing (bulk that costs the costmap little). A plan of
    ``plan_points`` poses every ``plan_every`` ticks of 50 ms (0: only at the start)."""
    boxes = corridor(None)

    def received(t):
        return DELTA + T0 + round(t * (1.0 + drift) * S)

    with RecordingWriter(path, "mcap") as w:
        w.tf("/tf_static", received(0), [(T0, "base_link", "laser", LASER)])
        for k in range(round(seconds * 20) + 1):
            t = k / 20
            stamp, pose = T0 + round(t * S), _pose(t)
            w.odometry("/odom", received(t), stamp_ns=stamp, frame_id="odom",
                       child_frame_id="base_link", pose=pose, twist=(0.3, 0.0, 0.1))  # fmt: skip
            w.tf("/tf", received(t), [(stamp, "map", "odom", (0.1 * t, 0.0, 0.01 * t))])
            w.twist("/cmd_vel", received(t + 0.02), (0.3, 0.0, 0.01 * (k % 7)))
            if k % 2 == 0:
                c, s = math.cos(pose[2]), math.sin(pose[2])
                origin = (pose[0] + c * LASER[0], pose[1] + s * LASER[0], pose[2])
                ranges = np.full(blind, np.nan) if blind else ray_cast(origin, boxes)
                w.laser_scan("/scan", received(t + 0.01), stamp_ns=stamp, frame_id="laser",
                             angle_min=-0.75 * math.pi, angle_increment=1.5 * math.pi / 270,
                             range_min=0.05, range_max=8.0, ranges=ranges)  # fmt: skip
            if k == 0 or (plan_every and k % plan_every == 0):
                ahead = np.linspace(0.0, 6.0, plan_points, endpoint=False)
                line = np.stack([0.3 * t + ahead, np.zeros_like(ahead), np.zeros_like(ahead)], 1)
                w.path("/plan", received(t), stamp_ns=stamp, frame_id="odom", poses=line)
    return path


def _table(path, planner, plan, window_s, **options):
    replay = prepare_replay(
        [path], planner, options=ReplayOptions(plan=plan, window_s=window_s, **options)
    )
    rows, seen = [], []
    for tick in replay.ticks():
        rows.append(tick.row)
        f, inp = tick.frame, tick.input
        scans = tuple((s.time_ns, s.points.tobytes()) for s in f.scans)
        plan_poses = None if inp.plan is None else inp.plan.tobytes()
        seen.append((f.index, f.time_ns, scans, plan_poses, inp.costmap.data.tobytes()))
    table = pd.DataFrame(rows)
    return table.drop(columns=[c for c in table.columns if c.endswith("_ms")]), seen


@pytest.fixture(scope="module")
def drifting(tmp_path_factory):
    return write_drifting(tmp_path_factory.mktemp("windows") / "drift.mcap", 6.0)


@pytest.mark.parametrize(
    ("planner", "plan"), [("dwa", "recorded"), ("dwa", "odom-future"), (PLUGIN, "odom-future")]
)
def test_windowed_replay_gives_the_same_ticks(drifting, planner, plan):
    whole, seen_whole = _table(drifting, planner, plan, None)
    for window_s in (0.35, 1.0):
        part, seen_part = _table(drifting, planner, plan, window_s)
        pd.testing.assert_frame_equal(part, whole, check_exact=True)
        assert seen_part == seen_whole
    assert len(whole) > 100
    assert whole["tick"].tolist() == list(range(len(whole)))
    # the unstamped commands are lined up through the drifting offset, in every window
    assert whole["rec_vx"].notna().mean() > 0.95


@pytest.mark.parametrize("fmt", scenario.FORMATS)
def test_unstamped_commands_and_decades_offset(tmp_path, fmt):
    path = scenario.write(tmp_path / f"scenario{scenario.SUFFIX[fmt]}", fmt)
    whole, seen_whole = _table(path, "dwa", "recorded", None)
    part, seen_part = _table(path, "dwa", "recorded", 0.25)
    pd.testing.assert_frame_equal(part, whole, check_exact=True)
    assert seen_part == seen_whole
    assert whole["rec_vx"].notna().all()


def test_span_and_windows_with_from_to(drifting):
    options = {"start_s": 1.03, "end_s": 4.51}
    whole, _ = _table(drifting, "dwa", "recorded", None, **options)
    part, _ = _table(drifting, "dwa", "recorded", 0.3, **options)
    pd.testing.assert_frame_equal(part, whole, check_exact=True)


def test_window_must_be_positive():
    with pytest.raises(UsageError, match="replay window"):
        ReplayOptions(window_s=0.0)


def test_one_plan_at_the_start_is_read_once_and_seen_by_every_window(tmp_path):
    path = write_drifting(tmp_path / "one_plan.mcap", 4.0, plan_every=0)
    whole, seen_whole = _table(path, "dwa", "recorded", None)
    part, seen_part = _table(path, "dwa", "recorded", 0.3)
    pd.testing.assert_frame_equal(part, whole, check_exact=True)
    assert seen_part == seen_whole
    assert whole["has_plan"].all()


def test_a_nan_plan_is_refused_when_the_replay_opens(tmp_path):
    # the replay keeps no plan poses at the open, but still checks them there
    path = write_drifting(tmp_path / "nan_plan.mcap", 2.0)
    with RecordingWriter(bad := tmp_path / "with_nan.mcap", "mcap", finite=False) as w:
        w.path("/plan", T0, stamp_ns=T0, frame_id="odom", poses=[(0.0, 0.0, 0.0), (math.nan, 0, 0)])
    with pytest.raises(RecordingError, match=r"with_nan.mcap: /plan message 0 has NaN"):
        prepare_replay([bad], "dwa", options=ReplayOptions(plan="recorded"))
    assert len(_table(path, "dwa", "recorded", 0.5)[0]) > 30


def _peak(path, window_s, plan="odom-future"):
    gc.collect()  # earlier tests' garbage is not this replay's memory
    tracemalloc.start()
    replay = prepare_replay([path], PLUGIN, options=ReplayOptions(plan=plan, window_s=window_s))
    count = sum(1 for _ in replay.ticks())
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return count, peak


def test_replay_memory_does_not_grow_with_length(tmp_path):
    _peak(write_drifting(tmp_path / "warm.mcap", 1.0, blind=10), 2.0)  # imports, jit caches
    peaks = []
    for seconds in (10, 40):
        # 2000 beams per scan: a read of every beam up front would peak ~20 % higher at 40 s
        path = write_drifting(tmp_path / f"run{seconds}.mcap", seconds, blind=2000)
        count, peak = _peak(path, 2.0)
        assert count > seconds * 20 - 5
        peaks.append(peak)
    # four times the recording, about the same peak, opening included
    assert peaks[1] < 1.1 * peaks[0], peaks


def test_replay_memory_does_not_grow_with_long_plans(tmp_path):
    _peak(write_drifting(tmp_path / "warm.mcap", 1.0, plan_points=10), 2.0, "recorded")
    peaks = []
    for seconds in (5, 20):
        # plans of 8000 poses every 0.5 s: 192 kB each, 7.7 MB over 20 s if all were held
        path = write_drifting(tmp_path / f"plans{seconds}.mcap", seconds, plan_points=8000,
                              plan_every=10)  # fmt: skip
        count, peak = _peak(path, 2.0, "recorded")
        assert count > seconds * 20 - 5
        peaks.append(peak)
    assert peaks[1] < 1.1 * peaks[0], peaks
