"""A Newton direction beyond the dense limit, from the sparse KKT system of the lifted Lagrangian.

Beyond :data:`~energymin.solvers.hessian.MAX_DENSE` unknowns no dense
Hessian is formed.  The reduced Newton step p of the energy in the angles,
(Z^T W Z) p = -g (:mod:`energymin.solvers.reduced_hessian`), is the psi part
of the solution of the sparse KKT system in the lifted unknowns y,

    [ W + tau D   A^T ] [ d  ]   [ -(g, 0) ]
    [ A           0   ] [ mu ] = [    0    ],

A = dc/dy the constraint Jacobian, W the banded Hessian of the Lagrangian
(plus the L row and column), d = (p, du) with A d = 0, so du = U p and
d^T W d = p^T H p is the curvature of the energy along p, in O(n)
(Nocedal & Wright, Numerical Optimization, 2nd ed., chapter 16: the KKT
system of an equality-constrained quadratic program).  D
is the bending diagonal estimate on the psi block (zero on u): tau = 0
first, then :data:`BETA`, doubled (as in
:func:`~energymin.solvers.hessian.modified_cholesky`), until the step is a
descent direction (g . p < 0) along which the curvature p^T H p is
positive.  An LU gives no inertia, so a positive-definite reduced Hessian
is not checked, only the curvature along the step.

*The factorisation.*  scipy's own orderings fill the factors badly (COLAMD
with partial pivoting: 1.7e7 entries and 1.1 s at 2000 nodes on the bud,
``benchmarks/kkt_factor.py --colamd``).  Ordered node by node
(each node's psi, R, Z, A, then its segment's three multipliers; L and the
scale condition last) the matrix is banded but for L, and SuperLU told to
keep the diagonal pivots (``diag_pivot_thresh=0``) keeps that band (2.7e5
entries, 25 ms at 2000 nodes; 6.8e5 and 80 ms at 5000).  A u unknown that
no term reads twice (Z without linkers or a pole term) has a zero diagonal
in W, and without help the factors filled where it made SuperLU pivot (the
small force at 2000 nodes: 4.8e7 entries, 8 s) or lost accuracy (the
confined force: residual 4e-6).  The augmented-Lagrangian term rho A^T A
added to W (which changes no solution, A d = 0) fills those diagonals, rho
scaled per kind of row to the size of the psi block's diagonal, and one
step of iterative refinement takes the residual to 1e-15 of the right-hand
side (all measured while developing, at load ~7).
"""

import numpy
from scipy.sparse import bmat, diags
from scipy.sparse.linalg import splu

from energymin.solvers.reduced_hessian import LiftedEnergy, coloured_products, lagrangian_hessian, multipliers

__all__ = ["kkt_direction", "kkt_blocks", "BETA", "MAX_SHIFTS", "RESIDUAL"]

#: First shift tried after tau = 0, in units of the diagonal estimate D.
BETA = 1e-3
#: Shifts tried (doubling) before giving up.
MAX_SHIFTS = 60
#: Largest residual of the KKT solve accepted, relative to the right-hand side.
RESIDUAL = 1e-8


def _node_order(lifted):
    """The permutation of the KKT unknowns (y, then the 3n + 1 multipliers) node by node."""
    n = lifted.n
    segment = numpy.arange(n) + 0.5  # a segment's multipliers after its inner node
    key = numpy.concatenate([lifted.node, [numpy.inf], segment, segment, segment, [numpy.inf]])
    return numpy.argsort(key, kind="stable")


def _augmentation(W, lifted, y, area):
    """rho per constraint row: the psi block's typical diagonal over the square of the row's scale."""
    n = lifted.n
    typical = float(numpy.median(numpy.abs(W.diagonal()[:n])))
    scale = float(y[-1])  # L, nm: the size of R and Z changes per rad
    end = area if lifted.condition == "area" else scale
    return numpy.concatenate([numpy.full(2 * n, typical / scale**2), numpy.full(n, typical / area**2),
                              [typical / end**2]])


def kkt_blocks(problem, x):
    """The blocks of the KKT system at ``x``, and the order it is factorised in.

    Parameters
    ----------
    problem : Problem or ClampedProblem
    x : (n,) float
        Segment angles, rad.

    Returns
    -------
    gradient : (n,) float
        dE/dpsi at x (the reduced gradient), pN nm / rad.
    W : (m, m) scipy.sparse.csc_matrix
        The Hessian of the lifted Lagrangian, m = 4 n + 1 unknowns.
    A : (m_c, m) scipy.sparse matrix
        The constraints' Jacobian dc/dy.
    augmented : (m, m) scipy.sparse.csc_matrix
        W + A^T diag(rho) A, the block the shift is added to.
    order : (m + m_c,) int
        The node-by-node order of the rows and columns of
        [[augmented, A^T], [A, 0]].
    """
    x = numpy.asarray(x, float)
    lifted = LiftedEnergy(problem)
    y = lifted.lift(x)
    gradient, products, colour = coloured_products(lifted, y)
    lam, g, jacobian = multipliers(lifted, y, gradient)
    W = lagrangian_hessian(lifted, y, lam, products=(products, colour)).tocsc()
    A = jacobian.matrix()
    area = float(y[4 * lifted.n - 1])  # A_n
    augmented = (W + A.T @ diags(_augmentation(W, lifted, y, area)) @ A).tocsc()
    return g, W, A, augmented, _node_order(lifted)


def kkt_direction(problem, x, scale):
    """The (shifted) reduced Newton direction at ``x`` from the sparse KKT system.

    Parameters
    ----------
    problem : Problem or ClampedProblem
    x : (n,) float
        Segment angles, rad.
    scale : (n,) float
        Positive diagonal D of the shift, pN nm / rad^2 (the bending
        estimate :meth:`~energymin.solvers.problem.Problem.hessian_diagonal`).

    Returns
    -------
    p : (n,) float or None
        The direction, rad; None if no shift up to 2^(MAX_SHIFTS - 2) BETA gave a
        descent direction of positive curvature, or the system is singular.
    gradient : (n,) float
        dE/dpsi at x (the reduced gradient), pN nm / rad.
    tau : float
        The shift used (units of D); the last one tried where p is None.
    curvature : float
        p^T H p, the unshifted curvature along p, pN nm.
    """
    g, W, A, augmented, order = kkt_blocks(problem, x)
    n, m = g.size, W.shape[0]
    D = diags(numpy.concatenate([numpy.asarray(scale, float), numpy.zeros(m - n)]))
    rhs = numpy.concatenate([-g, numpy.zeros(m - n), numpy.zeros(A.shape[0])])[order]
    tau = 0.0
    p, curvature = None, float("nan")
    for k in range(MAX_SHIFTS):
        if k:
            tau = max(2.0 * tau, BETA)
        K = bmat([[augmented + tau * D, A.T], [A, None]], format="csr")[order][:, order].tocsc()
        d = _solve(K, rhs)
        if d is not None:
            step = numpy.empty_like(d)
            step[order] = d
            step = step[:m]
            curvature = float(step @ (W @ step))
            if float(g @ step[:n]) < 0.0 and curvature > 0.0:
                p = step[:n]
                break
    return p, g, tau, curvature


def _solve(K, rhs):
    """K^-1 rhs by an LU in the given order (no pivoting) and one refinement; None if it fails."""
    try:
        lu = splu(K, permc_spec="NATURAL", diag_pivot_thresh=0.0)
    except RuntimeError:  # a zero pivot
        return None
    d = lu.solve(rhs)
    d += lu.solve(rhs - K @ d)
    if not numpy.all(numpy.isfinite(d)):
        return None
    if numpy.max(numpy.abs(K @ d - rhs)) > RESIDUAL * numpy.max(numpy.abs(rhs)):
        return None
    return d
