"""The Hessian of a problem's energy at the cost of a few gradients.

autograd's exact Hessian (reverse over reverse, :func:`autograd.hessian`)
runs one backward pass of the gradient per unknown: n traced passes of
45 to 80 primitives each, each primitive 5 to 15 us of Python whatever
the size of its arrays.  The arrays of one profile are tiny (n + 1 numbers),
so what costs is the number of traced passes, not their width.

:func:`hessian` offers two ways round that.

``scheme="structured"`` (what the minimisers use):
:func:`energymin.solvers.reduced_hessian.structured_hessian`, exact to
rounding.  The Hessian in the segment angles is dense (heights and radii
are cumulative sums of the angles, and the length scale couples them all),
but the Hessian of the Lagrangian of the energy lifted to the angles, the
node geometry and the length scale is banded: colouring its columns gets
all of it from 21 Hessian-vector products in one batched trace whatever n,
and the reduced Hessian Z^T W Z follows in O(n^2) (see that module).

``scheme="central"`` or ``"forward"``: finite differences of the *exact*
autograd gradient, with all 2 n (central) or n + 1 (forward) perturbed
copies of the unknowns in one batched evaluation: the profile and the
terms broadcast over a leading batch axis
(:mod:`energymin.physics.profile`), ``problem.energy`` of a (K, n) array is
(K,), and one ``grad`` of the sum gives all K gradients in one trace.
Column j is (g(x + h e_j) - g(x - h e_j)) / (2 h); the result is
symmetrised.  The batch is cut into chunks of at most :data:`MAX_ELEMENTS`
numbers per array, so memory stays bounded; its cost grows like n^2
(a batch of n copies of n unknowns).

Beyond :data:`MAX_DENSE` unknowns a dense Hessian is not offered.

:func:`check_hessian` compares either with autograd's exact Hessian, like
:func:`energymin.solvers.minimizer.check_gradient` for the gradient, and
:func:`modified_cholesky` makes it positive definite for a Newton step or a
preconditioner (Nocedal & Wright, Numerical Optimization, 2nd ed.,
Algorithm 3.3: Cholesky with an added multiple of the identity, here of the
bending diagonal estimate).
"""

import autograd.numpy as anp
import numpy
from autograd import grad
from autograd import hessian as _exact_hessian
from scipy.linalg import cholesky, LinAlgError

from energymin.solvers.reduced_hessian import structured_hessian

__all__ = ["hessian", "minimiser_hessian", "check_hessian", "modified_cholesky", "SCHEMES", "STRUCTURED_FROM", "STEP",
           "FORWARD_STEP", "MAX_ELEMENTS", "MAX_DENSE"]

#: The ways :func:`hessian` takes the Hessian.
SCHEMES = ("central", "forward", "structured")
#: Unknowns from which the minimisers take the structured Hessian
#: (:func:`minimiser_hessian`); below, forward differences cost fewer
#: gradients: 2.5 to 5.2 against 4.5 to 6.7 at 100 nodes, about even at 200,
#: 28 to 81 against 13 to 43 at 400 (docs/accuracy.md, "Second-order: the
#: batched Hessian").
STRUCTURED_FROM = 200

#: Largest number of unknowns for a dense Hessian or its factorisation
#: (O(n^2) memory, O(n^3) work); beyond it Newton takes its step from the
#: sparse KKT system and the Hessian preconditioner gives way to the
#: Gauss-Newton one (re-exported as :data:`energymin.solvers.precondition.MAX_DENSE`).
MAX_DENSE = 1200

#: Central-difference step in the segment angles, rad.  The error of a
#: central difference of the gradient is truncation O(h^2 g''') plus
#: rounding O(eps |g| / h); against the exact Hessian at 30 segments of
#: every kind of scene (tests/test_hessian.py) and at the bench problems'
#: 40-node solutions it is at most 6.7e-10 of the largest entry at
#: h = 1e-5, within 10 times of each problem's optimum (3e-6 to 1e-5;
#: docs/accuracy.md, "Second-order: the batched Hessian").
STEP = 1e-5
#: Forward-difference step, rad (``scheme="forward"``: n + 1 gradients
#: instead of 2 n, half the cost, errors O(h) + O(eps / h): at most 6e-8 of
#: the largest entry at the bench problems' 40-node solutions, measured with
#: ``benchmarks/profile_solve.py --steps 40 --scheme forward``).  What the
#: minimisers use: a Newton step or a preconditioner needs no more.
FORWARD_STEP = 3e-8
#: Largest number of entries of one array of the batched evaluation
#: (2e6 float64: 16 MB per array of the trace).
MAX_ELEMENTS = 2_000_000


def _batched_gradient(problem):
    """x (K, n) -> (K, n) gradients of ``problem.energy`` row by row, in one trace."""
    return grad(lambda X: anp.sum(problem.energy(X)))


def hessian(problem, x, step=None, symmetrise=True, scheme="central"):
    """The Hessian of ``problem.energy`` at ``x``: finite differences of its exact gradient, or structured.

    Parameters
    ----------
    problem : Problem
        Any problem whose ``energy`` broadcasts over a leading batch axis
        (:class:`~energymin.solvers.problem.Problem`,
        :class:`~energymin.solvers.edge.ClampedProblem`); for
        ``scheme="structured"`` also one with ``energy_of_profile`` and
        ``scale_condition`` (both of those).
    x : (n,) float
        Segment angles, rad.
    step : float or None
        Finite-difference step h, rad (> 0); default :data:`STEP` for
        central differences, :data:`FORWARD_STEP` for forward ones; None
        for the structured scheme, which takes no step.
    symmetrise : bool
        Return (H + H^T) / 2 (default); False returns the differences as
        they are (row j the difference of the gradients in psi_j).  The
        structured Hessian is always symmetric.
    scheme : {"central", "forward", "structured"}
        Central differences (2 n gradients, error O(h^2)), forward
        differences from the gradient at x (n + 1 gradients, half the cost,
        error O(h)), or the exact reduced Hessian of
        :func:`~energymin.solvers.reduced_hessian.structured_hessian`
        (21 Hessian-vector products of the lifted energy in one trace).

    Returns
    -------
    (n, n) float
        d^2 E / d psi_i d psi_j, pN nm / rad^2, symmetric.  Not finite where
        a perturbed profile has no finite energy (a profile through the axis).

    Raises
    ------
    ValueError
        ``n`` above :data:`MAX_DENSE`, or a
        step that is not positive.
    """
    x = numpy.asarray(x, float)
    n = x.size
    if x.ndim != 1:
        raise ValueError(f"hessian: x must be one profile's angles, shape (n,) (got {x.shape})")
    if n > MAX_DENSE:
        raise ValueError(f"hessian: at most MAX_DENSE = {MAX_DENSE} unknowns for a dense Hessian (got {n})")
    if scheme not in SCHEMES:
        raise ValueError(f"hessian: scheme must be one of {', '.join(SCHEMES)} (got {scheme!r})")
    if scheme == "structured":
        if step is not None:
            raise ValueError(f"hessian: the structured scheme takes no step (got step={step!r})")
        return structured_hessian(problem, x)
    if step is None:
        step = STEP if scheme == "central" else FORWARD_STEP
    if not step > 0:
        raise ValueError(f"hessian: step must be > 0 (got {step!r})")
    shifts = step * numpy.eye(n)
    if scheme == "central":
        X = numpy.concatenate([x + shifts, x - shifts])  # (2n, n): row j is x + h e_j, row n + j is x - h e_j
    else:
        X = numpy.concatenate([x[None, :], x + shifts])  # (n+1, n): x, then x + h e_j
    gradient = _batched_gradient(problem)
    rows = max(1, MAX_ELEMENTS // (n + 1))
    G = numpy.concatenate([gradient(X[k:k + rows]) for k in range(0, X.shape[0], rows)])
    if scheme == "central":
        H = (G[:n] - G[n:]) / (2.0 * step)  # row j: d g / d psi_j
    else:
        H = (G[1:] - G[0]) / step
    return 0.5 * (H + H.T) if symmetrise else H


def minimiser_hessian(problem, x):
    """The Hessian the minimisers use: structured from :data:`STRUCTURED_FROM` unknowns, forward
    differences below (:func:`hessian`; (n, n) pN nm / rad^2)."""
    return hessian(problem, x, scheme="structured" if numpy.size(x) >= STRUCTURED_FROM else "forward")


def check_hessian(problem, x, step=None, rtol=1e-6, scheme="central"):
    """Compare :func:`hessian` with autograd's exact Hessian (reverse over reverse).

    Parameters
    ----------
    problem : Problem
    x : (n,) float
        Where to check, rad.
    step : float or None
        Finite-difference step of :func:`hessian`, rad (default: its own).
    rtol : float
        Allowed error relative to the largest exact entry.
    scheme : {"central", "forward", "structured"}
        The scheme of :func:`hessian`.

    Returns
    -------
    agrees : bool
        ``max_error <= rtol``.
    max_error : float
        max_ij |H - H_exact| / max_ij |H_exact|.
    """
    x = numpy.asarray(x, float)
    exact = numpy.asarray(_exact_hessian(problem.energy)(x))
    H = hessian(problem, x, step, scheme=scheme)
    denom = max(float(numpy.max(numpy.abs(exact))), 1e-300)
    err = float(numpy.max(numpy.abs(H - exact)) / denom)
    return bool(err <= rtol), err


def modified_cholesky(H, scale, beta=1e-3, max_tries=60):
    """A Cholesky factor of H + tau D, the smallest tau >= 0 tried that makes it positive definite.

    Nocedal & Wright's Algorithm 3.3 on the scaled matrix
    A = D^-1/2 H D^-1/2 (unit diagonal where H agrees with its estimate D):
    tau = 0 if the diagonal of A is positive, else beta - min(diag A); then
    doubled (from at least beta) until the factorisation succeeds.

    Parameters
    ----------
    H : (n, n) float
        Symmetric Hessian, pN nm / rad^2.
    scale : (n,) float
        Positive diagonal D, same units (the bending estimate
        :meth:`~energymin.solvers.problem.Problem.hessian_diagonal`).
    beta : float
        Smallest shift tried, relative to D.
    max_tries : int

    Returns
    -------
    L : (n, n) float or None
        Lower triangular, L L^T = H + tau D; None if H is not finite or no
        shift up to 2^max_tries beta worked.
    tau : float
        The shift used (dimensionless, in units of D).
    """
    H = numpy.asarray(H, float)
    if not numpy.all(numpy.isfinite(H)):
        return None, float("inf")
    root = numpy.sqrt(numpy.asarray(scale, float))
    A = H / root[:, None] / root[None, :]
    low = float(numpy.min(numpy.diag(A)))
    tau = 0.0 if low > 0.0 else beta - low
    eye = numpy.eye(H.shape[0])
    for _ in range(max_tries):
        try:
            L = cholesky(A + tau * eye, lower=True, check_finite=False)
            return root[:, None] * L, tau
        except LinAlgError:
            tau = max(2.0 * tau, beta)
    return None, tau
