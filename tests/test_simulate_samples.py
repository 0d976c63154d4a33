"""`make-sample`'s door run, driven on the simulator's base, gives the shipped recordings."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from dwatune.recording.writer import RecordingWriter
from dwatune.samples import DEFAULT_SEED, simulate_door_run
from tests.test_simulate_run import ROOT

SHIPPED = ROOT / "recordings" / "door_ridgeback.bag"


def raw_messages(path: Path) -> list[tuple[str, int, bytes]]:
    with AnyReader([path]) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


def test_the_regenerated_door_run_is_the_shipped_one_message_for_message(tmp_path: Path) -> None:
    # Compared message by message: the files' bytes also depend on the compressors' versions.
    run = simulate_door_run(np.random.default_rng(DEFAULT_SEED))
    out = tmp_path / "door.bag"
    with RecordingWriter(out, "ros1") as writer:
        for msg in run.messages:
            msg.write(writer)
    made, shipped = raw_messages(out), raw_messages(SHIPPED)
    assert len(made) == len(shipped) > 1000
    assert made == shipped
