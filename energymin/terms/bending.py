"""Helfrich bending energy with spontaneous curvature.

    E_b = integral of kappa (H - C)^2 dA

in the seed's convention (no factor 1/2; ``kappa`` is twice the standard
modulus, a closed sphere costs 4 pi kappa).  The Gaussian-curvature term is
left out: for a patch of fixed topology with psi = 0 at its edge and
uniform kbar it is a constant (Gauss-Bonnet).

H is constant on each node's dual cell.  Where there is a coat, C varies
inside a cell; the integrals of C and C^2 over the cell's range of the area
coordinate are taken exactly (:meth:`~energymin.fields.CoatStep.integrals`):

    E_b = kappa * sum_i (H_i^2 A_i - 2 H_i int_i C da + int_i C^2 da).
"""

import autograd.numpy as np

from . import Term

__all__ = ["energy", "term", "cell_bounds"]


def cell_bounds(profile):
    """Area coordinates of the dual-cell boundaries, (n+2,) nm^2."""
    zero = np.zeros(1)
    return np.concatenate([zero, profile.a_mid, np.ones(1) * profile.area])


def energy(profile, kappa, coat=None):
    """Bending energy, pN nm.

    Parameters
    ----------
    profile : Profile
    kappa : float
        Bending modulus, pN nm (seed convention).
    coat : CoatStep, ScaledCoat or None
        Spontaneous curvature on the material coordinate.
    """
    H = profile.H
    e = np.sum(H**2 * profile.cell_area)
    if coat is not None:
        int_c, int_c2 = coat.integrals(cell_bounds(profile), profile.a_node)
        e = e - 2.0 * np.sum(H * int_c) + np.sum(int_c2)
    return kappa * e


def curvature(lin, kappa):
    """Gauss-Newton estimate 2 kappa dH^T diag(A) dH of the bending Hessian, (n, n)."""
    return 2.0 * kappa * (lin.dH.T * lin.profile.cell_area) @ lin.dH


def term(kappa, coat=None):
    """Bind the parameters: a :class:`~energymin.terms.Term` of the profile alone."""
    return Term(lambda profile: energy(profile, kappa, coat), lambda lin: curvature(lin, kappa))
