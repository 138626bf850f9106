"""Helfrich bending energy with spontaneous curvature.

    E_b = integral of kappa (H - C)^2 dA

in the seed's convention (no factor 1/2; ``kappa`` is twice the standard
modulus, a closed sphere costs 4 pi kappa).  The Gaussian-curvature term is
left out: for a patch of fixed topology with psi = 0 at its edge and
uniform kbar it is a constant (Gauss-Bonnet).

H is constant on each node's dual cell.  Where there is a coat, C varies
inside a cell; it enters through its exact average over the cell's range of
the area coordinate, Cbar_i = (int_i C da) / A_i
(:meth:`~energymin.physics.fields.CoatStep.integral`):

    E_b = kappa * sum_i A_i (H_i - Cbar_i)^2.

The coat area is then exact however the edge falls between nodes.  Integrating
(H - C)^2 exactly instead would add kappa sum_i A_i Var_i(C), the variance of
C inside each cell, which a cell-constant H cannot follow: measured on a
coat bud it was the dominant error (order 1.4 instead of 1.9, 40 times the
energy error at 800 nodes; docs/discretisation.md, section 4).
"""

import autograd.numpy as np

from energymin.physics.terms import GaussNewton, Term

__all__ = ["energy", "term", "cell_bounds", "hessian_estimate"]


def cell_bounds(profile):
    """Area coordinates of the dual-cell boundaries, (..., n+2) nm^2 (:attr:`Profile.cell_bounds
    <energymin.physics.profile.Profile.cell_bounds>`)."""
    return profile.cell_bounds


def energy(profile, kappa, coat=None):
    """Bending energy, pN nm: a float, or (...,) for a batch of profiles.

    Parameters
    ----------
    profile : Profile
    kappa : float
        Bending modulus, pN nm (seed convention).
    coat : CoatStep, ScaledCoat or None
        Spontaneous curvature on the material coordinate.
    """
    if coat is None:
        unit = profile.unit  # H^2 dA is scale invariant: summed at unit length scale
        return kappa * np.sum(unit.H**2 * unit.cell_area, axis=-1)
    c_bar = coat.integral(profile.cell_bounds, profile.a_node) / profile.cell_area
    return kappa * np.sum((profile.H - c_bar) ** 2 * profile.cell_area, axis=-1)


def hessian_estimate(lin, kappa):
    """Gauss-Newton estimate 2 kappa dH^T diag(A) dH of the bending Hessian (:class:`GaussNewton`).

    ``dH`` is bidiagonal (H_j reads the segments j-1 and j), so the estimate
    is tridiagonal: ``T[j, j] = 2 kappa (A_j dH[j, j]^2 + A_j+1 dH[j+1, j]^2)``
    and ``T[j, j+1] = 2 kappa A_j+1 dH[j+1, j] dH[j+1, j+1]``.
    """
    area = lin.profile.cell_area
    main, below = lin.dH_diagonal, lin.dH_below
    return GaussNewton(diagonal=2.0 * kappa * (area[:-1] * main**2 + area[1:] * below**2),
                       superdiagonal=2.0 * kappa * area[1:-1] * below[:-1] * main[1:])


def term(kappa, coat=None):
    """Bind the parameters: a :class:`~energymin.physics.terms.Term` of the profile alone."""
    return Term(lambda profile: energy(profile, kappa, coat), lambda lin: hessian_estimate(lin, kappa))
