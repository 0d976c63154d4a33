"""The one place numba is configured: every kernel is built by :func:`kernel`.

Kernels are cached on disk (``cache=True``), keep IEEE semantics (no fastmath, so results match
the plain reference implementations bit for bit where the maths is the same) and release the
GIL. ``NUMBA_DISABLE_JIT=1`` turns them back into Python, which the CI runs once.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])


def kernel(func: F) -> F:
    """Compile ``func`` with dwatune's numba flags."""
    return cast(F, numba.njit(cache=True, fastmath=False, nogil=True)(func))
