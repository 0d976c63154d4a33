"""base_local_planner's VelocityIterator: the velocity samples of one axis (planners.md section 1).

``min == max`` gives one sample. Otherwise ``n = max(2, n)`` values from ``min`` by a fixed step,
accumulated by repeated addition as the original does, the last one replaced by ``max`` itself so
that rounding never loses it; a 0 is inserted between a negative sample and a positive next one.
"""

from __future__ import annotations

import numpy as np

from dwatune._jit import kernel
from dwatune.types import F64


@kernel
def _velocity_samples_kernel(vmin: float, vmax: float, n: int) -> F64:
    if vmin == vmax:
        out = np.empty(1, dtype=np.float64)
        out[0] = vmin
        return out
    n = max(2, n)
    step = (vmax - vmin) / float(n - 1)
    buf = np.empty(n + 1, dtype=np.float64)
    k = 0
    nxt = vmin
    for _ in range(n - 1):
        cur = nxt
        nxt += step
        buf[k] = cur
        k += 1
        if cur < 0.0 and nxt > 0.0:
            buf[k] = 0.0
            k += 1
    buf[k] = vmax
    k += 1
    return buf[:k].copy()


def velocity_samples(vmin: float, vmax: float, n: int) -> F64:
    """Return the samples of ``[vmin, vmax]`` in order (float64; callers cast if they need to).

    Between ``n`` and ``n + 1`` values for ``vmin != vmax`` (``n`` raised to 2), one otherwise.
    The first is ``vmin``, the last exactly ``vmax``; if ``vmin > vmax`` the step is negative.
    """
    return _velocity_samples_kernel(float(vmin), float(vmax), int(n))
