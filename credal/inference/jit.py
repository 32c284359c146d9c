"""numba's ``njit`` for the L2U kernels, with its on-disk cache and a fallback without it.

Compiling the kernels takes seconds; numba's cache (``cache=True``) keeps the machine code
across processes, so only the first run on a machine pays it. numba stores the cache
beside the source when that folder is writable, else in the user's cache folder, or in
``$NUMBA_CACHE_DIR`` when set. Where none of them can be written, numba refuses to cache;
the kernels are then compiled in every process, with a warning that says how to fix it.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numba

OPTIONS: dict[str, Any] = {"nogil": True, "error_model": "numpy"}
"""``error_model="numpy"``: x/0 is ±inf and 0/0 NaN, as the message formulas expect
(numba's default raises ZeroDivisionError); ``nogil``: the service classifies from several
threads at once."""


class UncachedKernelWarning(RuntimeWarning):
    """No folder is writable for numba's cache: the kernels compile in every process."""


def compiled(function: Callable[..., Any]) -> Any:
    """``function`` compiled by numba on first call, its machine code cached on disk."""
    try:
        return numba.njit(cache=True, **OPTIONS)(function)
    except RuntimeError as error:  # numba: "cannot cache function ...: no locator available"
        warnings.warn(
            f"{error}; the L2U kernels are compiled anew in every process (about ten seconds): "
            "set NUMBA_CACHE_DIR to a writable folder",
            UncachedKernelWarning,
            stacklevel=2,
        )
        return numba.njit(cache=False, **OPTIONS)(function)
