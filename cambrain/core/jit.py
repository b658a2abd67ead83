"""Compiled kernels with numba, cached on disk so that a run does not compile at start-up.

``kernel(fn)`` is ``numba.njit(cache=True)`` where numba can store its cache: next to the
source (``__pycache__``), else in numba's user-wide cache directory (``NUMBA_CACHE_DIR`` or
``~/.cache/numba``). An installation where neither is writable still works: the kernel is
then compiled in memory at first use (slower start-up, same results), never an error.
Kernels are compiled without fast-math and with numpy's error model (x / 0 is inf or NaN,
not an exception), so they do the same IEEE operations, in the order written, as the numpy
engines they replace (tests compare them for exact equality).

numba itself (about 0.55 CPU-s and 55 MiB to import and set up, LLVM included) is
imported only when a kernel is first called: a command that never runs one (``cambrain
check`` of a bad scenario, ``--help``) does not pay for it.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable
from typing import Any


class Kernel:
    """A function compiled by numba on its first call (and then called directly: its
    module's global name is rebound to the dispatcher, so that callers who look the kernel
    up as ``module.name`` skip this wrapper's Python frame, about 0.3 us a call)."""

    def __init__(self, fn: Callable[..., Any]) -> None:
        self.py_func = fn
        self.__name__, self.__doc__ = fn.__name__, fn.__doc__
        self._compiled: Any = None

    def compiled(self) -> Any:
        """The numba dispatcher (made on first use; kernels this one calls are made first
        and put in its module's namespace, where numba looks them up when compiling)."""
        if self._compiled is None:
            names = self.py_func.__code__.co_names
            namespace = self.py_func.__globals__
            for name in names:
                other = namespace.get(name)
                if isinstance(other, Kernel) and other is not self:
                    namespace[name] = other.compiled()
            self._compiled = _njit(self.py_func)
            if namespace.get(self.__name__) is self:  # ``module.kernel(...)`` then calls
                namespace[self.__name__] = self._compiled  # numba without this frame
        return self._compiled

    def __call__(self, *args: Any) -> Any:
        return (self._compiled or self.compiled())(*args)

    def __getattr__(self, name: str) -> Any:  # the dispatcher's (signatures, _cache, ...)
        if name in ("py_func", "_compiled"):  # not yet set (copying, unpickling)
            raise AttributeError(name)
        return getattr(self.compiled(), name)


class _NoScipyLinalg:
    """An import finder that refuses ``scipy.linalg`` (see :func:`_import_numba`)."""

    @staticmethod
    def find_spec(name: str, path: Any = None, target: Any = None) -> None:
        if name == "scipy.linalg":
            raise ImportError("scipy.linalg is not imported for numba's BLAS check")


def _import_numba() -> None:
    """Import numba and its array implementations without scipy.linalg.

    numba probes for a BLAS once, by importing scipy.linalg (0.3 CPU-s and about 20 MiB,
    a third of what numba costs a run at start-up), and uses the answer only to pick
    np.convolve's and np.correlate's inner product (BLAS dot, else a loop); numba's
    linear algebra (np.dot, np.linalg) asks scipy again when a function using it is
    compiled. No kernel here uses any of these, so the probe is answered "no BLAS"
    unless scipy.linalg is already imported (then the probe costs nothing and runs).
    """
    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        return
    sys.meta_path.insert(0, _NoScipyLinalg)
    try:
        import numba.np.arraymath  # noqa: F401 - runs the probe now, refused
    finally:
        sys.meta_path.remove(_NoScipyLinalg)


def _njit(fn: Callable[..., Any]) -> Any:
    _import_numba()
    import numba
    from numba.core.errors import NumbaWarning

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", NumbaWarning)
            return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    except (RuntimeError, NumbaWarning):  # no writable cache location: compile in memory
        return numba.njit(cache=False, nogil=True, error_model="numpy")(fn)


def loaded() -> bool:
    """Whether numba is imported in this process already (so that one more kernel costs
    only its cache load, not numba's start-up)."""
    return "numba" in sys.modules


def kernel(fn: Callable[..., Any]) -> Kernel:
    """``fn`` compiled (nopython, no fast-math) at its first call, with an on-disk cache
    when one is possible."""
    return Kernel(fn)
