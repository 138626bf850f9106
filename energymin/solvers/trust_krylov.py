"""The second-order minimiser: scipy's trust-region Newton-Krylov method.

Exact Hessian-vector products come from autograd (a reverse-over-reverse
product, about three gradients' cost), in the same preconditioned unknowns
and with the same stopping rule (:mod:`energymin.solvers.stopping`) as the
L-BFGS minimiser (:func:`energymin.solvers.minimizer.minimize`, which calls
this one for ``method="trust-krylov"``).  It takes 10 to 20 Newton
iterations where L-BFGS takes 100 to 250, but each needs 5 to 10 Hessian
products; measured against L-BFGS it was slower on every bench problem
(docs/accuracy.md).
"""

import numpy
import autograd.numpy as anp
from autograd import value_and_grad
from autograd.differential_operators import hessian_vector_product
from scipy.optimize import minimize as _scipy_minimize

from energymin.solvers.precondition import Preconditioner
from energymin.solvers.stopping import conclude, scaled_gradient
from energymin.solvers.threads import single_threaded_blas

__all__ = ["trust_krylov"]


def trust_krylov(problem, x0, gtol, maxiter, precondition="gauss-newton"):
    """Trust-region Newton-Krylov in the preconditioned unknowns y, x = x0 + T y.

    Parameters
    ----------
    problem : Problem
    x0 : (n,) float
        Starting segment angles, rad.
    gtol : float
        Tolerance on :func:`~energymin.solvers.stopping.scaled_gradient`.
    maxiter : int
        Newton iterations allowed.
    precondition : {"gauss-newton", "diagonal"}
        The change of variables T (:class:`~energymin.solvers.precondition.Preconditioner`).

    Returns
    -------
    Minimum
        ``hessian_products`` counts the Hessian-vector products.
    """
    x0 = numpy.asarray(x0, float).copy()
    # A converged start (an outer loop's next minimisation, often) is returned
    # as it is: scipy checks no stopping rule before its first step, and on a
    # gradient near zero its subproblem solver (trlib) forms 0 * inf.
    value, grad = value_and_grad(problem.energy)(x0)
    if scaled_gradient(problem, x0, grad) <= gtol:
        return conclude(problem, x0, value, grad, gtol, iterations=0, evaluations=1,
                        why="already converged at the start", log=([], []), spent=False, hessian_products=0)
    precond = Preconditioner(problem, x0, precondition)
    n = x0.size
    # The change of variables as an explicit matrix, so that autograd can
    # differentiate through it twice (solve_triangular has no vjp).
    T = numpy.column_stack([precond.to_x(e) - x0 for e in numpy.eye(n)])
    scale = problem.kappa

    def f(y):
        return problem.energy(x0 + anp.dot(T, y)) / scale

    vg = value_and_grad(f)
    hvp = hessian_vector_product(f)
    diagonal = problem.hessian_diagonal(x0)
    state = {"nfev": 1, "nhev": 0, "last": None}  # the start check above
    energies, measures = [], []  # the iteration log

    def fun(y):
        state["nfev"] += 1
        x = x0 + T @ y
        if not problem.admissible(x):
            return 1e6 * (1.0 + abs(state["last"] or 0.0)), numpy.zeros_like(y)
        value, g = vg(y)
        if not numpy.isfinite(value) or not numpy.all(numpy.isfinite(g)):
            return 1e6 * (1.0 + abs(state["last"] or 0.0)), numpy.zeros_like(y)
        state["last"] = value
        return value, g

    def hessp(y, v):
        state["nhev"] += 1
        return hvp(y, v)

    def check(intermediate_result):
        x = x0 + T @ intermediate_result.x
        value, g = value_and_grad(problem.energy)(x)
        measure = scaled_gradient(problem, x, g, diagonal)
        energies.append(float(value))
        measures.append(measure)
        if measure <= gtol:
            raise StopIteration

    with single_threaded_blas():
        res = _scipy_minimize(
            fun, numpy.zeros(n), jac=True, hessp=hessp, method="trust-krylov",
            callback=check, options={"gtol": 0.0, "maxiter": maxiter},
        )
    x = x0 + T @ res.x
    value, grad = value_and_grad(problem.energy)(x)
    return conclude(problem, x, value, grad, gtol, iterations=res.nit, evaluations=state["nfev"],
                    why=f"scipy trust-krylov: {res.message}", log=(energies, measures), spent=res.nit >= maxiter,
                    hessian_products=state["nhev"])
