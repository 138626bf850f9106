"""BLAS runs single-threaded inside the minimisers.

scipy's L-BFGS-B calls BLAS on vectors and matrices of the size of the
history; multithreaded OpenBLAS spends far longer waking its threads than
computing (measured: 7 ms per iteration at 100 unknowns on 2 busy cores,
negligible with one thread), so the minimisers run BLAS single-threaded,
the factorisation of their preconditioner included (an 800 x 800 Cholesky
took 1.07 s with the threads on two busy cores and 0.016 s with one).
"""

from threadpoolctl import ThreadpoolController

__all__ = ["single_threaded_blas"]

_THREADS = ThreadpoolController()


def single_threaded_blas():
    """A context manager that limits BLAS to one thread inside it."""
    return _THREADS.limit(limits=1, user_api="blas")
