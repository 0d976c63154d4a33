"""TwirlingCostFunction: the trajectory's rotational velocity, so spinning costs."""

from __future__ import annotations

import numpy as np

from dwatune.planners.dwa.generator import F32
from dwatune.types import F64


def twirling_costs(commands: F32) -> F64:
    """Return |w| of each trajectory's velocity ``commands`` (N, 3)."""
    return np.abs(commands[:, 2].astype(np.float64))
