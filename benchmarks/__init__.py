"""Benchmarks of CredalMap, one ``bench_<name>.py`` module each with a ``main()``.

Run them with ``python -m benchmarks [NAME...]``. Not part of the installed package.

The figures are single-core figures, so BLAS gets one thread, set here because this
runs before any benchmark imports numpy: multithreaded OpenBLAS spins on the small
matrices of the mapping filter and doubles its CPU time without making it faster.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
