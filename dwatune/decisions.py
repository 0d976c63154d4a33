"""Decisions as plain data: the JSON ``dwatune tick --json`` prints, and sample-set tallies."""

from __future__ import annotations

from typing import Any

import numpy as np

from dwatune.types import Decision, SampleSet, SampleStatus


def _num(value: float) -> float | None:
    """JSON has no NaN: a cost that was never computed is null."""
    return None if not np.isfinite(value) else float(value)


def status_counts(samples: SampleSet) -> dict[str, int]:
    """Return how many samples ended in each status, by lower-case status name (all listed)."""
    counts = np.bincount(samples.status.astype(np.intp), minlength=len(SampleStatus))
    return {s.name.lower(): int(counts[s.value]) for s in SampleStatus}


def chosen_terms(samples: SampleSet) -> dict[str, dict[str, float | None]]:
    """Return the chosen sample's cost terms: raw value, scale and scaled value, by term name."""
    if samples.chosen < 0:
        return {}
    row = samples.terms[samples.chosen]
    return {
        name: {
            "value": _num(row[i]),
            "scale": float(samples.term_scales[i]),
            "scaled": _num(row[i] * samples.term_scales[i]),
        }
        for i, name in enumerate(samples.term_names)
    }


def samples_to_dict(samples: SampleSet, rollouts: bool = False) -> dict[str, Any]:
    """Return every sample as columns (statuses by name, and the limit or critic that rejected
    each: ``reason``, ``"kept"`` for kept samples), plus the chosen rollout."""
    names = [SampleStatus(int(s)).name.lower() for s in samples.status]
    out: dict[str, Any] = {
        "vx": samples.vx.tolist(),
        "vy": samples.vy.tolist(),
        "omega": samples.omega.tolist(),
        "status": names,
        "reason": [samples.reason_names[int(r)] for r in samples.reasons()],
        "group": [samples.group_names[int(g)] for g in samples.group],
        "total": [_num(t) for t in samples.total],
        "terms": {
            name: [_num(v) for v in samples.terms[:, i]]
            for i, name in enumerate(samples.term_names)
        },
        "term_scales": dict(zip(samples.term_names, samples.term_scales.tolist(), strict=True)),
        "chosen": samples.chosen,
        "chosen_rollout": None
        if samples.chosen_rollout is None
        else samples.chosen_rollout.tolist(),
    }
    if rollouts and samples.rollouts is not None:
        out["rollouts"] = [r.tolist() for r in samples.rollouts]
    return out


def decision_to_dict(
    decision: Decision, samples: bool = False, rollouts: bool = False
) -> dict[str, Any]:
    """Return the decision as JSON-ready data; ``samples`` adds the whole sample set."""
    out: dict[str, Any] = {
        "command": {
            "vx": float(decision.command[0]),
            "vy": float(decision.command[1]),
            "omega": float(decision.command[2]),
        },
        "status": decision.status.value,
        "mode": decision.mode,
        "cost": _num(decision.cost),
        "timings_s": dict(decision.timings),
    }
    s = decision.samples
    if s is not None:
        out["samples_tried"] = len(s)
        out["sample_counts"] = status_counts(s)
        out["rejected_by"] = s.rejection_counts()
        out["chosen_index"] = s.chosen
        out["chosen_sample"] = (
            None
            if s.chosen < 0
            else [float(s.vx[s.chosen]), float(s.vy[s.chosen]), float(s.omega[s.chosen])]
        )
        out["cost_terms"] = chosen_terms(s)
        if samples:
            out["samples"] = samples_to_dict(s, rollouts)
    for key, value in decision.extras.items():
        out.setdefault("extras", {})[key] = (
            value.tolist() if isinstance(value, np.ndarray) else value
        )
    return out
