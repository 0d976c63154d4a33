"""Reading real recordings of every format: roles, counts, and the tick stream's values."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.errors import RecordingError, TransformError
from dwatune.geometry import compose, inverse
from dwatune.recording import ReadOptions, describe, open_recording
from dwatune.recording.ticks import odom_future
from tests import scenario
from tests.scenario import DELTA, T0, S


def test_roles_counts_and_format(recording, fmt):
    rec = open_recording([recording])
    assert rec.format == {"ros1": "ros1-bag", "mcap": "mcap-ros2"}.get(fmt, fmt)
    r = rec.roles
    assert (r.odom, r.scans, r.plan, r.cmd, r.goal) == (
        "/odom", ("/scan",), "/plan", "/cmd_vel", "/move_base_simple/goal"
    )  # fmt: skip
    assert (r.tf, r.tf_static) == ("/tf", "/tf_static")
    assert rec.require_odom().t.shape == (31,)
    assert rec.scans[0].t.shape == (16,)
    assert rec.plan is not None
    assert rec.plan.t.shape == (2,)
    assert rec.cmd is not None
    assert not rec.cmd.stream.stamped
    assert rec.clock.reference == "/odom"
    assert rec.clock.offset_ns == -DELTA
    assert (rec.odom_frame, rec.base_frame) == ("odom", "base_link")


def test_tick_values_match_hand_computation(recording):
    rec = open_recording([recording])
    frames = list(rec.ticks(10.0))
    # odometry, scans and plan all exist from the first plan at 0.5 s to the last scan at 3.0 s
    assert frames[0].time_ns == T0 + S // 2
    assert frames[-1].time_ns == T0 + 3 * S
    assert len(frames) == 26
    for f in frames:
        t = (f.time_ns - T0) / S
        assert f.pose == pytest.approx([scenario.odom_x(t), 0.0, 0.0], abs=1e-9)
        assert f.velocity == pytest.approx([1.0, 0.0, 0.0])
        # the unstamped command received 30 ms after tick k lines up with tick k
        k = round(t * 10)
        assert f.cmd is not None
        assert f.cmd == pytest.approx(scenario.cmd_value(k))
        # latest scan (5 Hz): laser 0.2 m ahead facing back; beam -90 deg at 1 m, 0 deg at 2 m
        scan = f.scans[0]
        ts = (scan.time_ns - T0) / S
        assert ts == pytest.approx(math.floor(t * 5 + 1e-9) / 5)
        xb = scenario.odom_x(ts)
        assert scan.origin == pytest.approx([xb + 0.2, 0.0, -math.pi], abs=1e-9) or (
            scan.origin == pytest.approx([xb + 0.2, 0.0, math.pi], abs=1e-9)
        )
        assert scan.points == pytest.approx(np.array([[xb + 0.2, 1.0], [xb - 1.8, 0.0]]), abs=1e-6)


def _plan_in_odom(t_rel):
    """The plan's poses in odom, moved with map -> odom at t_rel, by hand."""
    mx, my, myaw = scenario.map_odom(t_rel)
    c, s = math.cos(-myaw), math.sin(-myaw)
    out = []
    for x, y, yaw in scenario.PLAN_POSES:
        dx, dy = x - mx, y - my
        out.append([c * dx - s * dy, s * dx + c * dy, yaw - myaw])
    return np.array(out)


def test_plan_moves_from_map_to_odom_through_moving_transform(recording):
    rec = open_recording([recording])
    frames = {round((f.time_ns - T0) / S * 10): f for f in rec.ticks(10.0)}
    for k in (5, 9, 14):  # first plan at 0.5 s
        assert frames[k].plan is not None
        assert frames[k].plan.poses == pytest.approx(_plan_in_odom(0.5), abs=1e-9)
        assert frames[k].plan.source_frame == "map"
    assert frames[20].plan.poses == pytest.approx(_plan_in_odom(1.5), abs=1e-9)
    # "tick": the transform at the tick instead, as move_base's plan transform does
    tick = {round((f.time_ns - T0) / S * 10): f for f in rec.ticks(10.0, plan_time="tick")}
    assert tick[9].plan.poses == pytest.approx(_plan_in_odom(0.9), abs=1e-9)
    goal = tick[9].goal
    want = compose(inverse(scenario.map_odom(0.9)), scenario.GOAL)
    assert goal == pytest.approx(want, abs=1e-9)


def test_receive_clock_keeps_receive_times(recording):
    rec = open_recording([recording], ReadOptions(clock="receive"))
    frames = list(rec.ticks(10.0))
    assert frames[0].time_ns == DELTA + T0 + S // 2
    assert frames[3].cmd == pytest.approx(scenario.cmd_value(8))


def test_odom_future_substitute(tmp_path, fmt):
    path = scenario.write(tmp_path / f"noplan{scenario.SUFFIX[fmt]}", fmt, with_plan=False)
    rec = open_recording([path])
    with pytest.raises(RecordingError, match=r"no plan.*--plan odom-future"):
        next(rec.ticks(10.0))
    frames = list(rec.ticks(10.0, plan="odom-future", future_horizon_m=0.5))
    assert frames[0].time_ns == T0  # no plan to wait for
    first = frames[0].plan
    assert first is not None
    # the path driven from the tick on, 0.5 m of it, then straight on for 4 x 0.5 m
    assert first.poses[:6, 0] == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert first.poses[6:, 0] == pytest.approx(0.5 + 0.025 * np.arange(1, 81))
    assert np.all(first.poses[:, 1:] == 0.0)
    assert first.source_frame == "odom"
    # at the end of the recording, its last pose is the plan's end: a goal
    last = frames[-1].plan
    assert last is not None
    assert last.poses.shape == (1, 3)
    assert frames[-4].plan is not None
    assert frames[-4].plan.poses[-1, 0] == pytest.approx(scenario.odom_x(3.0))


def test_missing_laser_transform_names_both_frames_or_uses_default(tmp_path):
    path = scenario.write(tmp_path / "nolaser.bag", "ros1", with_laser_tf=False)
    rec = open_recording([path])
    with pytest.raises(TransformError, match=r"from 'laser' to 'odom'.*--static-tf"):
        next(rec.ticks(10.0))
    rec = open_recording([path], ReadOptions(static_tf={("base_link", "laser"): scenario.LASER}))
    assert next(rec.ticks(10.0)).scans[0].points.shape == (2, 2)


def test_no_odometry_is_a_clear_error(tmp_path):
    path = scenario.write(tmp_path / "noodom.mcap", "mcap", with_odom=False)
    rec = open_recording([path])
    with pytest.raises(RecordingError, match=r"noodom.mcap: no odometry.*--odom-topic"):
        next(rec.ticks(10.0))


@pytest.mark.parametrize("fmt2", ["ros2-sqlite3", "ros2-mcap"])
def test_custom_types_without_definitions_are_reported_and_skipped(tmp_path, fmt2):
    path = scenario.write(tmp_path / "bare", fmt2, custom_topic=True, with_definitions=False)
    info = describe([path])
    bump = next(t for t in info.topics if t.name == "/bump")
    assert not bump.decodes
    assert "no definition" in (bump.why_not or "")
    assert info.definitions == "distro"
    odom = next(t for t in info.topics if t.name == "/odom")
    assert odom.decodes
    assert odom.roles == ["odom"]
    rec = open_recording([path])
    assert len(list(rec.ticks(10.0))) == 26


def test_split_bags_read_as_one_recording(tmp_path):
    from dwatune.recording.source import group_recordings
    from dwatune.recording.writer import RecordingWriter

    first, second = tmp_path / "run_0.bag", tmp_path / "run_1.bag"
    for path, ks in ((first, range(0, 5)), (second, range(5, 10))):
        with RecordingWriter(path, "ros1") as w:
            for k in ks:
                w.odometry("/odom", DELTA + k * S, stamp_ns=k * S, frame_id="odom",
                           child_frame_id="base_link", pose=(k, 0, 0), twist=(1, 0, 0))  # fmt: skip
    groups = group_recordings([second, first, tmp_path / "other.bag"])
    assert groups == [(first, second), (tmp_path / "other.bag",)]
    # runs that do not follow on in time are separate recordings, whatever their names
    later = tmp_path / "run_2.bag"
    with RecordingWriter(later, "ros1") as w:
        w.odometry("/odom", DELTA + 3600 * S, stamp_ns=3600 * S, frame_id="odom",
                   child_frame_id="base_link", pose=(0, 0, 0), twist=(0, 0, 0))  # fmt: skip
    assert group_recordings([first, second, later]) == [(first, second), (later,)]
    rec = open_recording(groups[0])
    assert rec.require_odom().stream.pose[:, 0].tolist() == list(range(10))
    frames = list(rec.ticks(1.0, plan="none", require_scans=False))
    assert [f.pose[0] for f in frames] == list(range(10))


def test_transform_ending_early_ends_the_ticks(tmp_path):
    path = scenario.write(tmp_path / "tfend.mcap", "mcap", tf_gap_s=(1.5, 9.0))
    rec = open_recording([path], ReadOptions(tf_tolerance_s=0.1))
    times = [f.time_ns for f in rec.ticks(10.0)]
    # the scan at 1.6 s is within the 0.1 s tolerance of the last transform, the one at 1.8 s not
    assert times[-1] == T0 + int(1.7 * S)


def test_transform_gap_is_interpolated_as_tf2_does(tmp_path):
    path = scenario.write(tmp_path / "tfgap.mcap", "mcap", tf_gap_s=(1.5, 2.5))
    frames = list(open_recording([path], ReadOptions(tf_tolerance_s=0.1)).ticks(10.0))
    assert len(frames) == 26
    at_2s = next(f for f in frames if f.time_ns == T0 + 2 * S)
    # odom -> base_link is linear in time, so interpolating across the gap is exact here
    assert at_2s.scans[0].origin[:2] == pytest.approx([scenario.odom_x(2.0) + 0.2, 0.0])


def test_fast_decoders_are_used_and_agree_with_rosbags(recording, fmt):
    from dwatune.recording.source import open_source

    with open_source([recording]) as src:
        fast = {t for t in src.topics if src.fast_decoder(t) is not None}
    assert fast == {"/odom", "/scan", "/plan", "/tf", "/tf_static"}
    quick = list(open_recording([recording]).ticks(10.0))
    slow = list(open_recording([recording], ReadOptions(fast_decode=False)).ticks(10.0))
    assert len(quick) == len(slow)
    for a, b in zip(quick, slow, strict=True):
        assert a.time_ns == b.time_ns
        assert np.array_equal(a.pose, b.pose)
        assert np.array_equal(a.velocity, b.velocity)
        assert np.array_equal(a.plan.poses, b.plan.poses)
        assert np.array_equal(a.scans[0].points, b.scans[0].points)
        assert np.array_equal(a.scans[0].origin, b.scans[0].origin)


def test_recordings_with_the_same_definitions_share_one_typestore(tmp_path, fmt):
    from dwatune.recording.source import distro_store, open_source

    noetic = dict(distro_store("noetic").fielddefs)
    first = scenario.write(tmp_path / f"a{scenario.SUFFIX[fmt]}", fmt)
    second = scenario.write(tmp_path / f"b{scenario.SUFFIX[fmt]}", fmt)
    with open_source([first]) as a, open_source([second]) as b:
        assert a.typestore is b.typestore
        assert all(a.fast_decoder(t) is not None for t in ("/odom", "/tf"))
    # the fast decoders' reference store is separate: the shared distro store never changes
    assert dict(distro_store("noetic").fielddefs) == noetic


def test_two_scanners_both_move_into_odom(tmp_path):
    from dwatune.recording.writer import RecordingWriter

    path = tmp_path / "two.mcap"
    with RecordingWriter(path, "mcap") as w:
        mounts = [
            (0, "base_link", "front", (0.5, 0, 0)),
            (0, "base_link", "rear", (-0.5, 0, math.pi)),
        ]
        w.tf("/tf_static", 0, mounts)
        for k in range(5):
            t = k * S // 10 + S
            w.odometry("/odom", t, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=(k, 0, 0), twist=(0, 0, 0))  # fmt: skip
            for topic, frame in (("/front/scan", "front"), ("/rear/scan", "rear")):
                beam = {"angle_min": 0.0, "angle_increment": 0.1, "range_min": 0.0}
                w.laser_scan(
                    topic, t, stamp_ns=t, frame_id=frame, range_max=5.0, ranges=[1.0], **beam
                )
    rec = open_recording([path])
    assert rec.roles.scans == ("/front/scan", "/rear/scan")
    frame = list(rec.ticks(10.0, plan="none"))[-1]
    points = {s.topic: s.points for s in frame.scans}
    # base_link at x=4: front scanner sees 1 m ahead of itself, rear 1 m behind itself
    assert points["/front/scan"] == pytest.approx(np.array([[5.5, 0.0]]))
    assert points["/rear/scan"] == pytest.approx(np.array([[2.5, 0.0]]))


def _odom_future_reference(pose, future, horizon_m, beyond_m, spacing_m):
    """One pose at a time: within the horizon of path, one per spacing bin; where the horizon
    cut it, straight on along its last spacing of travel."""
    path, arcs, length, cut = [pose], [0.0], 0.0, False
    for p in future:
        step = math.hypot(p[0] - path[-1][0], p[1] - path[-1][1])
        if length + step > horizon_m:
            cut = True
            break
        length += step
        path.append(p)
        arcs.append(length)
    kept, last_bin = [path[0]], 0
    for b, arc in zip(path[1:], arcs[1:], strict=True):
        if math.floor(arc / spacing_m) != last_bin:
            kept.append(b)
            last_bin = math.floor(arc / spacing_m)
    if cut:
        back = (
            max(i for i, a in enumerate(arcs) if a <= arcs[-1] - spacing_m)
            if any(a <= arcs[-1] - spacing_m for a in arcs)
            else 0
        )
        dx, dy = path[-1][0] - path[back][0], path[-1][1] - path[back][1]
        heading = math.atan2(dy, dx) if math.hypot(dx, dy) > 0 else path[-1][2]
        for k in range(1, math.ceil(beyond_m / spacing_m) + 1):
            d = k * spacing_m
            kept.append((path[-1][0] + d * math.cos(heading), path[-1][1] + d * math.sin(heading),
                         heading))  # fmt: skip
    return np.array(kept, dtype=float).reshape(-1, 3)


@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3)), min_size=0, max_size=700),
    st.floats(0.5, 6.0),
    st.sampled_from([0.01, 0.025, 0.1]),
)
def test_odom_future_matches_reference(steps, horizon, spacing):
    xy = np.cumsum(np.array(steps, float).reshape(-1, 2), axis=0)
    future = np.column_stack([xy, np.zeros(len(xy))]) if len(xy) else np.zeros((0, 3))
    pose = np.zeros(3)
    got = odom_future(pose, future, horizon, 1.5, spacing, chunk=64)
    want = _odom_future_reference(pose, future, horizon, 1.5, spacing)
    assert got.shape == want.shape
    assert np.allclose(got, want)


def test_odom_future_of_a_loop_does_not_end_where_the_robot_is():
    # A 1 m square driven twice at 2 cm steps: any path of 4 m ends back at the start.
    side = np.arange(0.0, 1.0, 0.02)
    one = np.concatenate([
        np.column_stack([side, 0 * side]), np.column_stack([1 + 0 * side, side]),
        np.column_stack([1 - side, 1 + 0 * side]), np.column_stack([0 * side, 1 - side]),
    ])  # fmt: skip
    loop = np.column_stack([np.concatenate([one, one, [[0.0, 0.0]]]), np.zeros(2 * len(one) + 1)])
    plan = odom_future(loop[0], loop[1:], 4.0, 8.0)
    # the driven 4 m come back to the start, then the plan goes on straight off any costmap
    assert np.hypot(*plan[plan.shape[0] - 321, :2]) < 0.03
    assert np.hypot(*plan[-1, :2]) > 7.9
    # near the recording's end the last pose is the end of the plan: the goal
    tail = odom_future(loop[-10], loop[-9:], 4.0, 8.0)
    assert tail[-1] == pytest.approx(loop[-1])


def test_without_tf_the_odometry_is_odom_to_base(tmp_path):
    path = scenario.write(tmp_path / "notf.bag", "ros1", tf_gap_s=(-1.0, 99.0), with_plan=False)
    info = describe([path])
    assert "scans from /scan" in info.replay
    assert info.roles["tf"] is None
    frames = list(open_recording([path]).ticks(10.0, plan="odom-future"))
    assert len(frames) == 31
    last = frames[-1]
    assert last.scans[0].points[0] == pytest.approx([scenario.odom_x(3.0) + 0.2, 1.0])


def _nan_recording(path, *, odom_nan=False, tf_nan=False, plan_nan=False):
    from dwatune.recording.writer import RecordingWriter

    with RecordingWriter(path, "ros1", finite=False) as w:
        w.tf("/tf_static", S, [(S, "base_link", "laser", (0.0, 0.0, 0.0))])
        for k in range(10):
            t = S + k * S // 10
            bad = k == 5
            x = math.nan if bad and odom_nan else 0.1 * k
            w.odometry("/odom", t, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=(x, 0, 0), twist=(1, 0, 0))  # fmt: skip
            tf_x = math.nan if bad and tf_nan else 0.1 * k
            w.tf("/tf", t, [(t, "odom", "base_link", (tf_x, 0.0, 0.0))])
            ranges = [1.0, math.nan, math.inf, -math.inf, 0.01, 50.0]
            beams = {"angle_min": 0.0, "angle_increment": 0.1, "range_min": 0.05}
            w.laser_scan(
                "/scan", t, stamp_ns=t, frame_id="laser", range_max=10.0, ranges=ranges, **beams
            )
            plan = [(0.0, 0.0, 0.0), (math.nan if bad and plan_nan else 1.0, 0.0, 0.0)]
            w.path("/plan", t, stamp_ns=t, frame_id="odom", poses=plan)
    return path


def test_nan_values(tmp_path):
    clean = open_recording([_nan_recording(tmp_path / "clean.bag")])
    frame = list(clean.ticks(10.0))[-1]
    # NaN, inf, too short and too long beams are no returns, as REP 117 says
    assert frame.scans[0].points == pytest.approx(np.array([[0.9 + 1.0, 0.0]]))
    with pytest.raises(RecordingError, match=r"odom.bag: /odom has 1 NaN or infinite pose"):
        open_recording([_nan_recording(tmp_path / "odom.bag", odom_nan=True)])
    with pytest.raises(RecordingError, match=r"plan.bag: /plan message 5 has NaN"):
        open_recording([_nan_recording(tmp_path / "plan.bag", plan_nan=True)])
    # a NaN transform is dropped as tf2 does; its neighbours interpolate over it
    rec = open_recording([_nan_recording(tmp_path / "tf.bag", tf_nan=True)])
    assert rec.tf.edges[0].times.shape[0] + rec.tf.edges[1].times.shape[0] == 10
    assert len(list(rec.ticks(10.0))) == 10


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.integers(0, 1000), max_size=30).map(sorted),
    st.lists(st.integers(-50, 1050), min_size=1, max_size=30),
    st.integers(0, 100),
)
def test_tick_index_lookups_match_plain_loops(times, at, within):
    from dwatune.recording.ticks import _latest_many, _nearest_many

    t, a = np.asarray(times, np.int64), np.asarray(at, np.int64)
    latest = [max((i for i, x in enumerate(times) if x <= q), default=-1) for q in at]
    assert _latest_many(t, a) == latest
    nearest = []
    for q in at:
        best = min(range(len(times)), key=lambda i: (abs(times[i] - q), times[i], -i), default=-1)
        nearest.append(best if best >= 0 and abs(times[best] - q) <= within else -1)
    assert _nearest_many(t, a, within) == nearest


def test_start_follows_a_drifting_clock(tmp_path):
    """Simulation at 1/1.1 of real time: the start is where the first message sits."""
    from dwatune.recording.writer import RecordingWriter

    path = tmp_path / "drift.bag"
    with RecordingWriter(path, "ros1") as w:
        for k in range(301):
            stamp, receive = T0 + k * S // 10, DELTA + T0 + round(k * 1.1 * S / 10)
            w.odometry("/odom", receive, stamp_ns=stamp, frame_id="odom",
                       child_frame_id="base_link", pose=(k, 0, 0), twist=(0, 0, 0))  # fmt: skip
    rec = open_recording([path])
    assert rec.clock.drift_ns == pytest.approx(-3 * S, rel=0.05)
    assert abs(rec.start_ns - T0) < S // 100
    frames = list(rec.ticks(10.0, plan="none", require_scans=False, start_ns=rec.start_ns + S))
    assert frames[0].time_ns == T0 + S


def test_transform_known_only_outside_the_span_is_an_error(tmp_path):
    path = scenario.write(tmp_path / "late.mcap", "mcap", tf_gap_s=(-1.0, 2.0))
    rec = open_recording([path], ReadOptions(tf_tolerance_s=0.0))
    with pytest.raises(RecordingError, match=r"no ticks left: the pose of 'laser'"):
        next(rec.ticks(10.0, end_ns=T0 + S))


def _long_run(path, seconds):
    from dwatune.recording.writer import RecordingWriter

    with RecordingWriter(path, "mcap") as w:
        w.tf("/tf_static", S, [(S, "base_link", "laser", (0.2, 0.0, 0.0))])
        for k in range(seconds * 20):
            t = S + k * S // 20
            x = 0.01 * k
            w.odometry("/odom", t, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=(x, 0, 0), twist=(0.2, 0, 0))  # fmt: skip
            if k % 2 == 0:
                beams = {"angle_min": -2.0, "angle_increment": 0.01, "range_min": 0.1}
                w.laser_scan("/scan", t, stamp_ns=t, frame_id="laser", range_max=10.0,
                             ranges=np.full(400, 3.0), **beams)  # fmt: skip
    return path


def test_tick_stream_memory_does_not_grow_with_length(tmp_path):
    import tracemalloc

    peaks = []
    for seconds in (30, 120):
        rec = open_recording([_long_run(tmp_path / f"run{seconds}.mcap", seconds)])
        tracemalloc.start()
        # 50 Hz: even the short run has more ticks than one block of tick indices
        count = sum(1 for _ in rec.ticks(50.0, plan="odom-future"))
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert count == seconds * 50 - 4  # up to the last scan, 0.1 s before the end
    # four times the recording, about the same memory while streaming its ticks
    assert peaks[1] < 1.3 * peaks[0] + 64_000, peaks
