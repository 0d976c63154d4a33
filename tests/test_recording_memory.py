"""Opening a longer recording costs the memory of its arrays, not of an object per message."""

import gc
import tracemalloc

import numpy as np

import dwatune.recording.load as load
from dwatune.recording import ReadOptions, open_recording
from dwatune.recording.writer import RecordingWriter

S = 1_000_000_000
T0 = 100 * S


def _robot(path, seconds):
    """50 Hz odometry and tf (a chain of ten frames), 20 Hz commands, 10 Hz scans."""
    with RecordingWriter(path, "mcap") as w:
        w.tf("/tf_static", T0, [(T0, "base_link", "laser", (0.2, 0.0, 0.0))])
        for k in range(seconds * 50):
            t, s = T0 + k * S // 50, k / 50
            w.odometry("/odom", t + 1, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=(0.1 * s, 0.0, 0.0), twist=(0.1, 0.0, 0.0))  # fmt: skip
            chain = [(t, f"link{j}", f"link{j + 1}", (0.1, 0.0, 0.001 * s)) for j in range(7)]
            w.tf("/tf", t + 2, [(t, "map", "odom", (0.0, 0.0, 0.001 * s)),
                                (t, "odom", "base_link", (0.1 * s, 0.0, 0.0)),
                                (t, "base_link", "link0", (0.1, 0.0, 0.0)), *chain])  # fmt: skip
            if k % 5 == 0:
                w.laser_scan("/scan", t + 4, stamp_ns=t, frame_id="laser", angle_min=-1.0,
                             angle_increment=0.02, range_min=0.1, range_max=10.0,
                             ranges=np.full(100, 2.0))  # fmt: skip
            if k % 2 == 0:
                w.twist("/cmd_vel", t + 3, (0.1, 0.0, 0.0))
    return path


def _array_bytes(rec):
    total = sum(e.times.nbytes + e.poses.nbytes for e in rec.tf.edges)
    for timed in (rec.odom, rec.cmd, *rec.scans):
        fields = (getattr(timed.stream, f) for f in timed.stream.__dataclass_fields__)
        total += timed.t.nbytes + sum(v.nbytes for v in fields if isinstance(v, np.ndarray))
    return total


def _open_traced(path):
    """The recording, the traced memory it holds, the peak of its opening, and how many
    memory blocks it holds."""
    options = ReadOptions(scan_beams=False)
    open_recording([path], options)  # caches (typestores, decoders) are not the recording's
    gc.collect()
    tracemalloc.start()
    try:
        rec = open_recording([path], options)
        held, peak = tracemalloc.get_traced_memory()
        blocks = len(tracemalloc.take_snapshot().traces)
    finally:
        tracemalloc.stop()
    return rec, held, peak, blocks


def test_open_memory_follows_the_arrays(tmp_path, monkeypatch):
    monkeypatch.setattr(load, "_SLICE_NS", 5 * S)  # several slices, as in a long recording
    short = _open_traced(_robot(tmp_path / "short.mcap", 15))
    long = _open_traced(_robot(tmp_path / "long.mcap", 60))
    arrays = _array_bytes(long[0]) - _array_bytes(short[0])
    assert arrays > 900_000  # 45 s more of 30 000 transforms, odometry, commands and scans
    # what the recording holds grows by its arrays: no object per message or transform
    assert long[1] - short[1] < 1.2 * arrays
    assert long[3] - short[3] < 200
    # and so does the peak of reading it (per-row frame names once made it grow 8 times that)
    assert long[2] - short[2] < 2 * arrays
