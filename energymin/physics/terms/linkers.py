"""Linker springs tying the membrane to the cortex.

Each bound linker is a linear spring of stiffness k_lin (pN/nm) between
the membrane and the cortex plane; with rho linkers per nm^2 of which a
fraction phi is bound the energy density is (1/2) rho phi k_lin z^2 and
the vertical force per area -rho phi k_lin z.  phi is a field on the
material coordinate (:mod:`energymin.physics.fields`).
"""

import autograd.numpy as np
import numpy

from energymin.physics.terms import GaussNewton, Term

__all__ = ["energy", "term", "hessian_estimate"]


def energy(profile, stiffness, density, phi):
    """Linker energy, pN nm: a float, or (...,) for a batch of profiles.

    Parameters
    ----------
    stiffness : float
        k_lin, pN/nm per linker.
    density : float
        rho, linkers per nm^2.
    phi : field with ``at(a)``
        Bound fraction on the area coordinate, in [0, 1].
    """
    phi_nodes = phi.at(profile.a_node)
    return 0.5 * density * stiffness * np.sum(phi_nodes * profile.z**2 * profile.cell_area, axis=-1)


def hessian_estimate(lin, stiffness, density, phi):
    """Gauss-Newton Hessian dz^T diag(rho k_lin phi A) dz of the springs (:class:`GaussNewton`:
    weights on the node heights)."""
    p = lin.profile
    return GaussNewton(heights=density * stiffness * numpy.asarray(phi.at(p.a_node)) * p.cell_area)


def term(stiffness, density, phi):
    """Bind the parameters: a :class:`~energymin.physics.terms.Term` of the profile alone."""
    return Term(
        lambda profile: energy(profile, stiffness, density, phi),
        lambda lin: hessian_estimate(lin, stiffness, density, phi),
    )
