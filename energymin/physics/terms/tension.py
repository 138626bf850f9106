"""Edge tension reservoir.

The patch edge is held by a lipid reservoir at tension ``lambda0``:

    E_t = lambda0 (A - pi r_edge^2),

the work to draw the excess area A - pi r_edge^2 in from the reservoir
(the boundary-value problem's lambda(S) = lambda0 where the edge is flat;
see docs/model.md for the correction kappa c1(S)^2/4 of a bent edge).  The excess area is
summed segment by segment (:attr:`Profile.excess_area`), which is exact for
the polyline and avoids the cancellation of two areas of order 1e7 nm^2.
"""

import numpy

from energymin.physics.terms import GaussNewton, Term

__all__ = ["energy", "term", "hessian_estimate"]


def energy(profile, tension):
    """Tension energy, pN nm, for ``tension`` in pN/nm."""
    return tension * profile.excess_area


def hessian_estimate(lin, tension):
    """Diagonal estimate of the tension Hessian: d^2/dpsi_j^2 of the segment's
    excess area 4 pi r_mid l sin^2(psi/2) (:class:`GaussNewton`, diagonal)."""
    p = lin.profile
    r_mid = 0.5 * (p.r[:-1] + p.r[1:])
    return GaussNewton(diagonal=tension * 2.0 * numpy.pi * r_mid * p.lengths * numpy.abs(numpy.cos(p.psi)))


def term(tension):
    """Bind the parameters: a :class:`~energymin.physics.terms.Term` of the profile alone."""
    return Term(lambda profile: energy(profile, tension), lambda lin: hessian_estimate(lin, tension))
