"""SimpleScoredSamplingPlanner over arrays: every critic scores every sample still alive.

The original scores one trajectory at a time: critics in order, a scale of 0 skips the critic,
a negative cost rejects the trajectory with that code, else ``J += scale * cost``; it stops
early once ``J`` exceeds the best so far, and keeps the first trajectory of the lowest
``J >= 0`` (strict ``<``). Here each critic runs over all samples the earlier critics accepted,
and the totals are summed in the same order with the same double operations, so every total
equals the original's complete cost bit for bit and the choice (first index of the minimum)
is the original's. The early stop only ever skipped terms of samples that could not win, so
the totals reported here are complete where the original's would have been partial.

A rejection is attributed to the critic's reason for that cost (:mod:`.critics.base`): a
built-in reason keeps its SampleStatus, any other is status RULE with its own reason index
after :data:`dwatune.types.STATUS_NAMES`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from dwatune.planners.dwa.critics.base import Batch, CriticLike
from dwatune.types import F64, STATUS_NAMES, SampleStatus


@dataclass(frozen=True, slots=True)
class _Rejections:
    """One critic's rejecting costs (ascending) with their statuses and reason indices."""

    codes: F64
    status: NDArray[np.int8]
    reason: NDArray[np.int8]
    own: tuple[int, int]
    """Status and reason of any negative cost of a critic without a list (else -1, -1)."""


class Reasons:
    """The rejection reasons of a list of critics: names, and each critic's lookup."""

    def __init__(self, critics: Sequence[CriticLike]) -> None:
        key = tuple(
            (c.name, None if c.rejections is None else tuple(sorted(dict(c.rejections).items())))
            for c in critics
        )
        self.names, self.tables = _reasons(key)


@lru_cache(maxsize=64)
def _reasons(
    critics: tuple[tuple[str, tuple[tuple[float, str], ...] | None], ...],
) -> tuple[tuple[str, ...], tuple[_Rejections, ...]]:
    """Reasons of critics given as (name, sorted rejections or None), built once per list (a
    planner is built for every configuration of a sweep; the tables are only read)."""
    names = list(STATUS_NAMES)
    tables = []
    for name, given in critics:
        listed = {} if given is None else dict(given)
        for reason in (name,) if given is None else listed.values():
            if reason not in names:
                names.append(reason)
        codes = np.array(sorted(listed), dtype=np.float64)
        if np.any(codes >= 0.0):
            msg = f"critic {name!r} lists non-negative rejecting costs {codes}"
            raise ValueError(msg)
        index = np.array([names.index(listed[c]) for c in codes.tolist()], dtype=np.int8)
        own = names.index(name) if given is None else -1
        own_status = own if own < len(STATUS_NAMES) else int(SampleStatus.RULE)
        tables.append(_Rejections(codes, _status_of(index), index, (own_status, own)))
    if len(names) > np.iinfo(np.int8).max:
        msg = f"{len(names)} rejection reasons do not fit a SampleSet's int8 index"
        raise ValueError(msg)
    return tuple(names), tuple(tables)


def _status_of(reason: NDArray[np.int8]) -> NDArray[np.int8]:
    """The status of each reason index: its own below len(STATUS_NAMES), else RULE."""
    return np.where(reason < len(STATUS_NAMES), reason, SampleStatus.RULE).astype(np.int8)


@dataclass(frozen=True, slots=True)
class Scored:
    """Per-sample outcome: raw critic values (NaN where a critic did not run), totals, status,
    and the reason index of each sample (its status unless a plugin critic rejected it)."""

    terms: F64
    total: F64
    status: NDArray[np.int8]
    reason: NDArray[np.int8]

    def best(self) -> int:
        """Return the index of the first sample of the lowest total among the kept ones, or -1."""
        kept = np.flatnonzero(self.status == SampleStatus.KEPT)
        if kept.size == 0:
            return -1
        return int(kept[int(np.argmin(self.total[kept]))])


def score_samples(
    critics: Sequence[CriticLike],
    scales: Sequence[float],
    reasons: Reasons,
    batch: Batch,
    status: NDArray[np.int8],
) -> Scored:
    """Run ``critics`` in order, with this cycle's ``scales``, over the samples whose ``status``
    is KEPT (with rollouts in ``batch``).

    Returns the raw values, the totals (the rejecting cost for a rejected sample, NaN for one
    never scored), the statuses and the reasons after the critics.
    """
    n = status.shape[0]
    status = status.copy()
    reason = status.copy()
    alive = status == SampleStatus.KEPT
    terms = np.full((n, len(critics)), np.nan)
    total = np.where(alive, 0.0, np.nan)
    for c, critic in enumerate(critics):
        scale = scales[c]
        if scale == 0.0 or not alive.any():
            continue
        raw = np.where(alive, critic.score(batch, alive), np.nan)
        terms[:, c] = raw
        rejected = raw < 0.0
        if rejected.any():
            codes = raw[rejected]
            _reject(reasons.tables[c], critic.name, codes, rejected, status, reason)
            total[rejected] = codes
            alive &= ~rejected
        # the original multiplies only non-zero costs; J += cost in critic order (a grid never
        # prepared scores DBL_MAX, whose product overflows to inf as the original's does)
        with np.errstate(over="ignore"):
            scaled = np.where(raw != 0.0, raw * scale, raw)
        np.add(total, scaled, out=total, where=alive)
    return Scored(terms, total, status, reason)


def _reject(
    table: _Rejections,
    name: str,
    codes: F64,
    rejected: NDArray[np.bool_],
    status: NDArray[np.int8],
    reason: NDArray[np.int8],
) -> None:
    """Mark the ``rejected`` samples with the status and reason of their rejecting ``codes``."""
    if table.own[1] >= 0:
        status[rejected], reason[rejected] = table.own
        return
    if table.codes.size == 0:
        msg = f"critic {name!r} lists no rejecting costs but rejected with {np.unique(codes)}"
        raise ValueError(msg)
    at = np.minimum(np.searchsorted(table.codes, codes), table.codes.size - 1)
    if not np.array_equal(table.codes[at], codes):
        msg = f"critic {name!r} rejected with costs it does not list: {np.unique(codes)}"
        raise ValueError(msg)
    status[rejected] = table.status[at]
    reason[rejected] = table.reason[at]
