"""Edge tension reservoir.

The patch edge is held by a lipid reservoir at tension ``lambda0``:

    E_t = lambda0 (A - pi r_edge^2),

the work to draw the excess area A - pi r_edge^2 in from the reservoir
(the boundary-value problem's lambda(S) = lambda0).  The excess area is
summed segment by segment (:attr:`Profile.excess_area`), which is exact for
the polyline and avoids the cancellation of two areas of order 1e7 nm^2.
"""

__all__ = ["energy", "term"]


def energy(profile, tension):
    """Tension energy, pN nm, for ``tension`` in pN/nm."""
    return tension * profile.excess_area


def term(tension):
    """Bind the parameters: a function of the profile alone."""
    return lambda profile: energy(profile, tension)
