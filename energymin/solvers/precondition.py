"""Gauss-Newton preconditioning of the minimiser.

The unknowns are segment angles.  In them the bending energy is local (its
Hessian is nearly tridiagonal, of size kappa r / l), but every height is a
sum over all the segments outside it, z_i = -sum_{j >= i} l_j sin psi_j, so
the linker springs, the pole-height penalty and the like couple all
unknowns: their Hessians are dense, and with a diagonal scaling alone the
condition number of a linker-confined patch reached 1e5 (1,880 L-BFGS
iterations for a 0.1 pN force at 200 nodes).

Each term may supply a positive semi-definite Gauss-Newton estimate of its
Hessian from the linearisation of the geometry
(:mod:`energymin.solvers.linearisation`): d z / d psi and d H / d psi with
the segment lengths held fixed; the problem hands them over
(:meth:`~energymin.solvers.problem.Problem.hessian_estimates`).  Their sum
M is factorised, M = L L^T, and the minimiser works in y with
x = x0 + L^-T y, where the Hessian is close to the identity.  Where no term
has an estimate, or the factorisation fails, the Hessian diagonal estimate
(:meth:`~energymin.solvers.problem.Problem.hessian_diagonal`) is used
instead.

``kind="hessian"`` uses the problem's own Hessian instead
(:func:`energymin.solvers.hessian.minimiser_hessian`: the structured exact
Hessian, from 21 Hessian-vector products of the lifted energy in one
batched trace, or forward differences below a few hundred unknowns), made
positive definite by adding a multiple of the
Hessian diagonal estimate (:func:`energymin.solvers.hessian.modified_cholesky`);
the minimiser refreshes it, like the Gauss-Newton estimate, at each
restart and each stage.
"""

import numpy
from scipy.linalg import cho_factor, solve_triangular

# MAX_DENSE: the largest number of unknowns for a dense Hessian or
# factorisation (O(n^3)); beyond it the diagonal estimate is used.
from energymin.solvers.hessian import MAX_DENSE, minimiser_hessian, modified_cholesky

__all__ = ["gauss_newton", "Preconditioner", "MAX_DENSE"]


def gauss_newton(problem, x):
    """The sum of the terms' Gauss-Newton Hessian estimates at x, or None.

    Parameters
    ----------
    problem : Problem
    x : (n,) float
        Segment angles, rad.

    Returns
    -------
    M : (n, n) float or None
        pN nm / rad^2, symmetrised; None if no term has an estimate or
        n > MAX_DENSE.
    """
    x = numpy.asarray(x, float)
    if x.size > MAX_DENSE:
        return None
    estimates = problem.hessian_estimates(x)
    if not estimates:
        return None
    M = sum(estimates.values())
    return 0.5 * (M + M.T)


class Preconditioner:
    """The change of variables x = x0 + S y used inside the minimiser.

    ``S = L^-T`` from the Cholesky factor of the Gauss-Newton estimate
    (scaled by the energy scale), or a diagonal S from the Hessian diagonal
    estimate.

    Parameters
    ----------
    problem : Problem
    x0 : (n,) float
    kind : {"gauss-newton", "hessian", "diagonal"}
        "hessian" falls back to "gauss-newton" beyond :data:`MAX_DENSE`
        unknowns or where the Hessian is not finite.
    memory : HessianMemory or None
        With "hessian": a factor kept from an earlier minimisation on the same
        node distribution is used instead of a new Hessian, and a new one is
        kept there (:class:`energymin.solvers.newton.HessianMemory`).

    Attributes
    ----------
    kind : str
        The change of variables in use ("gauss-newton", "hessian" or "diagonal").
    hessians : int
        Hessians taken (0 or 1).
    """

    def __init__(self, problem, x0, kind="gauss-newton", memory=None):
        self.x0 = numpy.asarray(x0, float).copy()
        self.kind = "diagonal"
        self._chol = None
        self.hessians = 0
        if kind == "hessian" and self.x0.size <= MAX_DENSE:
            L = None if memory is None else memory.get(problem.dt)
            if L is None:
                self.hessians = 1
                L, _ = modified_cholesky(minimiser_hessian(problem, self.x0),
                                         problem.hessian_diagonal(self.x0))
                if L is not None and memory is not None:
                    memory.put(problem.dt, L)
            if L is not None:
                self._chol = L / numpy.sqrt(problem.kappa)  # of the Hessian of E / kappa
                self.kind = "hessian"
        if kind in ("gauss-newton", "hessian") and self._chol is None:
            M = gauss_newton(problem, self.x0)
            if M is not None:
                M = M / problem.kappa
                d = numpy.diag(M)
                M = M + 1e-10 * numpy.diag(numpy.maximum(d, 1e-300))
                try:
                    self._chol = cho_factor(M, lower=True, check_finite=False)[0]
                    self.kind = "gauss-newton"
                except numpy.linalg.LinAlgError:
                    self._chol = None
        if self._chol is None:
            diagonal = problem.hessian_diagonal(self.x0)
            # A unit step in y turns no segment by more than 1 rad.
            self._scale = numpy.sqrt(numpy.min(diagonal) / diagonal)

    def to_x(self, y):
        """Unknowns from the scaled variables."""
        if self._chol is None:
            return self.x0 + y * self._scale
        return self.x0 + solve_triangular(self._chol, y, lower=True, trans="T", check_finite=False)

    def gradient(self, g):
        """Gradient in y from the gradient in x (S^T g)."""
        if self._chol is None:
            return g * self._scale
        return solve_triangular(self._chol, g, lower=True, check_finite=False)
