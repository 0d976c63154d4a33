import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dwatune.errors import RecordingError
from dwatune.recording.clock import _median_f64, measure_clock

S = 1_000_000_000
DECADES = 50 * 365 * 86400 * S  # wall-clock receive times vs simulation-time stamps
T0 = 1_000 * S


def arr(*v):
    return np.asarray(v, np.int64)


def test_unstamped_messages_move_onto_header_time():
    odom_receive = arr(DECADES + 10 * S, DECADES + 11 * S, DECADES + 12 * S)
    odom_stamp = arr(10 * S - 5, 11 * S - 5, 12 * S - 5)  # 5 ns latency
    clock = measure_clock("header", {"/odom": (odom_receive, odom_stamp)}, ["/odom"])
    assert clock.reference == "/odom"
    assert clock.offset_ns == -DECADES - 5
    cmd = clock.times("/cmd_vel", arr(DECADES + 11 * S), arr(0))
    assert cmd.tolist() == [11 * S - 5]
    assert clock.times("/odom", odom_receive, odom_stamp).tolist() == odom_stamp.tolist()


def test_topic_on_another_time_base_is_placed_by_receive_time():
    receive = arr(100 * S, 101 * S)
    samples = {
        "/odom": (receive, receive - S // 100),  # same base as receive
        "/plan": (receive, arr(3 * S, 4 * S)),  # simulation time
    }
    clock = measure_clock("header", samples, ["/odom"])
    assert clock.foreign == {"/plan"}
    assert (
        clock.times("/plan", receive, arr(3 * S, 4 * S)).tolist() == (receive - S // 100).tolist()
    )


def test_drifting_offset_is_interpolated():
    """Simulation at half real time: stamps advance 0.5 s per receive second."""
    receive = DECADES + np.arange(0, 101, dtype=np.int64) * S
    stamp = T0 + np.arange(0, 101, dtype=np.int64) * (S // 2)
    clock = measure_clock("header", {"/odom": (receive, stamp)}, ["/odom"])
    assert clock.drift_ns == pytest.approx(-50 * S, rel=0.02)
    # an unstamped message received at 60.2 s of wall time belongs at 30.1 s of simulation
    got = clock.times("/cmd_vel", arr(DECADES + 60 * S + S // 5), arr(0))
    assert int(got[0]) == pytest.approx(T0 + 30 * S + S // 10, abs=S // 100)


def test_receive_clock_ignores_stamps():
    clock = measure_clock("receive", {"/odom": (arr(5, 6), arr(1, 2))}, ["/odom"])
    assert clock.times("/odom", arr(5, 6), arr(1, 2)).tolist() == [5, 6]


def test_no_stamps_at_all_is_receive_time():
    clock = measure_clock("header", {"/cmd": (arr(5, 6), arr(0, 0))})
    assert clock.reference is None
    assert clock.times("/cmd", arr(5, 6), arr(0, 0)).tolist() == [5, 6]


def test_unknown_clock_is_a_user_error():
    with pytest.raises(RecordingError, match="unknown clock 'wall'"):
        measure_clock("wall", {})


@given(st.lists(st.integers(-(2**62), 2**62), min_size=1, max_size=60))
def test_float_median_is_numpys(values):
    # offsets in ns, as the clock's knots take them
    a = np.asarray(values, np.int64).astype(np.float64)
    assert _median_f64(a.copy()) == np.median(a)
