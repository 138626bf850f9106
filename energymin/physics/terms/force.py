"""Point force at the pole, and pole-height control.

A force F (pN, positive outward) at the pole does work F z_pole:
E_f = -F z_pole.

Pole-height control prescribes z_pole = h.  It is imposed by an augmented
Lagrangian, E_h = -f (z_pole - h) + mu/2 (z_pole - h)^2, whose multiplier
f converges to the force that holds the pole (positive when it pulls
outward); see :mod:`energymin.solvers.mechanics`.
"""

import numpy

from energymin.physics.terms import GaussNewton, Term

__all__ = ["energy", "term", "pole_constraint", "pole_constraint_hessian_estimate", "pole_constraint_term"]


def energy(profile, force):
    """Point-force energy, pN nm."""
    return -force * profile.pole_height


def term(force):
    """Bind the parameters: a function of the profile alone."""
    return Term(lambda profile: energy(profile, force))


def pole_constraint(profile, height, multiplier, penalty_weight):
    """Augmented-Lagrangian energy of the constraint z_pole = height, pN nm.

    Parameters
    ----------
    height : float
        Prescribed pole height, nm.
    multiplier : float
        Current estimate of the holding force, pN.
    penalty_weight : float
        Weight mu of the quadratic penalty, pN/nm.
    """
    gap = profile.pole_height - height
    return gap * (0.5 * penalty_weight * gap - multiplier)  # -f gap + mu/2 gap^2


def pole_constraint_hessian_estimate(lin, penalty_weight):
    """The penalty's Gauss-Newton Hessian mu dz0^T dz0 (rank one; :class:`GaussNewton`: the
    weight mu on the pole's height)."""
    heights = numpy.zeros(lin.slope.shape[0] + 1)
    heights[0] = penalty_weight
    return GaussNewton(heights=heights)


def pole_constraint_term(height, multiplier, penalty_weight):
    """Bind the parameters: a :class:`~energymin.physics.terms.Term` of the profile alone."""
    return Term(
        lambda profile: pole_constraint(profile, height, multiplier, penalty_weight),
        lambda lin: pole_constraint_hessian_estimate(lin, penalty_weight),
    )
