"""``TfBuffer.from_rows`` on frame codes against the rules on frame names (tests/reference)."""

import logging

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.recording.tf import TfBuffer, TfRows
from tests.reference.tf_rows import edges_from_rows

NAMES = ("map", "odom", "base_link", "laser", "camera")


class _Warnings(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def _built(blocks):
    """``TfBuffer.from_rows(blocks)`` and the warnings it logged."""
    log = logging.getLogger("dwatune.recording.tf")
    handler = _Warnings()
    log.addHandler(handler)
    try:
        return TfBuffer.from_rows(blocks), handler.messages
    finally:
        log.removeHandler(handler)


@st.composite
def blocks_of_rows(draw):
    """Blocks of rows on a few frames, each block with its own order of frame codes, unused
    frames included; times with ties; a child often under two parents."""
    blocks = []
    for _ in range(draw(st.integers(1, 4))):
        used = draw(st.lists(st.sampled_from(NAMES), min_size=1, max_size=5, unique=True))
        extra = draw(st.lists(st.sampled_from(NAMES), max_size=2, unique=True))
        frames = tuple(dict.fromkeys(draw(st.permutations(list(dict.fromkeys(used + extra))))))
        n = draw(st.integers(0, 14))
        pair = st.tuples(st.sampled_from(used), st.sampled_from(used))
        pairs = draw(st.lists(pair, min_size=n, max_size=n))
        times = draw(st.lists(st.integers(0, 5), min_size=n, max_size=n))
        code = {f: i for i, f in enumerate(frames)}
        blocks.append(
            TfRows(
                frames,
                np.asarray(times, np.int64),
                np.asarray([code[p] for p, _ in pairs], np.int32),
                np.asarray([code[c] for _, c in pairs], np.int32),
                np.arange(3 * n, dtype=float).reshape(n, 3) + 100.0 * len(blocks),
                draw(st.booleans()),
            )
        )
    return blocks


def _flat_rows(blocks):
    """The blocks as the per-row lists of the reference, in order."""
    times, parent, child, poses, static = [], [], [], [], []
    for b in blocks:
        times += b.times.tolist()
        parent += [b.frames[c] for c in b.parent]
        child += [b.frames[c] for c in b.child]
        poses += [tuple(p) for p in b.poses.tolist()]
        static += [b.static] * b.times.shape[0]
    return times, parent, child, poses, static


@settings(max_examples=200, deadline=None)
@given(blocks_of_rows())
def test_from_rows_on_codes_follows_the_rules_on_names(blocks):
    buf, warned = _built(blocks)
    edges, dropped = edges_from_rows(*_flat_rows(blocks))
    got = [
        (e.parent, e.child, e.static, e.times.tolist(), [tuple(p) for p in e.poses.tolist()])
        for e in buf.edges
    ]
    assert got == edges
    assert warned == [f"tf: frame {c} also has parent {p}; keeping {k}" for c, p, k in dropped]
    for e in buf.edges:
        assert e.times.dtype == np.int64
        assert e.poses.dtype == np.float64


def _block(frames, rows, static=False):
    """A block from ``(time, parent code, child code, x)`` rows."""
    t, p, c, x = (list(v) for v in zip(*rows, strict=True)) if rows else ([], [], [], [])
    poses = np.column_stack([x, np.zeros(len(x)), np.zeros(len(x))]).reshape(-1, 3)
    return TfRows(
        tuple(frames),
        np.asarray(t, np.int64),
        np.asarray(p, np.int32),
        np.asarray(c, np.int32),
        poses,
        static,
    )


def test_mixed_tf_and_tf_static_keeps_the_latest_static_value():
    dynamic = _block(
        ["base_link", "laser", "odom"], [(5, 0, 1, 1.0), (1, 2, 0, 7.0), (9, 0, 1, 2.0)]
    )
    static = _block(["laser", "base_link"], [(3, 1, 0, 0.3), (2, 1, 0, 0.4)], static=True)
    buf, warned = _built([dynamic, static])
    assert warned == []
    laser = next(e for e in buf.edges if e.child == "laser")
    assert laser.static
    assert laser.parent == "base_link"
    assert laser.times.tolist() == [2, 3]  # the dynamic rows are dropped, the rest by time
    assert buf.lookup("base_link", "laser", 10**12)[0] == pytest.approx(0.3)
    base = next(e for e in buf.edges if e.child == "base_link")
    assert not base.static


def test_the_same_frame_under_different_codes_is_one_frame():
    first = _block(["odom", "base_link"], [(1, 0, 1, 1.0), (2, 0, 1, 2.0)])
    second = _block(["x", "base_link", "odom"], [(3, 2, 1, 3.0)])
    buf, _ = _built([first, second])
    (edge,) = buf.edges
    assert (edge.parent, edge.child) == ("odom", "base_link")
    assert edge.times.tolist() == [1, 2, 3]
    assert buf.parents == {"base_link": "odom"}


def test_a_tie_between_parents_keeps_the_one_seen_first():
    rows = [(1, 1, 0, 0.0), (2, 2, 0, 0.0), (3, 2, 0, 0.0), (4, 1, 0, 0.0)]
    buf, warned = _built([_block(["base", "odom", "other"], rows)])
    assert buf.parents == {"base": "odom"}
    assert warned == ["tf: frame base also has parent other; keeping odom"]


def test_no_rows_no_edges():
    buf, _ = _built([_block(["a"], []), _block([], [], static=True)])
    assert buf.edges == ()
    assert TfBuffer.from_rows([]).edges == ()


def test_rows_must_fit_their_frames():
    with pytest.raises(ValueError, match="index the 1 frames"):
        _block(["a"], [(0, 0, 1, 0.0)])
    with pytest.raises(ValueError, match="hold 2 rows"):
        TfRows(("a",), np.zeros(2, np.int64), np.zeros(1, np.int32), np.zeros(2, np.int32),
               np.zeros((2, 3)), False)  # fmt: skip
