"""Compiled kernels with numba, cached on disk so that a run does not compile at start-up.

``kernel(fn)`` is ``numba.njit(cache=True)`` where numba can store its cache: next to the
source (``__pycache__``), else in numba's user-wide cache directory (``NUMBA_CACHE_DIR`` or
``~/.cache/numba``). An installation where neither is writable still works: the kernel is
then compiled in memory at first use (slower start-up, same results), never an error.
Kernels are compiled without fast-math and with numpy's error model (x / 0 is inf or NaN,
not an exception), so they do the same IEEE operations, in the order written, as the numpy
engines they replace (tests compare them for exact equality).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, TypeVar

import numba
from numba.core.errors import NumbaWarning

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """``fn`` compiled (nopython, no fast-math), with an on-disk cache when one is possible."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", NumbaWarning)
            return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    except (RuntimeError, NumbaWarning):  # no writable cache location: compile in memory
        return numba.njit(cache=False, nogil=True, error_model="numpy")(fn)
