"""Energy terms: small pure functions of a :class:`~energymin.physics.profile.Profile`.

Each module holds one term.  ``energy(profile, ...)`` evaluates it (pN nm)
and ``term(...)`` binds its parameters, returning a :class:`Term`: a
function of the profile alone (so that a scene composes only the terms it
asks for), which may also carry a *curvature*: a Gauss-Newton estimate of
its Hessian in the unknowns, used only to precondition the minimiser
(:mod:`energymin.solvers.precondition`), never to compute the energy.
"""

__all__ = ["Term"]


class Term:
    """An energy term bound to its parameters.

    Parameters
    ----------
    energy : callable
        ``energy(profile) -> float`` (pN nm), autograd-differentiable.
    curvature : callable or None
        ``curvature(lin) -> (n, n) array``: a positive semi-definite estimate
        of the term's Hessian from a :class:`~energymin.solvers.precondition.Linearisation`.
    """

    def __init__(self, energy, curvature=None):
        self.energy = energy
        self.curvature = curvature

    def __call__(self, profile):
        return self.energy(profile)
