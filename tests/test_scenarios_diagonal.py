"""The diagonal scenario: the rectangular admissible set lets revisited-dwa exceed MAX_Vx on a
diagonal leg; the ellipse keeps every command within (vx / MAX_Vx)^2 + (vy / MAX_Vy)^2 <= 1."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from dwatune.simulate.scenarios import load_scenario, run_scenario

DIAGONAL = Path(__file__).resolve().parents[1] / "recordings" / "scenarios" / "diagonal"
MAX_VX, MAX_VY = 1.1, 0.5  # profiles/ridgeback_revisited-dwa.yaml


def test_rectangle_exceeds_max_vx_the_ellipse_never_leaves_its_bound() -> None:
    # The diagonal leg is the first 2.5 s (the rest of the 15 s is the goal approach).
    sc = dataclasses.replace(load_scenario(DIAGONAL), timeout=4.0)
    outcomes = {o.run: o for o in run_scenario(sc)}
    rect, ell = outcomes["revisited-dwa, rectangle"], outcomes["revisited-dwa, ellipse"]
    assert rect.row["status"] == ell.row["status"] == "timed_out"
    for o in (rect, ell):  # on the way, 24 degrees off the heading
        end = o.result.trace.pose[-1]
        assert end[0] > 2.5
        assert end[1] > 1.0
    # The rectangle's corner: MAX_Vx along x and MAX_Vy across, sqrt(1.1^2 + 0.5^2) = 1.208.
    assert rect.row["max_speed"] > MAX_VX + 0.05
    assert rect.row["max_speed"] <= math.hypot(MAX_VX, MAX_VY) + 1e-9
    assert rect.row["max_ellipse"] > 1.5
    assert ell.row["max_ellipse"] <= 1.0 + 1e-9
    assert ell.row["max_speed"] <= MAX_VX + 1e-9
    # The base followed: the true speed, too, stays within the bound with the ellipse.
    v = np.asarray(ell.result.trace.velocity)
    assert np.hypot(v[:, 0], v[:, 1]).max() <= MAX_VX + 1e-9
    v = np.asarray(rect.result.trace.velocity)
    assert np.hypot(v[:, 0], v[:, 1]).max() > MAX_VX + 0.05
