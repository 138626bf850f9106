"""Energy terms: small pure functions of a :class:`~energymin.physics.profile.Profile`.

Each module holds one term.  ``energy(profile, ...)`` evaluates it (pN nm)
and ``term(...)`` binds its parameters, returning a :class:`Term`: a
function of the profile alone (so that a scene composes only the terms it
asks for), which may also carry a *Hessian estimate*: a Gauss-Newton
estimate of its Hessian in the unknowns, used only to precondition the
minimiser (:meth:`energymin.solvers.problem.Problem.hessian_estimates`,
:mod:`energymin.solvers.precondition`), never to compute the energy.  An
estimate is a :class:`GaussNewton`: a tridiagonal matrix in the angles plus
weights on the node heights, which is O(n) to store and to factorise
(:mod:`energymin.solvers.gauss_newton_factor`).
"""

from typing import NamedTuple

import numpy

__all__ = ["Term", "GaussNewton"]


class GaussNewton(NamedTuple):
    """A Gauss-Newton Hessian estimate in the n segment angles, pN nm / rad^2.

    The matrix is ``T + dz^T diag(heights) dz``: ``T`` symmetric tridiagonal
    (``diagonal``, ``superdiagonal``), ``dz`` the (n+1, n) derivative of the
    node heights in the angles at fixed segment lengths
    (:class:`~energymin.solvers.linearisation.Linearisation`).  Every term of
    this model has an estimate of that form: bending is local (tridiagonal),
    tension diagonal, and the linker springs and the pole penalty are
    weights on heights.

    Attributes
    ----------
    diagonal : (n,) float or None
    superdiagonal : (n-1,) float or None
        ``T[j, j+1] = T[j+1, j]``; None with ``diagonal`` None or T diagonal.
    heights : (n+1,) float or None
        Node weights w (pN/nm); None when the term has none.
    """

    diagonal: object = None
    superdiagonal: object = None
    heights: object = None

    def __add__(self, other):
        return GaussNewton(*(_add(a, b) for a, b in zip(self, other)))

    def scaled(self, factor):
        """The estimate times ``factor`` (a float)."""
        return GaussNewton(*(None if part is None else part * factor for part in self))

    def dense(self, lin):
        """The (n, n) matrix, from a :class:`~energymin.solvers.linearisation.Linearisation`
        (O(n^2): for checks and small problems)."""
        n = lin.slope.shape[0]
        M = numpy.zeros((n, n))
        if self.diagonal is not None:
            M += numpy.diag(self.diagonal)
        if self.superdiagonal is not None:
            M += numpy.diag(self.superdiagonal, 1) + numpy.diag(self.superdiagonal, -1)
        if self.heights is not None:
            dz = lin.dz
            M += dz.T @ (dz * self.heights[:, None])
        return M


def _add(a, b):
    if a is None:
        return b
    return a if b is None else a + b


class Term:
    """An energy term bound to its parameters.

    Parameters
    ----------
    energy : callable
        ``energy(profile) -> float`` (pN nm), autograd-differentiable.
    hessian_estimate : callable or None
        ``hessian_estimate(lin) -> GaussNewton``: a positive semi-definite
        Gauss-Newton estimate of the term's Hessian in the n segment angles
        (:class:`GaussNewton`), from a
        :class:`~energymin.solvers.linearisation.Linearisation`.
    """

    def __init__(self, energy, hessian_estimate=None):
        self.energy = energy
        self.hessian_estimate = hessian_estimate

    def __call__(self, profile):
        return self.energy(profile)
