"""The minimiser's stopping rule: a scale-free convergence measure and its verdict.

scipy's own stops (a small projected gradient, a small relative reduction
of the objective) depend on the scale of the energy, which spans many
orders between a near-flat patch under a small force and a tether.  The
minimisers here (:mod:`energymin.solvers.minimizer`) switch them off and
stop on :func:`scaled_gradient` alone: below ``gtol`` is *converged*, and
only that.
"""

import numpy

from energymin.solvers.result import IterationLog, Minimum

__all__ = ["scaled_gradient", "verdict", "conclude"]


def scaled_gradient(problem, x, grad, hessian_diagonal=None):
    """The convergence measure: a relative Newton correction of the angles.

    ``max_j |dE/dpsi_j| / D_j``, with ``D_j`` the Hessian diagonal estimate
    (:meth:`~energymin.solvers.problem.Problem.hessian_diagonal`), is the
    largest correction of a tangent angle that a Newton step would make; it
    is divided by the largest tangent angle of the shape, so it does not
    depend on the scale of the energy: a near-flat patch under 0.01 pN and a
    tether under 20 pN are judged alike.

    Parameters
    ----------
    problem : Problem
        Supplies the Hessian diagonal estimate when none is given.
    x : (n,) float
        Segment angles, rad.
    grad : (n,) float
        dE/dpsi at ``x``, pN nm / rad.
    hessian_diagonal : (n,) float, optional
        D, pN nm / rad^2 (default: the problem's at ``x``).

    Returns
    -------
    float
        Dimensionless.
    """
    x = numpy.asarray(x, float)
    d = problem.hessian_diagonal(x) if hessian_diagonal is None else hessian_diagonal
    size = max(float(numpy.max(numpy.abs(x))), 1e-12)
    return float(numpy.max(numpy.abs(grad) / d) / size)


def verdict(measure, gtol, energy):
    """Converged or not, and the words for it: converged means
    ``measure <= gtol`` at a finite energy.

    Parameters
    ----------
    measure : float
        :func:`scaled_gradient` at the end.
    gtol : float
        The tolerance on it.
    energy : float
        The energy at the end, pN nm (not finite: not converged).

    Returns
    -------
    converged : bool
    words : str
        ``"converged"`` or ``"not converged (scaled gradient ... > ...)"``.
    """
    converged = bool(measure <= gtol and numpy.isfinite(energy))
    words = "converged" if converged else f"not converged (scaled gradient {measure:.3g} > {gtol:.3g})"
    return converged, words


def conclude(problem, x, energy, grad, gtol, *, iterations, evaluations, why, log, spent, restarts=0,
             hessian_products=0, hessians=0):
    """The :class:`~energymin.solvers.result.Minimum` at the end of a run, judged by the scaled gradient.

    Parameters
    ----------
    problem : Problem
    x : (n,) float
        Segment angles at the end, rad.
    energy : float
        Energy there, pN nm.
    grad : (n,) float
        Its gradient, pN nm / rad.
    gtol : float
        The tolerance on :func:`scaled_gradient`.
    iterations, evaluations : int
        Spent over the run (and its restarts).
    why : str
        The method's own last words (scipy's message), appended to the verdict.
    log : (list of float, list of float)
        Energy (pN nm) and scaled gradient of each iteration.
    spent : bool
        The iteration budget ran out: the status of a run that did not
        converge is then ``"maxiter"``, otherwise ``"stalled"``.
    restarts, hessian_products, hessians : int
    """
    measure = scaled_gradient(problem, x, grad)
    converged, words = verdict(measure, gtol, energy)
    status = "converged" if converged else ("maxiter" if spent else "stalled")
    energies, measures = log
    return Minimum(
        x=x,
        energy=float(energy),
        scaled_gradient=float(measure),
        converged=converged,
        iterations=int(iterations),
        evaluations=int(evaluations),
        restarts=restarts,
        message=f"{words}; {why}",
        status=status,
        log=IterationLog(numpy.asarray(energies, float), numpy.asarray(measures, float)),
        hessian_products=int(hessian_products),
        hessians=int(hessians),
    )
