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
(:meth:`~energymin.solvers.problem.Problem.gauss_newton`).  Their sum M
(a tridiagonal matrix plus weights on the node heights) is factorised,
M = L L^T, and the minimiser works in y with x = x0 + L^-T y, where the
Hessian is close to the identity.  Below :data:`FACTOR_FROM` = 200 unknowns
M is formed and factorised densely; from there its Cholesky factor comes
from the structure in O(n)
(:class:`~energymin.solvers.gauss_newton_factor.GaussNewtonFactor`), at any
size.  (Until 2026-12-22 the dense factorisation, O(n^3), served up to
``MAX_DENSE`` unknowns and the diagonal estimate beyond, which took the
bench tether from 187 iterations at 800 nodes to 3017 at 1600:
``python benchmarks/size_scaling.py`` at 32a99da.  The dense route is kept
below 200 unknowns, where it costs as little: under the structured factor
the extremes suite's coat of several minima, C = 0.03 1/nm at 100 nodes,
took another path, whose resampled profile crossed the axis.  The dense M
is summed from the terms' structured estimates, which rounds differently
from the per-term matrices summed before, so paths that sit at the
rounding floor moved below 200 unknowns as well: the extremes suite's
20-node tether stalled at a scaled gradient of 2.7e-6 against 1e-6 under
L-BFGS alone, and Newton finishes it, :func:`energymin.solvers.minimizer._polished`.)  Where no term has an estimate, or the
factorisation fails, the Hessian diagonal estimate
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
# factorisation (O(n^3)); beyond it the Hessian preconditioner uses Gauss-Newton.
from energymin.solvers.gauss_newton_factor import REGULARISATION, GaussNewtonFactor
from energymin.solvers.hessian import MAX_DENSE, minimiser_hessian, modified_cholesky

__all__ = ["gauss_newton", "gauss_newton_factor", "Preconditioner", "MAX_DENSE", "FACTOR_FROM"]

#: From this many unknowns the Gauss-Newton estimate's Cholesky factor comes
#: from its structure in O(n) (:class:`GaussNewtonFactor`); below, the dense
#: factorisation, which costs about as little there (the builds of both, per
#: node count: docs/performance.md, "Cost against size").
FACTOR_FROM = 200


def gauss_newton(problem, x):
    """The sum of the terms' Gauss-Newton Hessian estimates at x as a dense matrix, or None.

    O(n^2): for checks and studies; the minimiser factorises the estimate
    without forming it (:class:`Preconditioner`).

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
    found = problem.gauss_newton(x)
    if found is None:
        return None
    estimate, lin = found
    M = estimate.dense(lin)
    return 0.5 * (M + M.T)


def gauss_newton_factor(problem, x):
    """:class:`GaussNewtonFactor` of the Gauss-Newton estimate at x, scaled by
    ``1 / problem.kappa``; None when no term has an estimate or it is not
    positive definite."""
    found = problem.gauss_newton(numpy.asarray(x, float))
    if found is None:
        return None
    estimate, lin = found
    try:
        return GaussNewtonFactor(estimate.scaled(1.0 / problem.kappa), lin.slope)
    except numpy.linalg.LinAlgError:  # not positive definite
        return None


def _dense_gauss_newton(problem, x):
    # The lower Cholesky factor of the estimate over kappa, formed densely, or None.
    M = gauss_newton(problem, x)
    if M is None:
        return None
    M = M / problem.kappa
    M = M + REGULARISATION * numpy.diag(numpy.maximum(numpy.diag(M), 1e-300))
    try:
        return cho_factor(M, lower=True, check_finite=False)[0]
    except numpy.linalg.LinAlgError:
        return None


class Preconditioner:
    """The change of variables x = x0 + S y used inside the minimiser.

    ``S = L^-T`` from the Cholesky factor L of the Gauss-Newton estimate
    (scaled by the energy scale; dense below :data:`FACTOR_FROM` unknowns,
    :class:`GaussNewtonFactor` from there) or of the modified Hessian, or a
    diagonal S from the Hessian diagonal estimate.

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
        self._factor = None  # anything with step(y) = S y and transpose(g) = S^T g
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
                self._factor = _DenseFactor(L / numpy.sqrt(problem.kappa))  # of the Hessian of E / kappa
                self.kind = "hessian"
        if kind in ("gauss-newton", "hessian") and self._factor is None:
            if self.x0.size < FACTOR_FROM:
                L = _dense_gauss_newton(problem, self.x0)
                self._factor = None if L is None else _DenseFactor(L)
            else:
                self._factor = gauss_newton_factor(problem, self.x0)
            if self._factor is not None:
                self.kind = "gauss-newton"
        if self._factor is None:
            diagonal = problem.hessian_diagonal(self.x0)
            # A unit step in y turns no segment by more than 1 rad.
            self._factor = _DiagonalFactor(numpy.sqrt(numpy.min(diagonal) / diagonal))

    def to_x(self, y):
        """Unknowns from the scaled variables, (n,)."""
        return self.x0 + self._factor.step(y)

    def gradient(self, g):
        """Gradient in y from the gradient in x (S^T g), (n,)."""
        return self._factor.transpose(g)


class _DenseFactor:
    """S = L^-T of a dense lower Cholesky factor L: the interface of :class:`GaussNewtonFactor`."""

    def __init__(self, L):
        self._L = L

    def step(self, y):
        return solve_triangular(self._L, y, lower=True, trans="T", check_finite=False)

    def transpose(self, g):
        return solve_triangular(self._L, g, lower=True, check_finite=False)


class _DiagonalFactor:
    """S = diag(scale)."""

    def __init__(self, scale):
        self._scale = scale

    def step(self, y):
        return y * self._scale

    def transpose(self, g):
        return g * self._scale
