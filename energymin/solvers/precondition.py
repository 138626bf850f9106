"""Gauss-Newton preconditioning of the minimiser.

The unknowns are segment angles.  In them the bending energy is local (its
Hessian is nearly tridiagonal, of size kappa r / l), but every height is a
sum over all the segments outside it, z_i = -sum_{j >= i} l_j sin psi_j, so
the linker springs, the pole-height penalty and the like couple all
unknowns: their Hessians are dense, and with a diagonal scaling alone the
condition number of a linker-confined patch reached 1e5 (1,880 L-BFGS
iterations for a 0.1 pN force at 200 nodes).

Each term may supply a positive semi-definite *curvature* estimate from the
linearisation of the geometry (:class:`Linearisation`): d z / d psi and
d H / d psi with the segment lengths held fixed.  Their sum M is factorised,
M = L L^T, and the minimiser works in y with x = x0 + L^-T y, where the
Hessian is close to the identity.  Where no term has a curvature, or the
factorisation fails, the diagonal stiffness estimate is used instead.
"""

from collections import namedtuple

import numpy
from scipy.linalg import cho_factor, solve_triangular

__all__ = ["Linearisation", "linearise", "gauss_newton", "Preconditioner", "MAX_DENSE"]

#: Largest number of unknowns for the dense factorisation (O(n^3)); beyond
#: it the diagonal estimate is used.
MAX_DENSE = 1200

Linearisation = namedtuple("Linearisation", ["profile", "dz", "dH"])


def linearise(profile):
    """d z / d psi and d H / d psi at fixed segment lengths.

    Parameters
    ----------
    profile : Profile
        Geometry (numpy arrays) of n segments.

    Returns
    -------
    Linearisation
        ``dz`` : (n+1, n), upper triangular, dz_i/dpsi_j = -l_j cos psi_j for
        j >= i; ``dH`` : (n+1, n), bidiagonal: H_i depends on the two
        segments beside node i through c1 and through psibar in c2.
    """
    p = profile
    n = p.psi.shape[0]
    dz = -numpy.triu(numpy.ones((n + 1, n))) * (p.lengths * numpy.cos(p.psi))[None, :]
    dH = numpy.zeros((n + 1, n))
    h = p.cell_length
    i = numpy.arange(1, n)
    half_c2 = numpy.cos(p.psi_node[i]) / (2.0 * p.r[i])
    dH[i, i - 1] = -0.5 * (-1.0 / h[i] + half_c2)
    dH[i, i] = -0.5 * (1.0 / h[i] + half_c2)
    dH[0, 0] = -1.0 / h[0]  # pole: H = -c1 = -psi_0 / h_0
    dH[n, n - 1] = 0.5 / h[n]  # edge: c2 = 0, c1 = -psi_{n-1} / h_n
    return Linearisation(p, dz, dH)


def gauss_newton(problem, x):
    """The summed curvature estimate of the problem's terms at x, or None.

    Returns
    -------
    M : (n, n) float or None
        None if no term has a curvature or n > MAX_DENSE.
    """
    x = numpy.asarray(x, float)
    if x.size > MAX_DENSE:
        return None
    curvatures = [t.curvature for t in problem.terms.values() if getattr(t, "curvature", None)]
    if not curvatures:
        return None
    lin = linearise(problem.profile(x))
    M = sum(c(lin) for c in curvatures)
    return 0.5 * (M + M.T)


class Preconditioner:
    """The change of variables x = x0 + S y used inside the minimiser.

    ``S = L^-T`` from the Cholesky factor of the Gauss-Newton estimate
    (scaled by the energy scale), or a diagonal S from the stiffness
    estimate.

    Parameters
    ----------
    problem : Problem
    x0 : (n,) float
    kind : {"gauss-newton", "diagonal"}
    """

    def __init__(self, problem, x0, kind="gauss-newton"):
        self.x0 = numpy.asarray(x0, float).copy()
        self.kind = "diagonal"
        self._chol = None
        if kind == "gauss-newton":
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
            stiffness = problem.stiffness(self.x0)
            # A unit step in y turns no segment by more than 1 rad.
            self._scale = numpy.sqrt(numpy.min(stiffness) / stiffness)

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
