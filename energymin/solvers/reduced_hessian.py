"""The exact Hessian of a problem's energy from the banded Hessian of a Lagrangian.

In the segment angles psi the Hessian of the energy is dense: radii,
heights and the area coordinate are cumulative sums over the segments, and
the length scale L of the segments (lengths L dt) depends on all the
angles.  But every term is *local* in the angles, the node geometry and L.
So the energy is lifted to

    F(psi, u),  u = (R_1..R_n, Z_0..Z_{n-1}, A_1..A_n, L)   (3n + 1 unknowns),

the same terms on a :class:`~energymin.physics.profile.Profile` whose radii,
heights and area coordinate are given (R_0 = 0, Z_n = 0, A_0 = 0), with the
geometry written as local constraints c(psi, u) = 0, one per segment and kind,

    R_{i+1} - R_i = L dt_i cos psi_i,
    Z_{i+1} - Z_i = L dt_i sin psi_i,
    A_{i+1} - A_i = pi (R_i + R_{i+1}) L dt_i        (the two half frustums),

and the condition that sets L (:attr:`Problem.scale_condition
<energymin.solvers.problem.Problem.scale_condition>`): A_n = area on a patch
of fixed area, R_n = edge radius on a clamped one.  For given psi the
constraints fix u, and E(psi) = F(psi, u(psi)).

*Reduced gradient and Hessian* (Nocedal & Wright, Numerical Optimization,
2nd ed., sections 12.3 and 18.1: the reduced-space view of a Lagrangian).
The multipliers lambda solve the adjoint system (dc/du)^T lambda = -dF/du,
sparse (bidiagonal blocks, the L column and the end row), so it is solved
by cumulative sums along the profile (:class:`ConstraintJacobian`);
then dE/dpsi = dF/dpsi + (dc/dpsi)^T lambda, and with the Lagrangian
Lag = F + lambda . c,

    d^2 E / d psi^2 = Z^T W Z,   W = the Hessian of Lag in (psi, u),
    Z = [I; du/dpsi],            du/dpsi = -(dc/du)^-1 dc/dpsi.

*The banded W.*  Index each unknown by its node (psi_i and Z_i by i, R_i
and A_i by i).  The widest stencil is a node's dual cell: its bending
energy reads psi_{i-1}, psi_i, R_{i-1..i+1} (the cell area), A_{i-1}, A_i
(the cell's bounds on the area coordinate), the linkers Z_i, A_i and the
cell area, a region's pressure a segment's two nodes and their
neighbours' weights; the constraints couple psi_i, R_i with L only.  So
W[i, j] = 0 for |node_i - node_j| > :data:`BAND` = 2, except in the row and
column of L, which are dense (tests/test_reduced_hessian.py checks the
pattern against autograd's exact Hessian of Lag, and that a band of 1 gets
W wrong).  Unknowns of one kind whose nodes agree modulo 2 BAND + 1 never
share a row of W, so the sum of their unit vectors (a *colour*) gives all
their columns at once: 4 (2 BAND + 1) colours and L alone, 21 products
W v.  All 21 are exact Hessian-vector products (reverse over reverse) of
one batched trace of 21 copies of the lifted unknowns, whatever n; the L
row is the L column by symmetry.

*Assembly* in O(n^2 BAND): G = W Z is a sparse times a dense product, and
Z^T W Z = G_psi + U^T G_u with U^T G_u = -(dc/dpsi)^T (dc/du)^-T G_u, a
transposed solve (cumulative sums) of the n columns of G_u.
"""

import autograd.numpy as anp
import numpy
from autograd import grad, value_and_grad
from scipy.sparse import coo_matrix

from energymin.physics.profile import Profile, zero_column

__all__ = ["LiftedEnergy", "ConstraintJacobian", "structured_hessian", "multipliers", "lagrangian_hessian", "BAND"]

#: Half-width, in node index, of the band of the Lagrangian's Hessian
#: outside the row and column of L (derived in the module docstring,
#: checked in tests/test_reduced_hessian.py).
BAND = 2
#: Kinds of lifted unknowns carried by nodes: psi, R, Z, A.
_KINDS = 4


class LiftedEnergy:
    """A problem's energy as a function of the angles, the node geometry and L.

    The lifted unknowns are ``y = (psi_0..psi_{n-1}, R_1..R_n, Z_0..Z_{n-1},
    A_1..A_n, L)``, m = 4 n + 1 numbers (rad, nm, nm, nm^2, nm); ``u`` is y
    without psi.  Every method broadcasts over leading batch axes of y.

    Parameters
    ----------
    problem : Problem or ClampedProblem
        Any problem with ``dt``, ``profile``, ``energy_of_profile`` and
        ``scale_condition``.
    """

    def __init__(self, problem):
        self.problem = problem
        self.dt = numpy.asarray(problem.dt, float)
        self.n = n = self.dt.size
        self.condition, self.value = problem.scale_condition
        if self.condition not in ("area", "edge_radius"):
            raise ValueError(f"LiftedEnergy: unknown scale condition {self.condition!r}")
        #: (4n,) node index of each unknown but L, and its kind (0 psi, 1 R, 2 Z, 3 A)
        self.node = numpy.concatenate([numpy.arange(n), numpy.arange(1, n + 1), numpy.arange(n), numpy.arange(1, n + 1)])
        self.kind = numpy.repeat(numpy.arange(_KINDS), n)

    @property
    def size(self):
        """m = 4 n + 1, the number of lifted unknowns."""
        return 4 * self.n + 1

    def _parts(self, y):
        """psi (..., n); R, Z, A (..., n+1) with their fixed ends; L (..., 1)."""
        n = self.n
        psi = y[..., :n]
        zero = zero_column(psi)
        r = anp.concatenate([zero, y[..., n:2 * n]], axis=-1)
        z = anp.concatenate([y[..., 2 * n:3 * n], zero], axis=-1)
        a = anp.concatenate([zero, y[..., 3 * n:4 * n]], axis=-1)
        return psi, r, z, a, y[..., 4 * n:]

    def energy(self, y):
        """F(psi, u), pN nm: the problem's terms on the profile of the given geometry."""
        psi, r, z, a, scale = self._parts(y)
        return self.problem.energy_of_profile(Profile(psi, scale * self.dt, r=r, z=z, a_node=a))

    def constraints(self, y):
        """c(psi, u), (..., 3n+1): the segments' R, Z and A rows, then the scale condition."""
        psi, r, z, a, scale = self._parts(y)
        lengths = scale * self.dt
        c_r = r[..., 1:] - r[..., :-1] - lengths * anp.cos(psi)
        c_z = z[..., 1:] - z[..., :-1] - lengths * anp.sin(psi)
        c_a = a[..., 1:] - a[..., :-1] - anp.pi * (r[..., :-1] + r[..., 1:]) * lengths
        end = (a if self.condition == "area" else r)[..., -1:] - self.value
        return anp.concatenate([c_r, c_z, c_a, end], axis=-1)

    def lift(self, x):
        """The lifted unknowns (m,) of the problem's profile of angles ``x`` ((n,)): c = 0 there."""
        x = numpy.asarray(x, float)
        p = self.problem.profile(x)
        r, z, a = (numpy.asarray(v, float) for v in (p.r, p.z, p.a_node))
        scale = float(numpy.sum(numpy.asarray(p.lengths, float))) / float(numpy.sum(self.dt))
        return numpy.concatenate([x, r[1:], z[:-1], a[1:], [scale]])


def _reverse_cumsum(x):
    """sum_{k >= i} x_k along the first axis."""
    return numpy.cumsum(x[::-1], axis=0)[::-1]


class ConstraintJacobian:
    """dc/du and dc/dpsi at a lifted point, with dc/du inverted by cumulative sums.

    dc/du is lower bidiagonal in R and A, upper bidiagonal in Z, with the
    column of L and the row of the scale condition: each solve is a sweep
    along the profile for the given right-hand sides and one for a unit L,
    combined so that the scale condition (or, transposed, the L equation)
    holds.  O(n) per right-hand side, vectorised over columns.

    Parameters
    ----------
    lifted : LiftedEnergy
    y : (m,) float
        Lifted unknowns.
    """

    def __init__(self, lifted, y):
        self.n = lifted.n
        self.area_condition = lifted.condition == "area"
        psi, r, _, _, scale = lifted._parts(numpy.asarray(y, float))
        dt = lifted.dt
        self.lengths = float(scale[0]) * dt
        # -dc/dL of the R, Z and A rows, (n,) each
        self.alpha = dt * numpy.cos(psi)
        self.beta = dt * numpy.sin(psi)
        self.gamma = numpy.pi * (r[:-1] + r[1:]) * dt
        # dc/dpsi_i of the R and Z rows i (the A rows and the condition do not read psi)
        self.psi_r = self.lengths * numpy.sin(psi)
        self.psi_z = -self.lengths * numpy.cos(psi)

    def _columns(self, b):
        """b as (3n+1, k), and whether it was one vector."""
        b = numpy.asarray(b, float)
        return b.reshape(b.shape[0], -1), b.ndim == 1

    def solve(self, b):
        """v with (dc/du) v = b; b (3n+1,) or (3n+1, k)."""
        n = self.n
        b, vector = self._columns(b)
        col = (slice(None), None)

        def sweep(b_r, b_z, b_a, unit):
            r = numpy.cumsum(b_r + unit * self.alpha[col], axis=0)  # R_1..R_n
            r_full = numpy.concatenate([numpy.zeros((1, r.shape[1])), r])
            z = -_reverse_cumsum(b_z + unit * self.beta[col])  # Z_0..Z_{n-1}
            a = numpy.cumsum(b_a + numpy.pi * self.lengths[col] * (r_full[:-1] + r_full[1:])
                             + unit * self.gamma[col], axis=0)  # A_1..A_n
            return r, z, a

        given = sweep(b[:n], b[n:2 * n], b[2 * n:3 * n], 0.0)
        zero = numpy.zeros((n, 1))
        per_l = sweep(zero, zero, zero, 1.0)
        end = 2 if self.area_condition else 0  # A_n or R_n
        v_l = (b[3 * n] - given[end][-1]) / per_l[end][-1]
        v = numpy.concatenate([g + p * v_l for g, p in zip(given, per_l)] + [v_l[None, :]])
        return v[:, 0] if vector else v

    def solve_transposed(self, f):
        """w with (dc/du)^T w = f; f (3n+1,) or (3n+1, k)."""
        n = self.n
        f, vector = self._columns(f)
        col = (slice(None), None)

        def sweep(f_r, f_z, f_a, end):
            w_z = -numpy.cumsum(f_z, axis=0)
            w_a = _reverse_cumsum(f_a) - (end if self.area_condition else 0.0)
            lw = numpy.pi * self.lengths[col] * w_a
            s = f_r + lw + numpy.concatenate([lw[1:], numpy.zeros((1, lw.shape[1]))])
            w_r = _reverse_cumsum(s) - (0.0 if self.area_condition else end)
            return w_r, w_z, w_a

        def l_row(w):  # (dc/dL)^T w
            return -(self.alpha @ w[0] + self.beta @ w[1] + self.gamma @ w[2])

        given = sweep(f[:n], f[n:2 * n], f[2 * n:3 * n], 0.0)
        zero = numpy.zeros((n, 1))
        per_end = sweep(zero, zero, zero, 1.0)
        w_end = (f[3 * n] - l_row(given)) / l_row(per_end)
        w = numpy.concatenate([g + p * w_end for g, p in zip(given, per_end)] + [w_end[None, :]])
        return w[:, 0] if vector else w

    def psi_columns(self):
        """dc/dpsi as a dense (3n+1, n) array."""
        n = self.n
        return numpy.concatenate([numpy.diag(self.psi_r), numpy.diag(self.psi_z), numpy.zeros((n + 1, n))])

    def psi_transposed(self, w):
        """(dc/dpsi)^T w; w (3n+1,) or (3n+1, k)."""
        n = self.n
        if w.ndim == 1:
            return self.psi_r * w[:n] + self.psi_z * w[n:2 * n]
        return self.psi_r[:, None] * w[:n] + self.psi_z[:, None] * w[n:2 * n]


def multipliers(lifted, y):
    """The multipliers of the geometry and the reduced gradient at the lifted point ``y``.

    Parameters
    ----------
    lifted : LiftedEnergy
    y : (m,) float
        Lifted unknowns with c(y) = 0 (:meth:`LiftedEnergy.lift`).

    Returns
    -------
    lam : (3n+1,) float
        lambda of (dc/du)^T lambda = -dF/du.
    gradient : (n,) float
        dE/dpsi = dF/dpsi + (dc/dpsi)^T lambda, pN nm / rad.
    energy : float
        F(y) = E(psi), pN nm.
    jacobian : ConstraintJacobian
        dc/du and dc/dpsi at y.
    """
    n = lifted.n
    value, dF = value_and_grad(lifted.energy)(y)
    jacobian = ConstraintJacobian(lifted, y)
    lam = jacobian.solve_transposed(-numpy.asarray(dF[n:]))
    return lam, numpy.asarray(dF[:n]) + jacobian.psi_transposed(lam), float(value), jacobian


def lagrangian_hessian(lifted, y, lam, band=BAND):
    """The Hessian W of Lag = F + lambda . c at ``y``, from 4 (2 band + 1) + 1 coloured products.

    Parameters
    ----------
    lifted : LiftedEnergy
    y : (m,) float
    lam : (3n+1,) float
        Multipliers (held fixed).
    band : int
        Half-width of the band outside L's row and column (node index);
        entries beyond it are taken to be zero.

    Returns
    -------
    (m, m) scipy.sparse.csr_matrix
        W, pN nm per unit of each pair of unknowns.
    """
    m, colours = lifted.size, 2 * band + 1
    colour = numpy.append(lifted.kind * colours + lifted.node % colours, _KINDS * colours)  # (m,), L last
    seeds = numpy.zeros((_KINDS * colours + 1, m))
    seeds[colour, numpy.arange(m)] = 1.0

    def lagrangian(Y):
        return anp.sum(lifted.energy(Y) + anp.sum(lam * lifted.constraints(Y), axis=-1))

    gradient = grad(lagrangian)
    # one trace of all the copies: row k is W seeds[k]
    products = numpy.asarray(grad(lambda Y: anp.sum(gradient(Y) * seeds))(numpy.tile(y, (seeds.shape[0], 1))))
    # W[i, j] for unknowns i, j (not L) whose nodes are at most `band` apart: product colour[j], row i
    index = numpy.full((_KINDS, lifted.n + 1 + 2 * band), -1)  # [kind, node + band] -> unknown
    index[lifted.kind, lifted.node + band] = numpy.arange(m - 1)
    offsets = numpy.arange(-band, band + 1)
    rows = index[:, lifted.node[:, None] + offsets[None, :] + band]  # (kinds, m-1, 2 band + 1), -1: none
    cols = numpy.broadcast_to(numpy.arange(m - 1)[None, :, None], rows.shape)
    keep = rows >= 0
    rows, cols = rows[keep], cols[keep]
    vals = products[colour[cols], rows]
    last = m - 1  # L: its column from its own product, its row by symmetry
    rows = numpy.concatenate([rows, numpy.arange(m), numpy.full(m - 1, last)])
    cols = numpy.concatenate([cols, numpy.full(m, last), numpy.arange(m - 1)])
    vals = numpy.concatenate([vals, products[-1], products[-1][:-1]])
    W = coo_matrix((vals, (rows, cols)), shape=(m, m)).tocsr()
    W.eliminate_zeros()  # about two thirds of the band are zeros of the stencils (not of rounding)
    return W


def structured_hessian(problem, x, band=BAND):
    """The Hessian of ``problem.energy`` at ``x``: the reduced Hessian of the lifted Lagrangian.

    Exact (to rounding) at the cost of one gradient trace of 21 copies of
    the lifted unknowns (Hessian-vector products) and O(n^2) sparse and
    dense algebra; see the module docstring.

    Parameters
    ----------
    problem : Problem or ClampedProblem
    x : (n,) float
        Segment angles, rad.
    band : int
        Half-width of the Lagrangian's band (default :data:`BAND`; a
        smaller one gives a wrong Hessian, which the tests use).

    Returns
    -------
    (n, n) float
        d^2 E / d psi_i d psi_j, pN nm / rad^2, symmetric.
    """
    x = numpy.asarray(x, float)
    lifted = LiftedEnergy(problem)
    y = lifted.lift(x)
    lam, _, _, jacobian = multipliers(lifted, y)
    W = lagrangian_hessian(lifted, y, lam, band)
    n = lifted.n
    U = -jacobian.solve(jacobian.psi_columns())  # (3n+1, n): du/dpsi
    G = W @ numpy.concatenate([numpy.eye(n), U])  # (m, n): W Z
    H = G[:n] - jacobian.psi_transposed(jacobian.solve_transposed(G[n:]))  # + U^T G_u
    return 0.5 * (H + H.T)
