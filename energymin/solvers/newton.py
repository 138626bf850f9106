"""Newton's method with the structured exact Hessian and a backtracking line search.

Each iteration takes the Hessian of
:func:`energymin.solvers.hessian.minimiser_hessian` (the structured exact
one, from 21 Hessian-vector products of the lifted energy in one batched
trace, :mod:`energymin.solvers.reduced_hessian`; forward differences of the
gradient below :data:`~energymin.solvers.hessian.STRUCTURED_FROM` unknowns,
where they cost less), makes it positive definite by
:func:`~energymin.solvers.hessian.modified_cholesky` (H + tau D, D the
bending diagonal estimate), and steps along p = -(H + tau D)^-1 g.  Beyond
:data:`~energymin.solvers.hessian.MAX_DENSE` unknowns no dense Hessian is
formed: the step is that of the sparse KKT system of the lifted Lagrangian
(:func:`energymin.solvers.kkt_newton.kkt_direction`, O(n) per iteration),
shifted until it is a descent direction of positive curvature, and no
factor is kept.  The step
length is backtracked from 1 by halving until the point is admissible
(:meth:`~energymin.solvers.problem.Problem.admissible`), its energy finite,
and the Armijo condition E(x + a p) <= E(x) + c1 a g.p holds.  Close to the
minimum the decrease of a Newton step falls below the rounding of the
energy (a tether's is ~1e5 pN nm): a full step whose predicted decrease
-g.p / 2 is below :data:`ROUNDING` |E| is accepted when it is admissible and
lowers the convergence measure instead.

A factor is reused while it serves (:class:`HessianMemory`): each
iteration first tries the full step of the last factor, kept if it passes
the Armijo test and shrinks the convergence measure by at least
:data:`REUSE_GAIN`; otherwise a fresh Hessian is taken where that step led
(or where it started).  A step costs a gradient, a Hessian 3.5 of them at
100 nodes and 50 at 400 (docs/accuracy.md), so a stale factor that still
converges fast is the cheaper one.  The memory outlives a call: the outer
loops of a solve (pole multiplier, edge radius, linker fixed point, ring)
change the problem little between their minimisations, and each new
minimisation starts with the last factor of the same node distribution.

It stops by the rule of the L-BFGS minimiser
(:func:`energymin.solvers.stopping.scaled_gradient` <= gtol, judged by
:func:`~energymin.solvers.stopping.conclude`) and returns a
:class:`~energymin.solvers.result.Minimum` with its iteration log and the
number of Hessians.  :func:`energymin.solvers.minimizer.minimize` calls it
for ``method="newton"`` (from the start) and ``method="lbfgs-newton"``
(L-BFGS to :data:`POLISH_FROM`, then Newton).
"""

import numpy
from autograd import value_and_grad
from scipy.linalg import cho_solve

from energymin.solvers.hessian import MAX_DENSE, minimiser_hessian, modified_cholesky
from energymin.solvers.kkt_newton import kkt_direction
from energymin.solvers.stopping import conclude, scaled_gradient
from energymin.solvers.threads import single_threaded_blas

__all__ = ["newton", "HessianMemory", "POLISH_FROM", "ROUNDING", "ARMIJO", "MAX_HALVINGS", "REUSE_GAIN", "PATIENCE"]

#: The scaled gradient at which ``method="lbfgs-newton"`` hands over from
#: L-BFGS to Newton (or the solve's own gtol if looser).
POLISH_FROM = 1e-2
#: Predicted decrease, relative to |E|, below which the energy cannot tell
#: a better point from a worse one.
ROUNDING = 1e-12
#: The Armijo constant c1.
ARMIJO = 1e-4
#: Step halvings tried before the line search gives up.
MAX_HALVINGS = 40
#: A stale factor's step is kept if it divides the convergence measure by at least this.
REUSE_GAIN = 4.0
#: Newton iterations of one call after which it gives up as stalled (and
#: :func:`energymin.solvers.minimizer.minimize` hands over to L-BFGS).  The
#: bench problems need at most 9 in a call; on the extremes suite's coat
#: C = 0.03 1/nm, kappa 150 kBT, lambda0 1e-4, Newton crept on in tiny steps
#: through an indefinite region for the whole budget of 20000 iterations
#: (17680 Hessians, 154 s) where L-BFGS converges in 4068.
PATIENCE = 50


class HessianMemory:
    """The last modified-Hessian factor, kept for the node distribution it was taken on.

    Carried by :class:`energymin.solvers.mechanics.Tally` over the
    minimisations of one solve; any factor of another distribution (a new
    stage) is not offered.
    """

    def __init__(self):
        self._dt = None
        self._factor = None

    def get(self, dt):
        """The (n, n) lower Cholesky factor kept for ``dt``, or None."""
        if self._dt is not None and self._dt.shape == numpy.shape(dt) and numpy.array_equal(self._dt, dt):
            return self._factor
        return None

    def put(self, dt, factor):
        """Keep ``factor`` (L, with L L^T the modified Hessian) for distribution ``dt``."""
        self._dt = numpy.array(dt, float, copy=True)
        self._factor = factor

    def forget(self):
        self._dt = self._factor = None


def newton(problem, x0, gtol, maxiter, log=None, counts=(0, 0), memory=None):
    """Minimise ``problem.energy`` by modified Newton steps from ``x0``.

    Parameters
    ----------
    problem : Problem
    x0 : (n,) float
        Starting segment angles, rad (admissible).
    gtol : float
        Tolerance on :func:`~energymin.solvers.stopping.scaled_gradient`.
    maxiter : int
        Newton iterations allowed.
    log : (list, list) or None
        Energies and measures of iterations before this run (a polish
        continues L-BFGS's log); extended in place.
    counts : (int, int)
        Iterations and evaluations spent before this run, added to the result's.
    memory : HessianMemory or None
        A factor to start from and to leave for the next call (default: a
        fresh memory for this call only).

    Returns
    -------
    Minimum
        ``hessians`` counts the Hessians taken (at most one per iteration).
    """
    vg = value_and_grad(problem.energy)
    memory = memory if memory is not None else HessianMemory()
    energies, measures = log if log is not None else ([], [])
    x = numpy.asarray(x0, float).copy()
    value, grad = vg(x)
    nfev = 1
    nit = nhess = 0
    why = "newton: converged"
    measure = scaled_gradient(problem, x, grad)

    def record(point, v, g):
        nonlocal x, value, grad, nit, measure
        x, value, grad = point, v, g
        nit += 1
        measure = scaled_gradient(problem, x, grad)
        energies.append(float(value))
        measures.append(measure)

    def try_step(p, step, slope):
        """(point, energy, gradient) of x + step p if it is admissible, finite and
        acceptable: Armijo, or, where the full step's predicted decrease -slope/2 is
        below the energy's rounding, a lower convergence measure; else None."""
        nonlocal nfev
        trial = x + step * p
        if not problem.admissible(trial):
            return None
        v, g = vg(trial)
        nfev += 1
        if not (numpy.isfinite(v) and numpy.all(numpy.isfinite(g))):
            return None
        if v <= value + ARMIJO * step * slope:
            return trial, v, g
        if -0.5 * slope <= ROUNDING * abs(value) and scaled_gradient(problem, trial, g) < measure:
            return trial, v, g
        return None

    with single_threaded_blas():
        while measure > gtol:
            if nit >= maxiter:
                why = "newton: iteration budget spent"
                break
            if nit >= PATIENCE:
                why = f"newton: not converged in {PATIENCE} iterations"
                break
            stale = memory.get(problem.dt) if x.size <= MAX_DENSE else None
            if stale is not None:
                # the full step of the last factor: kept if it converges fast
                p = -cho_solve((stale, True), grad, check_finite=False)
                slope = float(grad @ p)
                got = try_step(p, 1.0, slope) if slope < 0 else None
                if got is not None:
                    before = measure
                    record(*got)
                    if measure * REUSE_GAIN <= before or measure <= gtol or nit >= maxiter:
                        continue
                memory.forget()
            nhess += 1
            if x.size > MAX_DENSE:
                p, _, tau, _ = kkt_direction(problem, x, problem.hessian_diagonal(x))
                if p is None:
                    why = f"newton: no shift up to {tau:.3g} of the diagonal gave a descent direction (sparse KKT)"
                    break
            else:
                H = minimiser_hessian(problem, x)
                L, tau = modified_cholesky(H, problem.hessian_diagonal(x))
                if L is None:
                    why = ("newton: the Hessian is not finite" if not numpy.all(numpy.isfinite(H))
                           else f"newton: no shift up to {tau:.3g} of the diagonal made the Hessian positive definite")
                    break
                memory.put(problem.dt, L)
                p = -cho_solve((L, True), grad, check_finite=False)
            slope = float(grad @ p)
            step, accepted = 1.0, None
            for _ in range(MAX_HALVINGS):
                accepted = try_step(p, step, slope)
                if accepted is not None:
                    break
                step *= 0.5
            if accepted is None:
                why = "newton: the line search found no lower admissible point"
                break
            record(*accepted)
    return conclude(problem, x, value, grad, gtol, iterations=counts[0] + nit, evaluations=counts[1] + nfev,
                    why=why, log=(energies, measures), spent=nit >= maxiter and measure > gtol, hessians=nhess)
