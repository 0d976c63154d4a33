"""Sweep axes: ``KEY=SPEC`` parsed into values (grids) or distributions (``--random``), and the
configurations they make (product, ``--zip``, or a seeded Latin hypercube)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from typing import Any

import numpy as np
import yaml

from dwatune.errors import UsageError

DISTRIBUTIONS = ("uniform", "loguniform", "int", "choice")
_EXAMPLES = "a list 1.0,1.5,2.0, a range 1.0:3.0:0.5 or log:0.01:1:5"
# Drawn floats keep this many significant digits: readable columns, same value on every run.
_DIGITS = 6


@dataclass(frozen=True, slots=True)
class Axis:
    """One swept key: its grid ``values``, or for ``--random`` a distribution ``kind`` with
    ``args`` (``uniform`` a, b; ``loguniform`` a, b; ``int`` a, b; ``choice`` the items)."""

    key: str
    spec: str
    values: tuple[Any, ...] = ()
    kind: str = ""
    args: tuple[Any, ...] = ()

    @property
    def random(self) -> bool:
        """Whether this axis is a distribution (only ``--random`` draws from it)."""
        return bool(self.kind)


def _scalar(text: str) -> Any:
    """A list item as YAML reads it (1 int, 1.5 float, true bool, else the string)."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text.strip()
    return text.strip() if value is None or isinstance(value, dict | list) else value


def _decimal(text: str, where: str) -> Decimal:
    try:
        value = Decimal(text.strip())
    except InvalidOperation:
        msg = f"{where}: {text!r} is not a number"
        raise UsageError(msg) from None
    if not value.is_finite():
        msg = f"{where}: {text!r} is not a finite number"
        raise UsageError(msg)
    return value


def _integral(*texts: str) -> bool:
    return all("." not in t and "e" not in t.lower() for t in texts)


def _range(parts: list[str], where: str) -> tuple[Any, ...]:
    """``a:b:step`` inclusive, computed in decimal so that 0.1 steps do not drift."""
    lo, hi, step = (_decimal(p, where) for p in parts)
    if step <= 0:
        msg = f"{where}: the step {parts[2]} must be positive"
        raise UsageError(msg)
    if hi < lo:
        msg = f"{where}: the range is reversed ({parts[0]} > {parts[1]}); write it low:high:step"
        raise UsageError(msg)
    count = int((hi - lo) / step) + 1
    values = [lo + i * step for i in range(count)]
    if _integral(*parts):
        return tuple(int(v) for v in values)
    return tuple(float(v) for v in values)


def _log(parts: list[str], where: str) -> tuple[float, ...]:
    """``log:a:b:n``: n values from a to b (both kept exactly), evenly spaced in log."""
    lo, hi = (float(_decimal(p, where)) for p in parts[:2])
    try:
        n = int(parts[2])
    except ValueError:
        n = 0
    if n < 1:
        msg = f"{where}: the count {parts[2]!r} must be a whole number of at least 1"
        raise UsageError(msg)
    if lo <= 0.0 or hi <= 0.0:
        msg = f"{where}: a log range needs positive ends"
        raise UsageError(msg)
    if hi < lo:
        msg = f"{where}: the range is reversed ({parts[0]} > {parts[1]}); write it log:low:high:n"
        raise UsageError(msg)
    if n == 1:
        return (lo,)
    inner = [float(f"{lo * (hi / lo) ** (i / (n - 1)):.12g}") for i in range(1, n - 1)]
    return (lo, *inner, hi)


def _distribution(kind: str, rest: str, where: str) -> tuple[Any, ...]:
    if kind == "choice":
        items = tuple(_scalar(p) for p in rest.split(",") if p.strip())
        if not items:
            msg = f"{where}: choice needs at least one item (choice:true,false)"
            raise UsageError(msg)
        return items
    parts = rest.split(":")
    if len(parts) != 2:
        msg = f"{where}: expected {kind}:LOW:HIGH"
        raise UsageError(msg)
    lo, hi = (_decimal(p, where) for p in parts)
    if hi <= lo:
        msg = f"{where}: the range is empty or reversed ({parts[0]} >= {parts[1]})"
        raise UsageError(msg)
    if kind == "int":
        if not _integral(*parts):
            msg = f"{where}: int:LOW:HIGH takes whole numbers"
            raise UsageError(msg)
        return (int(lo), int(hi))
    if kind == "loguniform" and lo <= 0:
        msg = f"{where}: loguniform needs positive ends"
        raise UsageError(msg)
    return (float(lo), float(hi))


def parse_axis(text: str) -> Axis:
    """Parse one ``KEY=SPEC``. Raises UsageError (one line, naming it) when malformed."""
    key, sep, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    where = f"--grid {text}"
    if not sep or not key or not spec:
        msg = f"{where}: expected KEY=SPEC with SPEC {_EXAMPLES}"
        raise UsageError(msg)
    head, _, rest = spec.partition(":")
    if head in DISTRIBUTIONS:
        return Axis(key, spec, kind=head, args=_distribution(head, rest, where))
    if head == "log":
        parts = rest.split(":")
        if len(parts) != 3:
            msg = f"{where}: expected log:LOW:HIGH:COUNT (log:0.01:1:5)"
            raise UsageError(msg)
        return Axis(key, spec, values=_log(parts, where))
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            msg = f"{where}: expected LOW:HIGH:STEP (1.0:3.0:0.5)"
            raise UsageError(msg)
        return Axis(key, spec, values=_range(parts, where))
    values = tuple(_scalar(p) for p in spec.split(",") if p.strip())
    if not values:
        msg = f"{where}: no values"
        raise UsageError(msg)
    return Axis(key, spec, values=values)


def _draw(axis: Axis, u: float) -> Any:
    """The value of ``axis`` at quantile ``u`` in [0, 1)."""
    if not axis.random:
        return axis.values[min(int(u * len(axis.values)), len(axis.values) - 1)]
    if axis.kind == "choice":
        return axis.args[min(int(u * len(axis.args)), len(axis.args) - 1)]
    lo, hi = axis.args
    if axis.kind == "int":
        return int(min(lo + math.floor(u * (hi - lo + 1)), hi))
    if axis.kind == "loguniform":
        value = math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
    else:
        value = lo + u * (hi - lo)
    return float(f"{value:.{_DIGITS}g}")


def configurations(
    axes: list[Axis], zip_: bool = False, random: int | None = None, seed: int = 0
) -> list[dict[str, Any]]:
    """Every configuration as ``{key: value}``, in a fixed order.

    Grids multiply (the last key varies fastest); ``zip_`` pairs equally long axes instead;
    ``random`` draws that many from a Latin hypercube seeded with ``seed`` (list axes are
    drawn as a choice). Raises UsageError for a distribution without ``--random`` or axes of
    different lengths with ``--zip``.
    """
    if random is not None:
        if random < 1:
            msg = f"--random {random}: expected at least 1 configuration"
            raise UsageError(msg)
        if not axes:
            return [{} for _ in range(random)]
        from scipy.stats import qmc

        points = qmc.LatinHypercube(d=len(axes), seed=np.random.default_rng(seed)).random(random)
        return [
            {a.key: _draw(a, float(u)) for a, u in zip(axes, row, strict=True)} for row in points
        ]
    for a in axes:
        if a.random:
            msg = f"--grid {a.key}={a.spec}: a distribution is drawn only with --random N"
            raise UsageError(msg)
    if zip_:
        lengths = {len(a.values) for a in axes}
        if len(lengths) > 1:
            shown = ", ".join(f"{a.key} {len(a.values)}" for a in axes)
            msg = f"--zip pairs values, so every key needs as many; found {shown}"
            raise UsageError(msg)
        return [
            dict(zip([a.key for a in axes], row, strict=True))
            for row in zip(*(a.values for a in axes), strict=True)
        ]
    keys = [a.key for a in axes]
    return [
        dict(zip(keys, row, strict=True)) for row in itertools.product(*(a.values for a in axes))
    ]


def set_value(value: Any) -> str:
    """``value`` written so that ``--set KEY=...`` reads it back as the same type (YAML)."""
    return str(yaml.safe_dump(value, default_flow_style=True)).removesuffix("\n...\n").strip()
