"""The minimisation problem: an energy of the unknowns and how to read them.

A :class:`Problem` holds the node distribution, the patch area and the
energy terms a scene asked for.  The unknowns ``x`` are the ``n`` segment
angles psi (rad); the segment lengths follow from the fixed patch area
(:func:`~energymin.physics.profile.lengths_for_area`).  Problems are cheap to build
and immutable: changing a parameter (a pole-height multiplier, a linker
field) makes a new one.
"""

from dataclasses import dataclass, field

import numpy

from energymin.physics.profile import lengths_for_area, profile_for_area

__all__ = ["Problem"]


@dataclass(frozen=True)
class Problem:
    """An energy of the segment angles of a patch of fixed area.

    Parameters
    ----------
    dt : (n,) float
        Node distribution: the fraction of the total arclength taken by each
        segment (positive, sums to 1).
    area : float
        Patch area, nm^2.
    terms : dict of str -> callable
        Energy terms, each a function of a :class:`~energymin.physics.profile.Profile`
        returning pN nm.  Only the terms present are ever evaluated.
    kappa : float
        Bending modulus, pN nm: the scale of the energy and of the stiffness
        estimate used to precondition the minimiser.
    """

    dt: numpy.ndarray
    area: float
    terms: dict = field(default_factory=dict)
    kappa: float = 1.0

    @property
    def n(self):
        """Number of segments (the number of unknowns)."""
        return self.dt.shape[0]

    def profile(self, x):
        """The :class:`~energymin.physics.profile.Profile` of the unknowns ``x`` ((n,))."""
        return profile_for_area(x, self.dt, self.area)

    def energy(self, x):
        """Total energy, pN nm (autograd-differentiable)."""
        p = self.profile(x)
        total = 0.0
        for fn in self.terms.values():
            total = total + fn(p)
        return total

    def breakdown(self, x):
        """Energy of each term and their total, pN nm, as plain floats."""
        p = self.profile(numpy.asarray(x, float))
        parts = {name: float(fn(p)) for name, fn in self.terms.items()}
        parts["total"] = float(sum(parts.values()))
        return parts

    def admissible(self, x):
        """False where the profile crosses the axis (r < 0 off the pole).

        Such a profile is not a surface, and its energy is meaningless (the
        area terms change sign); the minimiser treats it as infinitely
        costly.  Plain numpy: not for differentiation.
        """
        x = numpy.asarray(x, float)
        with numpy.errstate(invalid="ignore"):  # sqrt of a negative area: not admissible
            lengths = numpy.asarray(lengths_for_area(x, self.dt, self.area))
        r = numpy.cumsum(lengths * numpy.cos(x))
        return bool(numpy.all(numpy.isfinite(r)) and numpy.all(r > 0.0))

    def stiffness(self, x):
        """Estimate of the Hessian diagonal, d^2E/dpsi_j^2, pN nm / rad^2: (n,).

        Bending dominates at fine resolution: rotating segment j changes the
        meridional curvature of its two end cells by 1/h, which costs about
        2 pi kappa (r_mid_j + l_j) / l_j.  Used to precondition L-BFGS and to
        turn a gradient into an angle correction.
        """
        x = numpy.asarray(x, float)
        lengths = numpy.asarray(lengths_for_area(x, self.dt, self.area))
        r = numpy.concatenate([[0.0], numpy.cumsum(lengths * numpy.cos(x))])
        r_mid = numpy.abs(0.5 * (r[:-1] + r[1:]))
        return 2.0 * numpy.pi * self.kappa * (r_mid + lengths) / lengths

    def scaled_gradient(self, x, grad, stiffness=None):
        """The convergence measure: a relative Newton correction of the angles.

        ``max_j |dE/dpsi_j| / D_j``, with ``D_j`` the stiffness estimate
        (:meth:`stiffness`), is the largest correction of a tangent angle that
        a Newton step would make; it is divided by the largest tangent angle
        of the shape, so it does not depend on the scale of the energy: a
        near-flat patch under 0.01 pN and a tether under 20 pN are judged
        alike.  Dimensionless.
        """
        x = numpy.asarray(x, float)
        d = self.stiffness(x) if stiffness is None else stiffness
        size = max(float(numpy.max(numpy.abs(x))), 1e-12)
        return float(numpy.max(numpy.abs(grad) / d) / size)
