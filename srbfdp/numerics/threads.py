"""BLAS threads off for the small-matrix work of the inference and the fits.

Our linear algebra is thousands of tiny problems (2-10 unknowns). Multithreaded OpenBLAS spins
its threads up for each, and on a loaded machine that costs milliseconds a call (a predict fit
went from 1.6 s to 3-4.5 s); one thread is faster for this shape of work.
"""

from __future__ import annotations

import contextlib
import functools


@contextlib.contextmanager
def single_blas_thread():
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # a declared dependency; without it, run as the environment says
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def one_blas_thread(fn):
    """Decorator: run ``fn`` with one BLAS thread."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with single_blas_thread():
            return fn(*args, **kwargs)

    return wrapper
