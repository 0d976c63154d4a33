"""TwirlingCostFunction: the trajectory's rotational velocity, so spinning costs."""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from dwatune.planners.dwa.critics.base import Batch, Critic
from dwatune.planners.dwa.generator import F32
from dwatune.types import F64


def twirling_costs(commands: F32) -> F64:
    """Return |w| of each trajectory's velocity ``commands`` (N, 3)."""
    return np.abs(commands[:, 2].astype(np.float64))


class TwirlingCritic(Critic):
    """|w| of each sample's command, scaled by twirling_scale; it never rejects."""

    name = "twirling"
    scale_param = "twirling_scale"
    rejections = MappingProxyType({})

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        """Return :func:`twirling_costs` of the batch's commands."""
        return twirling_costs(batch.rollouts.commands)
