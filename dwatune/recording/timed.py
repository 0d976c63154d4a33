"""The types the recording's reader (:mod:`.load`) and its tick stream (:mod:`.ticks`) share."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generic, Literal, TypeVar

from dwatune.recording.streams import I64

S = TypeVar("S")

PlanSource = Literal["recorded", "odom-future", "none"]
"""Where a tick's plan comes from: the recorded one, the robot's own future path, or none."""


@dataclass(frozen=True, slots=True)
class Timed(Generic[S]):
    """A stream with its messages sorted by their time ``t`` on the replay's clock."""

    stream: S
    t: I64
