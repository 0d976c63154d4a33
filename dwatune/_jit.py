"""The one place numba is configured: every kernel is built by :func:`kernel`.

Kernels are cached on disk (``cache=True``), keep IEEE semantics (no fastmath, so results match
the plain reference implementations bit for bit where the maths is the same) and release the
GIL. ``NUMBA_DISABLE_JIT=1`` turns them back into Python, which the CI runs once.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])

_KERNELS: list[Any] = []


def kernel(func: F) -> F:
    """Compile ``func`` with dwatune's numba flags."""
    compiled = numba.njit(cache=True, fastmath=False, nogil=True)(func)
    _KERNELS.append(compiled)
    return cast(F, compiled)


def cache_cold() -> bool:
    """Whether none of the kernels imported so far has a compiled version on disk yet.

    True on the first run after installing (or after the cache was cleared), when the first
    call of each kernel compiles it; a look for numba's cache index files, nothing is compiled.
    False when the JIT is disabled.
    """
    # numba's dispatcher knows where its cache index lives (in-tree __pycache__, or the
    # user-wide or NUMBA_CACHE_DIR location when the package's folder is not writable).
    files = [getattr(getattr(k, "_cache", None), "_cache_file", None) for k in _KERNELS]
    paths = [getattr(f, "_index_path", None) for f in files]
    known = [p for p in paths if isinstance(p, str)]
    return bool(known) and not any(os.path.exists(p) for p in known)
