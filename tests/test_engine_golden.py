"""Every shipped recording through every planner gives the results the replay gave before the
tick engine: the digests of every ``ticks.parquet`` column but the timings (tests/golden.py)."""

import json

import pandas as pd
import pytest

from dwatune.replay import run_replay
from tests import golden

GOLDEN = json.loads(golden.GOLDEN.read_text())


@pytest.mark.parametrize("planner", golden.PLANNERS)
@pytest.mark.parametrize("name", golden.SHIPPED)
def test_replay_reproduces_the_golden_digests(tmp_path, name, planner):
    result = run_replay([golden.RECORDINGS / name], planner, [golden.profile(planner)])
    result.write(tmp_path)
    # Through the written file, as a user reads it.
    found = golden.digests(pd.read_parquet(tmp_path / "ticks.parquet"))
    expected = GOLDEN[name][planner]
    assert {c: found.get(c) for c in expected} == expected
