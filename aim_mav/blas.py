"""One BLAS thread: every matrix aim-mav multiplies is tiny.

The largest products per 50 ms window are GCC lag tables, (30 x 294) x (294 x 31)
complex, and the filter's 6 x 6 matrices. Multi-threaded BLAS (numpy's OpenBLAS starts
one thread per core) cannot split such work usefully; its worker threads instead spin
between calls and need waking after the capture thread's pauses. Measured on the live
pipeline (tools/soak_run.py, 2 cores, one busy with other work): 31 -> 10 ms wall per
window and 0.82 -> 0.19 of a core for the whole process, with one BLAS thread.

:func:`single_threaded_blas` limits the BLAS libraries numpy and scipy have loaded
(threadpoolctl: works after import, unlike OPENBLAS_NUM_THREADS, which is read at load
time). The CLI, the live runner and the evaluation workers call it; a library user who
wants otherwise can call ``threadpoolctl.threadpool_limits`` after us.
"""

from __future__ import annotations

__all__ = ["single_threaded_blas"]

_done = False


def single_threaded_blas() -> None:
    """Limit BLAS to one thread for the rest of the process (idempotent, cheap after the first call)."""
    global _done
    if _done:
        return
    import numpy  # noqa: F401  (load numpy's BLAS before limiting it)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    _done = True
