"""``kernel(signature)``: an eagerly typed numba kernel that compiles on first use.

The public kernels have explicit signatures (C-contiguous float64 arrays), so numba never
compiles a new specialisation for some other input type at run time: a list or an int array
raises TypeError at once and the caller takes its checked path. Compiling them all at import
would cost every process the whole set; this wrapper compiles (or loads from numba's on-disk
cache) each kernel the first time it is called, then puts the compiled dispatcher in its
module's namespace so later calls go to it directly.
"""

from __future__ import annotations

import sys
from typing import Any, Callable

from numba import njit


class _LazyKernel:
    def __init__(self, fn: Callable[..., Any], signature: str, parallel: bool) -> None:
        self._fn = fn
        self._signature = signature
        self._parallel = parallel
        self._compiled: Any = None
        self.__name__ = fn.__name__
        self.__qualname__ = fn.__qualname__
        self.__doc__ = fn.__doc__
        self.__module__ = fn.__module__
        self.py_func = fn

    def compile(self) -> Any:
        """Compile now (or load from the cache) and return the numba dispatcher."""
        if self._compiled is None:
            self._compiled = njit(self._signature, cache=True, parallel=self._parallel)(self._fn)
            setattr(sys.modules[self._fn.__module__], self._fn.__name__, self._compiled)
        return self._compiled

    def __call__(self, *args: Any) -> Any:
        return (self._compiled or self.compile())(*args)


def kernel(signature: str, *, parallel: bool = False
           ) -> Callable[[Callable[..., Any]], _LazyKernel]:
    """Decorator: a numba kernel with this explicit signature, compiled on first call.
    ``parallel=True`` lets its ``prange`` loops (the batched kernels) use every core."""

    def wrap(fn: Callable[..., Any]) -> _LazyKernel:
        return _LazyKernel(fn, signature, parallel)

    return wrap
