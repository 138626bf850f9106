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
2nd ed., chapters 16 and 18: null-space methods, reduced-space SQP).
The multipliers lambda solve the adjoint system (dc/du)^T lambda = -dF/du,
sparse (bidiagonal blocks, the L column and the end row), so it is solved
by cumulative sums along the profile (:class:`ConstraintJacobian`);
then dE/dpsi = dF/dpsi + (dc/dpsi)^T lambda, and with the Lagrangian
Lag = F + lambda . c,

    d^2 E / d psi^2 = Z^T W Z,   W = the Hessian of Lag in (psi, u),
    Z = [I; du/dpsi],            du/dpsi = -(dc/du)^-1 dc/dpsi.

*The banded W.*  Index each unknown by its node (psi_i and Z_i by i, R_i
and A_i by i).  The widest stencil is a node's dual cell: its bending
energy reads psi_{i-1}, psi_i, R_i (the cell area, its neighbours' radii
written as R_i -+ L dt cos psi, which the constraints make them), A_i,
A_{i+1} and R_{i+1} (the cell's bounds on the area coordinate), the linkers
Z_i, A_i and the cell area, a region's pressure a segment's two nodes and
their neighbours' weights; the constraints' second derivatives are
psi_i psi_i, psi_i L and R_i L only.  So
W[i, j] = 0 for |node_i - node_j| > :data:`BAND` = 2, except in the row and
column of L, which are dense (tests/test_reduced_hessian.py checks the
pattern against autograd's exact Hessian of Lag, and that a band of 1 gets
W wrong).  Unknowns of one kind whose nodes agree modulo 2 BAND + 1 never
share a row of W, so the sum of their unit vectors (a *colour*) gives all
their columns at once: 4 (2 BAND + 1) colours and L alone, 21 products
W v.  F's part of all 21 is exact Hessian-vector products (forward over
reverse, :func:`autograd.make_jvp` of the gradient) of one batched trace of
21 copies of the lifted unknowns, whatever n; the L row is the L column by
symmetry; the constraints' part, lambda . d^2 c, is in closed form (entries
psi_i psi_i, psi_i L and R_i L only).

*Assembly* in O(n^2 BAND): G = W Z is a sparse times a dense product, and
Z^T W Z = G_psi + U^T G_u with U^T G_u = -(dc/dpsi)^T (dc/du)^-T G_u, a
transposed solve (cumulative sums) of the n columns of G_u.
"""

import autograd.numpy as anp
import numpy
from autograd import grad, make_jvp
from scipy.sparse import coo_matrix

from energymin.physics.profile import Profile, zero_column

__all__ = ["LiftedEnergy", "ConstraintJacobian", "structured_hessian", "coloured_products", "multipliers",
           "lagrangian_hessian", "BAND"]

#: Half-width, in node index, of the band of the Lagrangian's Hessian
#: outside the row and column of L (derived in the module docstring,
#: checked in tests/test_reduced_hessian.py).
BAND = 2
#: Kinds of lifted unknowns carried by nodes: psi, R, Z, A.
_KINDS = 4
#: Columns up to which :func:`_cumsum_rows` calls ``numpy.cumsum``.
_FEW_COLUMNS = 16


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
        return self.problem.energy_of_profile(Profile.scaled(psi, self.dt, scale, r=r, z=z, a_node=a))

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


def _cumsum_rows(x, out, reverse=False):
    """Cumulative sums of the rows of ``x`` ((n, k)) into ``out`` (from the last row if ``reverse``).

    Row by row (each row one vectorised add) for many columns: on (800, 800)
    arrays 1.3 ms against 3 to 7 ms for ``numpy.cumsum(axis=0)``, 2.5
    against 14 to 20 ms at 1200 (plain numpy, not differentiated); by
    ``numpy.cumsum`` for a few columns, where the loop's per-row Python would dominate.
    """
    if x.shape[1] <= _FEW_COLUMNS:
        if reverse:
            out[::-1] = numpy.cumsum(x[::-1], axis=0)
        else:
            numpy.cumsum(x, axis=0, out=out)
        return out
    order = range(x.shape[0] - 1, -1, -1) if reverse else range(x.shape[0])
    previous = None
    for i in order:
        if previous is None:
            out[i] = x[i]
        else:
            numpy.add(out[previous], x[i], out=out[i])
        previous = i
    return out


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

    def _sweep(self, b, out):
        """The R, Z and A rows of (dc/du) v = b solved at v_L = 0, into ``out[:3n]``."""
        n = self.n
        r, z, a = out[:n], out[n:2 * n], out[2 * n:3 * n]
        _cumsum_rows(b[:n], r)  # R_1..R_n
        _cumsum_rows(b[n:2 * n], z, reverse=True)
        numpy.negative(z, out=z)  # Z_i = -sum_{k >= i} b_k (Z_n = 0)
        ring = r.copy()  # R_i + R_i+1 of segment i (R_0 = 0)
        ring[1:] += r[:-1]
        ring *= numpy.pi * self.lengths[:, None]
        ring += b[2 * n:3 * n]
        _cumsum_rows(ring, a)  # A_1..A_n
        return out

    def _sweep_transposed(self, f, out):
        """The R, Z and A columns of (dc/du)^T w = f solved at w_end = 0, into ``out[:3n]``."""
        n = self.n
        w_r, w_z, w_a = out[:n], out[n:2 * n], out[2 * n:3 * n]
        _cumsum_rows(f[n:2 * n], w_z)
        numpy.negative(w_z, out=w_z)
        _cumsum_rows(f[2 * n:3 * n], w_a, reverse=True)
        lw = numpy.pi * self.lengths[:, None] * w_a  # segment i's A row seen from R_i and R_i+1
        lw += f[:n]
        lw[:-1] += numpy.pi * self.lengths[1:, None] * w_a[1:]
        _cumsum_rows(lw, w_r, reverse=True)
        return out

    def solve(self, b):
        """v with (dc/du) v = b; b (3n+1,) or (3n+1, k)."""
        n = self.n
        b, vector = self._columns(b)
        v = self._sweep(b, numpy.empty_like(b))
        # the sweep per unit v_L is that of the L column's right-hand side
        per_l = self._sweep(numpy.concatenate([self.alpha, self.beta, self.gamma, [0.0]])[:, None],
                            numpy.empty((3 * n + 1, 1)))
        end = 3 * n - 1 if self.area_condition else n - 1  # A_n or R_n
        v_l = (b[3 * n] - v[end]) / per_l[end]
        v[:3 * n] += per_l[:3 * n] * v_l[None, :]
        v[3 * n] = v_l
        return v[:, 0] if vector else v

    def solve_transposed(self, f):
        """w with (dc/du)^T w = f; f (3n+1,) or (3n+1, k)."""
        n = self.n
        f, vector = self._columns(f)
        w = self._sweep_transposed(f, numpy.empty_like(f))
        # per unit w_end: the condition's unknown (A_n or R_n) carries -1
        unit = numpy.zeros((3 * n + 1, 1))
        unit[3 * n - 1 if self.area_condition else n - 1] = -1.0
        per_end = self._sweep_transposed(unit, numpy.empty((3 * n + 1, 1)))
        dl = numpy.concatenate([self.alpha, self.beta, self.gamma])  # -(dc/dL) of the rows

        w_end = (f[3 * n] + dl @ w[:3 * n]) / (-dl @ per_end[:3 * n])
        w[:3 * n] += per_end[:3 * n] * w_end[None, :]
        w[3 * n] = w_end
        return w[:, 0] if vector else w

    def matrix(self):
        """dc/dy, the whole constraint Jacobian in the lifted unknowns (psi first), (3n+1, m) CSC."""
        n = self.n
        seg, later = numpy.arange(n), numpy.arange(1, n)
        L = 4 * n  # the column of L; R_k is column n + k - 1, Z_k 2n + k, A_k 3n + k - 1
        end = 4 * n - 1 if self.area_condition else 2 * n - 1
        parts = [  # (rows, columns, values)
            (seg, seg, self.psi_r), (n + seg, seg, self.psi_z),  # psi
            (seg, n + seg, 1.0), (later, n + later - 1, -1.0), (seg, L, -self.alpha),  # R rows
            (n + seg[:-1], 2 * n + seg[:-1] + 1, 1.0), (n + seg, 2 * n + seg, -1.0), (n + seg, L, -self.beta),
            (2 * n + seg, 3 * n + seg, 1.0), (2 * n + later, 3 * n + later - 1, -1.0),  # A rows
            (2 * n + later, n + later - 1, -numpy.pi * self.lengths[1:]), (2 * n + seg, n + seg, -numpy.pi * self.lengths),
            (2 * n + seg, L, -self.gamma), (numpy.array([3 * n]), end, 1.0),  # and the scale condition
        ]
        rows = numpy.concatenate([r for r, _, _ in parts])
        cols = numpy.concatenate([numpy.broadcast_to(c, numpy.shape(r)) for r, c, _ in parts])
        vals = numpy.concatenate([numpy.broadcast_to(v, numpy.shape(r)) for r, _, v in parts])
        return coo_matrix((vals, (rows, cols)), shape=(3 * n + 1, 4 * n + 1)).tocsc()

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


def coloured_products(lifted, y, band=BAND):
    """dF/dy and the coloured Hessian-vector products of F at ``y``, from one batched trace.

    Parameters
    ----------
    lifted : LiftedEnergy
    y : (m,) float
    band : int
        Half-width of the band (node index): unknowns of one kind whose
        nodes agree modulo 2 band + 1 share a colour; L has its own.

    Returns
    -------
    gradient : (m,) float
        dF/dy.
    products : (4 (2 band + 1) + 1, m) float
        Row k: the Hessian of F times the unit vectors of colour k summed.
    colour : (m,) int
        The colour of each unknown (L last).
    """
    m, colours = lifted.size, 2 * band + 1
    colour = numpy.append(lifted.kind * colours + lifted.node % colours, _KINDS * colours)
    seeds = numpy.zeros((_KINDS * colours + 1, m))
    seeds[colour, numpy.arange(m)] = 1.0
    gradient_of = grad(lambda Y: anp.sum(lifted.energy(Y)))
    # forward over reverse: the gradients of the copies and their derivatives along the seeds, in one
    # pass (10 to 20% less than reverse over reverse at 100 nodes, measured on the tether and the bud)
    gradients, products = make_jvp(gradient_of)(numpy.tile(y, (seeds.shape[0], 1)))(seeds)
    return numpy.asarray(gradients[0]), numpy.asarray(products), colour


def multipliers(lifted, y, gradient=None):
    """The multipliers of the geometry and the reduced gradient at the lifted point ``y``.

    Parameters
    ----------
    lifted : LiftedEnergy
    y : (m,) float
        Lifted unknowns with c(y) = 0 (:meth:`LiftedEnergy.lift`).
    gradient : (m,) float or None
        dF/dy if known (:func:`coloured_products`); else taken here.

    Returns
    -------
    lam : (3n+1,) float
        lambda of (dc/du)^T lambda = -dF/du.
    reduced : (n,) float
        dE/dpsi = dF/dpsi + (dc/dpsi)^T lambda, pN nm / rad.
    jacobian : ConstraintJacobian
        dc/du and dc/dpsi at y.
    """
    n = lifted.n
    if gradient is None:
        gradient = grad(lifted.energy)(y)
    gradient = numpy.asarray(gradient)
    jacobian = ConstraintJacobian(lifted, y)
    lam = jacobian.solve_transposed(-gradient[n:])
    return lam, gradient[:n] + jacobian.psi_transposed(lam), jacobian


def _constraint_curvature(lifted, y, lam):
    """(rows, cols, values) of sum_k lam_k d^2 c_k / dy^2: entries in psi_i psi_i, psi_i L, R_i L (both orders)."""
    n = lifted.n
    psi, _, _, _, scale = lifted._parts(numpy.asarray(y, float))
    dt, L = lifted.dt, float(scale[0])
    lam_r, lam_z, lam_a = lam[:n], lam[n:2 * n], lam[2 * n:3 * n]
    # c_R = ... - L dt cos psi, c_Z = ... - L dt sin psi, c_A = ... - pi (R_i + R_i+1) L dt
    psi_psi = L * dt * (lam_r * numpy.cos(psi) + lam_z * numpy.sin(psi))
    psi_l = dt * (lam_r * numpy.sin(psi) - lam_z * numpy.cos(psi))
    weighted = numpy.pi * dt * lam_a  # segment i adds -weighted_i to R_i L and R_i+1 L
    r_l = -(weighted + numpy.concatenate([weighted[1:], [0.0]]))  # R_1..R_n
    last = lifted.size - 1
    seg = numpy.arange(n)
    rows = numpy.concatenate([seg, seg, numpy.full(n, last), n + seg, numpy.full(n, last)])
    cols = numpy.concatenate([seg, numpy.full(n, last), seg, numpy.full(n, last), n + seg])
    return rows, cols, numpy.concatenate([psi_psi, psi_l, psi_l, r_l, r_l])


def lagrangian_hessian(lifted, y, lam, band=BAND, products=None):
    """The Hessian W of Lag = F + lambda . c at ``y``: F's from 4 (2 band + 1) + 1 coloured products,
    the constraints' in closed form.

    Parameters
    ----------
    lifted : LiftedEnergy
    y : (m,) float
    lam : (3n+1,) float
        Multipliers.
    band : int
        Half-width of the band outside L's row and column (node index);
        entries beyond it are taken to be zero.
    products : (products, colour) or None
        Those of :func:`coloured_products` at y with this band, if taken.

    Returns
    -------
    (m, m) scipy.sparse.csr_matrix
        W, pN nm per unit of each pair of unknowns.
    """
    m = lifted.size
    products, colour = products if products is not None else coloured_products(lifted, y, band)[1:]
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
    c_rows, c_cols, c_vals = _constraint_curvature(lifted, y, lam)
    rows = numpy.concatenate([rows, numpy.arange(m), numpy.full(m - 1, last), c_rows])
    cols = numpy.concatenate([cols, numpy.full(m, last), numpy.arange(m - 1), c_cols])
    vals = numpy.concatenate([vals, products[-1], products[-1][:-1], c_vals])
    W = coo_matrix((vals, (rows, cols)), shape=(m, m)).tocsr()  # duplicates are summed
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
    gradient, products, colour = coloured_products(lifted, y, band)
    lam, _, jacobian = multipliers(lifted, y, gradient)
    W = lagrangian_hessian(lifted, y, lam, band, (products, colour))
    n = lifted.n
    U = -jacobian.solve(jacobian.psi_columns())  # (3n+1, n): du/dpsi
    G = W @ numpy.concatenate([numpy.eye(n), U])  # (m, n): W Z
    H = G[:n] - jacobian.psi_transposed(jacobian.solve_transposed(G[n:]))  # + U^T G_u
    return 0.5 * (H + H.T)
