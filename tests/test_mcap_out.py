"""replay.mcap's directly written CDR: the same bytes as rosbags, and a file readers decode."""

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib import colormaps
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from dwatune.errors import RecordingError
from dwatune.replay import ReplayOptions, prepare_replay
from dwatune.replay._cdr import path_message
from dwatune.replay.mcap_out import (
    LOCAL_PLAN,
    ROLLOUT_POINTS,
    SAMPLES,
    McapSink,
    samples_message,
)
from dwatune.types import SampleStatus
from tests import scenes
from tests.reference import markers as ref

PROFILE = Path("profiles/ridgeback_dwa.yaml")
VIRIDIS = colormaps["viridis"]
LENGTHS = st.one_of(st.sampled_from([0, 1, 2, 3, 7, 8, 9, 10, 15, 16, 31]), st.integers(0, 300))
STAMPS = st.integers(0, (2**31 - 1) * 10**9 + 999_999_999)
FRAMES = st.text(st.characters(exclude_categories=("Cs",)), max_size=12)
SPECIAL = np.array([np.nan, np.inf, -np.inf, -0.0, 1e300, -1e-300, 5e-324])


def _values(rng: np.random.Generator, shape: tuple[int, ...], special: bool) -> np.ndarray:
    """Random doubles of mixed magnitudes, a few replaced by NaN, inf, -0.0 and extremes."""
    values = rng.normal(size=shape) * 10.0 ** rng.integers(-3, 6, size=shape)
    if special and values.size:
        hit = rng.random(shape) < 0.1
        values[hit] = rng.choice(SPECIAL, size=int(hit.sum()))
    return values


@st.composite
def sample_sets(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    """(status, total, rollouts) of up to 40 samples: any mix of statuses, totals random or all
    equal, rollouts of any length (empty and one-pose ones included)."""
    lengths = draw(st.lists(LENGTHS, max_size=40))
    n = len(lengths)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    which = draw(st.sampled_from(["mixed", "all kept", "all rejected"]))
    status = rng.choice(np.array(list(SampleStatus), dtype=np.int8), size=n)
    if which == "all kept":
        status[:] = SampleStatus.KEPT
    elif which == "all rejected":
        status[status == SampleStatus.KEPT] = SampleStatus.COLLISION
    kind = draw(st.sampled_from(["random", "equal", "nan rejected"]))
    total = _values(rng, (n,), special=False)
    if kind == "equal":
        total[:] = draw(st.floats(-1e6, 1e6))
    elif kind == "nan rejected":
        total[status != SampleStatus.KEPT] = np.nan
    special = draw(st.booleans())
    rollouts = tuple(_values(rng, (m, 3), special) for m in lengths)
    return status, total, rollouts


@settings(max_examples=150, deadline=None)
@given(sample_sets(), STAMPS, FRAMES)
def test_samples_bytes_equal_rosbags(samples, t_ns, frame):
    status, total, rollouts = samples
    got = samples_message(t_ns, frame, status, total, rollouts)
    assert got == ref.samples_cdr(t_ns, frame, status, total, rollouts)


def test_every_rollout_length_is_thinned_as_before():
    rng = np.random.default_rng(7)
    for n in range(600):
        rollouts = (rng.normal(size=(n, 3)),)
        for status in (SampleStatus.KEPT, SampleStatus.NO_PATH):
            args = (123, "odom", np.array([status], dtype=np.int8), np.array([1.5]), rollouts)
            assert samples_message(*args) == ref.samples_cdr(*args), n


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 60), st.integers(0, 2**32 - 1), STAMPS, FRAMES)
def test_path_bytes_equal_rosbags(count, seed, t_ns, frame):
    rng = np.random.default_rng(seed)
    poses = _values(rng, (count, 3), special=False)
    assert path_message(t_ns, frame, poses) == ref.path_cdr(t_ns, frame, poses)


def test_a_path_pose_that_is_not_finite_is_refused():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, np.nan, 0.0]])
    with pytest.raises(RecordingError, match=r"path pose \[1.0, nan, 0.0\] is not finite"):
        path_message(0, "odom", poses)


def test_a_negative_stamp_is_refused():
    with pytest.raises(RecordingError, match="negative header stamp -1"):
        path_message(-1, "odom", np.zeros((0, 3)))


# -- whole files ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ticks(tmp_path_factory):
    """Ticks of dwa keeping every rollout: an open corridor (every sample kept), and a wall
    just ahead (kept, rejected and empty rollouts)."""
    folder = tmp_path_factory.mktemp("scenes")
    found = {}
    for name, wall_x, speed in (("open", None, 0.3), ("blocked", 0.52, 0.0)):
        path = scenes.write_scene(folder / f"{name}.mcap", wall_x=wall_x, speed=speed)
        opts = ReplayOptions(end_s=0.5)
        replay = prepare_replay([path], "dwa", [PROFILE], options=opts, keep_rollouts=True)
        found[name] = list(replay.ticks())
    return found


def _write(sink_cls, path, ticks):
    with sink_cls(path, "odom", "base_link") as sink:
        for tick in ticks:
            sink.add(tick)


def _contents(path):
    """Everything a reader sees in an MCAP file: schemas, channels, messages, counts."""
    with path.open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        messages = [
            (c.topic, m.log_time, m.publish_time, m.sequence, m.data)
            for _, c, m in reader.iter_messages()
        ]
    schemas = {i: (s.name, s.encoding, s.data) for i, s in summary.schemas.items()}
    channels = {
        i: (c.topic, c.message_encoding, c.schema_id, c.metadata)
        for i, c in summary.channels.items()
    }
    counts = summary.statistics.channel_message_counts
    return schemas, channels, messages, counts


@pytest.mark.parametrize("scene", ["open", "blocked"])
def test_the_file_equals_the_one_rosbags_objects_gave(tmp_path, ticks, scene):
    _write(McapSink, tmp_path / "new.mcap", ticks[scene])
    _write(ref.ReferenceSink, tmp_path / "old.mcap", ticks[scene])
    new, old = _contents(tmp_path / "new.mcap"), _contents(tmp_path / "old.mcap")
    assert new[0] == old[0]
    assert new[1] == old[1]
    assert new[2] == old[2]
    assert new[3] == old[3]
    topics = [topic for topic, *_ in new[2]]
    assert topics.count(SAMPLES) == topics.count(LOCAL_PLAN) == len(ticks[scene])


def _decoder(path):
    """deserialize(topic, data) from the file's own recorded definitions."""
    store = get_typestore(Stores.EMPTY)
    with path.open("rb") as fh:
        summary = make_reader(fh).get_summary()
    types = {}
    for schema in summary.schemas.values():
        types.update(get_types_from_msg(schema.data.decode(), schema.name))
    store.register(types)
    by_topic = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    return lambda topic, data: store.deserialize_cdr(data, by_topic[topic])


def _expected_points(rollouts, chosen):
    """The thinned rollouts' segments as point pairs (x, y), and each point's rollout."""
    pairs, owner = [], []
    for i in chosen:
        for a, b in itertools.pairwise(ref.thin(rollouts[i])):
            pairs += [a[:2], b[:2]]
            owner += [i, i]
    return np.array(pairs).reshape(-1, 2), np.array(owner, dtype=np.intp)


def test_readers_decode_the_markers_and_the_local_plan(tmp_path, ticks):
    path = tmp_path / "replay.mcap"
    _write(McapSink, path, ticks["blocked"])
    decode = _decoder(path)
    with path.open("rb") as fh:
        found = [(c.topic, m.data) for _, c, m in make_reader(fh).iter_messages()]
    samples = [decode(t, d) for t, d in found if t == SAMPLES]
    plans = [decode(t, d) for t, d in found if t == LOCAL_PLAN]
    assert len(samples) == len(plans) == len(ticks["blocked"])
    for tick, msg, plan in zip(ticks["blocked"], samples, plans, strict=True):
        s = tick.decision.samples
        stamp = divmod(tick.frame.time_ns, 1_000_000_000)
        clear, kept, rejected = msg.markers
        assert (clear.ns, clear.action, clear.points, clear.colors) == ("clear", 3, [], [])
        for marker, ns in ((kept, "kept"), (rejected, "rejected")):
            assert (marker.ns, marker.id, marker.type, marker.action) == (ns, 1, 5, 0)
            assert (marker.header.stamp.sec, marker.header.stamp.nanosec) == stamp
            assert marker.header.frame_id == "odom"
            assert marker.scale.x == 0.01
            assert len(marker.colors) == len(marker.points)
        drawn = [i for i in range(len(s)) if len(s.rollouts[i]) >= 2]
        is_kept = s.status == SampleStatus.KEPT
        lo, hi = s.total[is_kept].min(), s.total[is_kept].max()
        grey = np.float32([0.6, 0.6, 0.6, 0.35])
        for marker, mask in ((kept, is_kept), (rejected, ~is_kept)):
            chosen = [i for i in drawn if mask[i]]
            xy, owner = _expected_points(s.rollouts, chosen)
            np.testing.assert_array_equal(np.array([(p.x, p.y) for p in marker.points]), xy)
            assert all(p.z == 0.0 for p in marker.points)
            assert len(marker.points) <= 2 * (ROLLOUT_POINTS - 1) * len(chosen)
            rgba = np.array([(c.r, c.g, c.b, c.a) for c in marker.colors], dtype=np.float32)
            want = VIRIDIS((s.total[owner] - lo) / (hi - lo)) if marker is kept else grey
            np.testing.assert_array_equal(rgba, np.broadcast_to(np.float32(want), rgba.shape))
        rollout = s.chosen_rollout
        assert [(p.pose.position.x, p.pose.position.y) for p in plan.poses] == [
            (x, y) for x, y, _ in rollout.tolist()
        ]
        for p, yaw in zip(plan.poses, rollout[:, 2], strict=True):
            q = p.pose.orientation
            assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    assert any(len(m.markers[1].points) for m in samples)
    assert any(len(m.markers[2].points) for m in samples)
