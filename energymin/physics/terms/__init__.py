"""Energy terms: small pure functions of a :class:`~energymin.physics.profile.Profile`.

Each module holds one term.  ``energy(profile, ...)`` evaluates it (pN nm)
and ``term(...)`` binds its parameters, returning a :class:`Term`: a
function of the profile alone (so that a scene composes only the terms it
asks for), which may also carry a *Hessian estimate*: a Gauss-Newton
estimate of its Hessian in the unknowns, used only to precondition the
minimiser (:meth:`energymin.solvers.problem.Problem.hessian_estimates`,
:mod:`energymin.solvers.precondition`), never to compute the energy.
"""

__all__ = ["Term"]


class Term:
    """An energy term bound to its parameters.

    Parameters
    ----------
    energy : callable
        ``energy(profile) -> float`` (pN nm), autograd-differentiable.
    hessian_estimate : callable or None
        ``hessian_estimate(lin) -> (n, n) array``, (pN nm / rad^2): a
        positive semi-definite Gauss-Newton estimate of the term's Hessian in
        the n segment angles, from a
        :class:`~energymin.solvers.linearisation.Linearisation`.
    """

    def __init__(self, energy, hessian_estimate=None):
        self.energy = energy
        self.hessian_estimate = hessian_estimate

    def __call__(self, profile):
        return self.energy(profile)
