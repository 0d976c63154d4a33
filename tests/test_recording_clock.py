"""The clock, computed in chunks and with partial sorts, against plain loops (tests/reference)."""

from unittest import mock

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import dwatune.recording.clock as clock_module
from dwatune.recording.clock import measure_clock, median_ns
from tests.reference import clock as ref

S = 1_000_000_000
DECADES = 50 * 365 * 86400 * S


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(-(2**62), 2**62), min_size=1, max_size=30))
def test_median_is_exact_and_leaves_its_input(values):
    a = np.asarray(values, np.int64)
    assert median_ns(a) == ref.median(values)
    assert a.tolist() == values


@st.composite
def topics(draw):
    """Receive and stamp times of a few topics: some unstamped rows, receive times out of
    order and repeated, stamps decades before receive, one topic maybe on its own base."""
    samples = {}
    for name in draw(st.lists(st.sampled_from(["/odom", "/tf", "/scan", "/cmd"]), min_size=1,
                              max_size=4, unique=True)):  # fmt: skip
        n = draw(st.integers(1, 40))
        receive = draw(st.lists(st.integers(0, 60), min_size=n, max_size=n))
        latency = draw(st.lists(st.integers(0, 50), min_size=n, max_size=n))
        unset = draw(st.lists(st.booleans(), min_size=n, max_size=n))
        base = draw(st.sampled_from([DECADES, DECADES, 10**12]))
        drift = draw(st.integers(0, 3))
        receive_ns = [DECADES + r * S // 4 for r in receive]
        stamp = [0 if u else r - base + r // 8 * drift - lat * 1000
                 for r, lat, u in zip(receive_ns, latency, unset, strict=True)]  # fmt: skip
        samples[name] = (receive_ns, stamp)
    return samples, draw(st.sampled_from([[], ["/odom"], ["/cmd", "/scan"]]))


@settings(max_examples=100, deadline=None)
@given(topics(), st.sampled_from([1, 3, 1 << 14]))
def test_measure_clock_matches_plain_loops(case, chunk):
    samples, preference = case
    arrays = {
        t: (np.asarray(r, np.int64), np.asarray(s, np.int64)) for t, (r, s) in samples.items()
    }
    with mock.patch.object(clock_module, "_CHUNK", chunk):
        clock = measure_clock("header", arrays, preference)
        reference, offsets, knots_r, knots_d, foreign = ref.measure(samples, preference)
        assert clock.reference == reference
        assert dict(clock.topic_offsets_ns) == (offsets if reference else {})
        assert clock.knots_receive.tolist() == knots_r
        assert clock.knots_offset.tolist() == knots_d
        assert clock.foreign == foreign
        for topic, (receive, stamp) in samples.items():
            moved = ref.offset_at(clock.offset_ns, knots_r, knots_d, receive)
            moved = [r + m for r, m in zip(receive, moved, strict=True)]
            assert clock.moved(arrays[topic][0]).tolist() == moved
            want = moved if topic in foreign else [
                s if s > 0 else m for s, m in zip(stamp, moved, strict=True)
            ]  # fmt: skip
            assert clock.times(topic, *arrays[topic]).tolist() == want
