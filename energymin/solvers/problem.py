"""The minimisation problem: an energy of the unknowns and how to read them.

A :class:`Problem` holds the node distribution, the patch area and the
energy terms a scene asked for.  The unknowns ``x`` are the ``n`` segment
angles psi (rad); the segment lengths follow from the fixed patch area
(:func:`~energymin.physics.profile.lengths_for_area`).  Problems are cheap to build
and immutable: changing a parameter (a pole-height multiplier, a linker
field) makes a new one.

A Problem is the energy of the unknowns and nothing else: its value and
gradient (:meth:`Problem.energy`, autograd, also of a batch of
profiles), which unknowns describe a
surface (:meth:`Problem.admissible`), and the Hessian estimates a
preconditioner may use (:meth:`Problem.hessian_diagonal`,
:meth:`Problem.gauss_newton`).  When to stop is the minimiser's
(:mod:`energymin.solvers.stopping`).
"""

from dataclasses import dataclass, field

import numpy

from energymin.physics.profile import lengths_for_area, profile_for_area
from energymin.solvers.linearisation import linearise

__all__ = ["Problem", "hessian_diagonal_for_lengths"]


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
        Bending modulus, pN nm: the scale of the energy and of the Hessian
        diagonal estimate (:meth:`hessian_diagonal`) used to precondition the
        minimiser.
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
        """Total energy, pN nm (autograd-differentiable).

        ``x`` of shape (n,) gives a float; a batch (..., n) of angles gives
        the energies of its profiles, (...,), each as its own evaluation
        would (:func:`energymin.solvers.hessian.hessian` uses one batched
        trace for the n + 1 gradients of a forward-difference Hessian).
        """
        return self.energy_of_profile(self.profile(x))

    def energy_of_profile(self, profile):
        """The sum of the terms on a :class:`~energymin.physics.profile.Profile`, pN nm
        (float, or (...,) for a batch; autograd-differentiable)."""
        parts = [fn(profile) for fn in self.terms.values()]
        total = parts[0] if parts else 0.0
        for part in parts[1:]:
            total = total + part
        return total

    @property
    def scale_condition(self):
        """The condition that sets the length scale L of the segments (lengths L dt).

        ``("area", A)``: the profile's area is A (nm^2).  Read by the
        structured Hessian (:mod:`energymin.solvers.reduced_hessian`), which
        writes the geometry as local constraints and this one.
        """
        return ("area", float(self.area))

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

    def hessian_diagonal(self, x):
        """Estimate of the Hessian diagonal, d^2E/dpsi_j^2, pN nm / rad^2: (n,).

        Bending dominates at fine resolution: rotating segment j changes the
        meridional curvature of its two end cells by 1/h, which costs about
        2 pi kappa (r_mid_j + l_j) / l_j.  Used by the diagonal
        preconditioner and by the minimiser's convergence measure
        (:func:`energymin.solvers.stopping.scaled_gradient`) to turn a
        gradient into an angle correction.
        """
        x = numpy.asarray(x, float)
        lengths = numpy.asarray(lengths_for_area(x, self.dt, self.area))
        return hessian_diagonal_for_lengths(x, lengths, self.kappa)

    def gauss_newton(self, x):
        """The terms' Gauss-Newton Hessian estimates at ``x``, summed, with the linearisation.

        Each term may carry a positive semi-definite estimate of its Hessian
        in the angles (:attr:`energymin.physics.terms.Term.hessian_estimate`,
        a :class:`~energymin.physics.terms.GaussNewton`), built from the
        geometry linearised at ``x`` with the segment lengths held fixed
        (:func:`energymin.solvers.linearisation.linearise`).  Used only to
        precondition the minimiser
        (:class:`energymin.solvers.gauss_newton_factor.GaussNewtonFactor`).
        Plain numpy: not for differentiation.

        Parameters
        ----------
        x : (n,) float
            Segment angles, rad.

        Returns
        -------
        (GaussNewton, Linearisation) or None
            None when no term has an estimate (the profile is then not
            linearised).
        """
        estimates = self._gauss_newton_terms(x)
        if estimates is None:
            return None
        parts, lin = estimates
        parts = list(parts.values())
        total = parts[0]
        for part in parts[1:]:
            total = total + part
        return total, lin

    def hessian_estimates(self, x):
        """The Gauss-Newton Hessian estimate of each term that carries one, as dense matrices.

        Parameters
        ----------
        x : (n,) float
            Segment angles, rad.

        Returns
        -------
        dict of str -> (n, n) float
            pN nm / rad^2, one entry per term with an estimate, in the order
            of :attr:`terms`; empty when no term has one.  O(n^2): for checks
            (:meth:`gauss_newton` is what the minimiser uses).
        """
        estimates = self._gauss_newton_terms(x)
        if estimates is None:
            return {}
        parts, lin = estimates
        return {name: part.dense(lin) for name, part in parts.items()}

    def _gauss_newton_terms(self, x):
        # ({name: GaussNewton} of the terms with an estimate, Linearisation), or None
        estimators = {name: t.hessian_estimate for name, t in self.terms.items()
                      if getattr(t, "hessian_estimate", None)}
        if not estimators:
            return None
        lin = linearise(self.profile(numpy.asarray(x, float)))
        parts = {name: estimate(lin) for name, estimate in estimators.items()}
        return parts, lin


def hessian_diagonal_for_lengths(x, lengths, kappa):
    """The bending estimate 2 pi kappa (r_mid + l) / l of d^2E/dpsi_j^2, (n,) pN nm / rad^2.

    Parameters
    ----------
    x, lengths : (n,) float
        Segment angles (rad) and lengths (nm).
    kappa : float
        Bending modulus, pN nm.
    """
    r = numpy.concatenate([[0.0], numpy.cumsum(lengths * numpy.cos(x))])
    r_mid = numpy.abs(0.5 * (r[:-1] + r[1:]))
    return 2.0 * numpy.pi * kappa * (r_mid + lengths) / lengths
