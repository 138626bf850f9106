"""The Cholesky factor of the Gauss-Newton Hessian estimate in O(n): the minimiser's change of variables.

The terms' estimates (:class:`energymin.physics.terms.GaussNewton`) sum to

    M = T + V^T W V,

T symmetric tridiagonal in the n segment angles, W = diag(w) weights on the
node heights, and V = -d z / d psi: row i of V holds u_j = l_j cos psi_j for
every segment j >= i outside node i (:mod:`energymin.solvers.linearisation`).
M is dense (a height reads every segment outside it), but below its band
it has rank one: for j >= k + 2,

    M[j, k] = u_j v_k,    v_k = u_k c_k,    c_k = w_0 + ... + w_k,

and so has its Cholesky factor, M = L L^T: ``L[j, k] = u_j p_k`` for
j >= k + 2, with the diagonal l_k and the subdiagonal b_k besides.  Column
by column, with sigma_k = p_0^2 + ... + p_k-2^2 and
s_k = u_k sigma_k + b_k-1 p_k-1 (the sum of L[k, m] p_m over m < k),

    l_k^2 = M[k, k] - u_k^2 sigma_k - b_k-1^2,
    p_k   = (v_k - s_k) / l_k,
    b_k   = (M[k+1, k] - u_k+1 s_k) / l_k:

the arithmetic of the dense Cholesky factorisation, grouped by the
structure, in O(n) (a loop over the nodes: 0.14 ms at 200 nodes, 0.8 ms at
1200, 3 ms at 5000).  L is the dense factor's L to rounding
(tests/test_precondition.py), so the minimiser takes the iterates it took
with the dense factorisation until rounding parts them.  That served up to
2026-12-22 (O(n^3), and only up to ``MAX_DENSE`` unknowns, beyond which
the diagonal estimate took the bench tether from 187 L-BFGS iterations at
800 nodes to 3017 at 1600: ``benchmarks/size_scaling.py`` at 32a99da).

The products the minimiser needs, L^-1 g and L^-T y, are solves with the
lower triangular banded matrix E of the forward substitution written with
the running sum tau_k = p_0 x_0 + ... + p_k-2 x_k-2 as an unknown,

    tau_k - tau_k-1 - p_k-2 x_k-2 = 0,
    u_k tau_k + b_k-1 x_k-1 + l_k x_k = g_k,

interleaved (tau_k, x_k) node by node (band 3 below the diagonal): its
block of x in E^-1 is L^-1, and in E^-T it is L^-T.  LAPACK's ``tbtrs``
solves either in O(n): both together 25 us at 200 nodes, 84 us at 1200 and
0.33 ms at 5000, where the dense factor's two triangular solves were
O(n^2).
"""

import numpy
from numpy.linalg import LinAlgError
from scipy.linalg.lapack import dtbtrs

__all__ = ["GaussNewtonFactor", "REGULARISATION"]

#: Added to the diagonal, relative to M's own, as the dense factorisation did.
REGULARISATION = 1e-10


class GaussNewtonFactor:
    """The Cholesky factor L of M = T + V^T W V, in O(n).

    Parameters
    ----------
    estimate : GaussNewton
        The summed estimate (pN nm / rad^2, or divided by the energy scale).
    slope : (n,) float
        u = l cos psi of the segments, nm (:attr:`Linearisation.slope`).

    Raises
    ------
    numpy.linalg.LinAlgError
        When M (regularised by :data:`REGULARISATION` of its diagonal) is not
        positive definite: the caller falls back to the diagonal estimate.
    """

    def __init__(self, estimate, slope):
        u = numpy.asarray(slope, float)
        n = u.shape[0]
        diagonal = numpy.zeros(n) if estimate.diagonal is None else numpy.asarray(estimate.diagonal, float)
        upper = numpy.zeros(n - 1) if estimate.superdiagonal is None else numpy.asarray(estimate.superdiagonal, float)
        # the node n is the edge, whose height is 0: its weight never enters
        w = numpy.zeros(n) if estimate.heights is None else numpy.asarray(estimate.heights, float)[:n]
        v = u * numpy.cumsum(w)
        m_diagonal = diagonal + u * v  # M[k, k]
        m_diagonal = m_diagonal + REGULARISATION * numpy.maximum(m_diagonal, 1e-300)
        m_below = upper + u[1:] * v[:-1]  # M[k+1, k]
        ell, p, b = _structured_cholesky(m_diagonal.tolist(), m_below.tolist(), u.tolist(), v.tolist())
        # E in lower band storage: ab[i - j, j] = E[i, j], rows (tau_k, x_k) at (2k, 2k+1)
        ab = numpy.zeros((4, 2 * n))
        ab[0, 0::2] = 1.0
        ab[0, 1::2] = ell
        ab[1, 0::2] = u
        ab[2, 0:-2:2] = -1.0
        ab[2, 1:-2:2] = b[:-1]
        ab[3, 1:-4:2] = -p[:-2]
        self._band = numpy.asfortranarray(ab)  # as LAPACK reads it (no copy per solve)
        self._rhs = numpy.zeros(2 * n)

    def _solve(self, g, trans):
        rhs = self._rhs.copy()
        rhs[1::2] = g
        out, info = dtbtrs(self._band, rhs[:, None], uplo="L", trans=trans)
        if info != 0:
            raise LinAlgError(f"tbtrs: info {info}")
        return out[1::2, 0]

    def step(self, y):
        """L^-T y, (n,)."""
        return self._solve(numpy.asarray(y, float), "T")

    def transpose(self, g):
        """L^-1 g, (n,): the gradient in the variables y of x = x0 + L^-T y."""
        return self._solve(numpy.asarray(g, float), "N")

    def solve(self, g):
        """M^-1 g = L^-T L^-1 g, (n,)."""
        return self.step(self.transpose(g))


def _structured_cholesky(m_diagonal, m_below, u, v):
    """The recursion of the module docstring: (l, p, b), each (n,) (b's last entry 0).

    Plain Python floats: a loop over the nodes is the whole cost of a build.
    """
    n = len(m_diagonal)
    ell, p, b = [0.0] * n, [0.0] * n, [0.0] * n
    sigma = 0.0  # sum of p_m^2 over m <= k-2
    p_before = b_before = 0.0  # p_k-1, b_k-1
    for k in range(n):
        u_k = u[k]
        s = u_k * sigma + b_before * p_before
        square = m_diagonal[k] - u_k * u_k * sigma - b_before * b_before
        if not square > 0.0:
            raise LinAlgError(f"the Gauss-Newton estimate is not positive definite (pivot {k}: {square:g})")
        ell_k = square ** 0.5
        p_k = (v[k] - s) / ell_k
        b_k = (m_below[k] - u[k + 1] * s) / ell_k if k + 1 < n else 0.0
        ell[k], p[k], b[k] = ell_k, p_k, b_k
        sigma += p_before * p_before
        p_before, b_before = p_k, b_k
    return numpy.array(ell), numpy.array(p), numpy.array(b)
