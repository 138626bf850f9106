"""The patch edge: the seed's condition lambda(S) = lambda0, or a frame tension.

Two edge conditions (``membrane.edge``, docs/model.md):

``"frame"``
    A fixed amount of membrane (``membrane.area``) whose edge radius is free;
    the reservoir does the work lambda0 pi r_edge^2.  The natural condition
    of the free edge radius balances the meridional stress against a frame
    tension lambda0: lambda(S) = lambda0 + kappa c1(S)^2 / 4.

``"paper"`` (the default)
    The seed's boundary-value condition lambda(S) = lambda0 on a patch of
    area ``membrane.area``.  That is the natural condition of the *same*
    energy with the edge radius R held fixed and the area free (the
    reservoir then supplies area at tension lambda0, and lambda = -g_a is
    its multiplier).  So energymin minimises the energy on a patch clamped
    at radius R (:class:`ClampedProblem`), and finds the R at which the
    clamped patch holds exactly ``membrane.area`` by a one-dimensional root
    find (:class:`EdgeRadius`), warm-started from the last radius.  Each
    inner minimisation is a minimum of a physical energy (a membrane on a
    frame of radius R under a positive tension lambda0), which a frozen
    frame tension lambda0 - kappa c1(S)^2/4 would not be: on the bleb of
    examples/bleb that tension is -0.011 pN/nm and the frozen problem has
    no bleb minimum near the seed's solution (its edge is drawn in to 0.11
    of the patch radius).
"""

from dataclasses import dataclass

import autograd.numpy as np
import numpy

from energymin.solvers.problem import Problem, hessian_diagonal_for_lengths
from energymin.physics.profile import Profile, lengths_for_area

__all__ = ["EDGE_CONDITIONS", "EDGE_TOL", "ClampedProblem", "profile_for_radius", "EdgeRadius", "edge_radius_of"]

#: The values of ``membrane.edge``.
EDGE_CONDITIONS = ("paper", "frame")
#: Tolerance of the edge-radius root find on the patch area, relative to
#: ``membrane.area`` (a looser ``solver.gtol`` loosens it to gtol times the
#: excess area, which is what the inner solve resolves).
EDGE_TOL = 1e-9
#: Largest area a clamped patch may hold, in units of ``membrane.area``.
MAX_AREA = 2.0
#: Bounds of the secant slope d A / d (pi R^2) that is trusted; outside them
#: the update assumes slope 1 (the excess area unchanged by R).
_SLOPE_BOUNDS = (0.2, 5.0)


def profile_for_radius(psi, dt, radius):
    """The profile of segment angles ``psi`` whose edge sits at ``radius``.

    Segment lengths ``L dt`` with ``L = radius / sum(dt cos psi)``: the area
    is free and the edge radius fixed (autograd-differentiable).

    Parameters
    ----------
    psi : (..., n) float
        Segment angles, rad; leading axes are a batch of profiles.
    dt : (n,) float
        Fractions of the total arclength, positive, summing to 1.
    radius : float
        Edge radius, nm (> 0).

    Returns
    -------
    Profile
    """
    return Profile.scaled(psi, dt, lambda unit: radius / unit.edge_radius)


@dataclass(frozen=True)
class ClampedProblem(Problem):
    """An energy of the segment angles of a patch clamped at edge radius R.

    The same terms as :class:`~energymin.solvers.problem.Problem`; the segment
    lengths follow from the edge radius instead of the area, so the area
    is free and the tension term lambda0 (A - pi R^2) makes lambda(S) =
    lambda0 the natural condition at the edge.  ``area`` is the target
    area (of the outer root find); the profile's own area may differ.

    Parameters
    ----------
    edge_radius : float
        R, nm.
    """

    edge_radius: float = 1.0

    def profile(self, x):
        return profile_for_radius(x, self.dt, self.edge_radius)

    @property
    def scale_condition(self):
        """``("edge_radius", R)``: the edge node sits at radius R (nm); see
        :attr:`Problem.scale_condition <energymin.solvers.problem.Problem.scale_condition>`."""
        return ("edge_radius", float(self.edge_radius))

    def _lengths(self, x):
        """Segment lengths ((n,), nm), inf where the profile cannot reach R."""
        span = float(numpy.sum(self.dt * numpy.cos(x)))
        if not span > 0.0:
            return numpy.full(self.dt.shape, numpy.inf)
        return self.edge_radius / span * self.dt

    def admissible(self, x):
        """False where the profile crosses the axis, or holds more than
        :data:`MAX_AREA` times the target area (a clamped patch under a load
        it cannot hold, a force past the tether barrier, would otherwise draw
        area in without end; the root find then shrinks R)."""
        x = numpy.asarray(x, float)
        lengths = self._lengths(x)
        if not numpy.all(numpy.isfinite(lengths)):
            return False
        r = numpy.concatenate([[0.0], numpy.cumsum(lengths * numpy.cos(x))])
        if not (numpy.all(numpy.isfinite(r)) and numpy.all(r[1:] > 0.0)):
            return False
        return bool(numpy.sum(numpy.pi * (r[:-1] + r[1:]) * lengths) <= MAX_AREA * self.area)

    def hessian_diagonal(self, x):
        """The bending estimate of d^2E/dpsi_j^2 at the clamped lengths, (n,) pN nm / rad^2
        (at the fixed-area lengths where the profile cannot reach R)."""
        x = numpy.asarray(x, float)
        lengths = self._lengths(x)
        if not numpy.all(numpy.isfinite(lengths)):
            lengths = numpy.asarray(lengths_for_area(x, self.dt, self.area))
        return hessian_diagonal_for_lengths(x, lengths, self.kappa)


def edge_radius_of(x, dt, area):
    """Edge radius of the fixed-area profile of angles ``x`` on ``dt``, nm."""
    x = numpy.asarray(x, float)
    return float(numpy.sum(numpy.asarray(lengths_for_area(x, numpy.asarray(dt, float), area)) * numpy.cos(x)))


class EdgeRadius:
    """The root find for the edge radius R at which the clamped patch has its area.

    Newton-like on u = pi R^2: u <- u - (A(u) - A_target) / slope, with the
    slope dA/du from the last two iterates (a secant) where it lies in
    (0.2, 5), else 1 (the excess area A - u unchanged by R, exact for a
    patch whose edge is flat), moving u by at most a factor 2 and keeping it in
[floor A_target, A_target].

    Parameters
    ----------
    area : float
        Target patch area A_target, nm^2.
    radius : float
        Starting edge radius, nm.
    floor : float
        Smallest pi R^2 / A_target tried: below it the patch has lent most
        of its area and the solve stops (:data:`energymin.solvers.equilibrium.EXHAUSTED_EDGE`
        squared, less a margin).
    """

    def __init__(self, area, radius, floor=0.2):
        self.area = float(area)
        self.floor = float(floor)
        self.radius = float(min(radius, numpy.sqrt(self.area / numpy.pi)))
        self._last = None  # (u, A) of the previous iterate
        self.iterations = 0

    def gap(self, area):
        """A - A_target, nm^2, of a solved profile of area ``area``."""
        return float(area) - self.area

    def update(self, area):
        """Take the solved area at the current radius; move the radius.

        Returns
        -------
        float
            The area gap A - A_target before the move, nm^2.
        """
        u = numpy.pi * self.radius**2
        gap = self.gap(area)
        slope = 1.0
        if self._last is not None:
            u_prev, gap_prev = self._last
            if u != u_prev:
                secant = (gap - gap_prev) / (u - u_prev)
                if _SLOPE_BOUNDS[0] < secant < _SLOPE_BOUNDS[1]:
                    slope = secant
        self._last = (u, gap)
        # At most a factor 2 in u per step, and never below the floor.
        u_new = min(max(u - gap / slope, 0.5 * u, self.floor * self.area), 2.0 * u, self.area)
        self.radius = float(numpy.sqrt(u_new / numpy.pi))
        self.iterations += 1
        return gap

    @property
    def last(self):
        """(radius nm, gap nm^2) of the last solved iterate passed to :meth:`update`, or None.

        After an update :attr:`radius` is the *next* radius to try, not yet
        solved; a report on a failed root find names this one.
        """
        if self._last is None:
            return None
        u, gap = self._last
        return float(numpy.sqrt(u / numpy.pi)), float(gap)

    @property
    def exhausted(self):
        """True when the radius sits on its floor and the patch still holds too much area."""
        return (self._last is not None and self._last[1] > 0.0
                and numpy.pi * self.radius**2 <= self.floor * self.area * (1.0 + 1e-12))

    def tolerance(self, excess, gtol):
        """Largest |A - A_target| accepted, nm^2 (see :data:`EDGE_TOL`)."""
        return max(EDGE_TOL * self.area, gtol * float(excess))
