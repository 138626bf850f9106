"""The shape at given fields: one minimisation, or the loops around it.

At a fixed bound-linker fraction phi and spontaneous curvature C the
equilibrium shape is a minimum of the scene's energy, except for three
conditions that the minimiser cannot hold by itself, each iterated around
it, warm-started from the last shape:

* *Pole-height control* (``[pole]``) is an augmented Lagrangian: each
  inner minimisation is followed by the multiplier update
  f <- f - mu (z_pole - h) until the pole sits at h; f is the holding force
  and mu the penalty weight (:func:`pole_penalty_weight`).
* *The seed's edge condition* (``membrane.edge = "paper"``) clamps the edge
  radius R and moves it until the clamped patch holds ``membrane.area``
  (:class:`energymin.solvers.edge.EdgeRadius`), in the same loop as the pole
  multiplier.
* *Pressure on a region* (``pressure.area``) freezes the ring radius^2 at
  the region's edge and updates it from the solved shape until it stops
  changing (:mod:`energymin.physics.terms.pressure`).

:func:`solve_shape` runs them; a :class:`Tally` counts what they spend.
"""

from dataclasses import dataclass, field

import numpy

from energymin.physics import closed_forms
from energymin.physics import model
from energymin.physics.terms import pressure as pressure_term
from energymin.solvers.edge import ClampedProblem
from energymin.solvers.minimizer import minimize
from energymin.solvers.newton import HessianMemory
from energymin.solvers.problem import Problem

__all__ = ["Tally", "solve_shape", "make_problem", "pole_penalty_weight", "POLE_TOL", "MAX_OUTER", "RING_TOL"]

#: Relative tolerance on the pole height under pole-height control, at most;
#: a looser solver tolerance loosens it to ``solver.gtol`` (tightening the
#: height far below the shape's own accuracy only costs iterations: measured
#: on the 50-node tether at gtol 1e-4, 818 evaluations against 261, the same
#: force to 1e-5; docs/accuracy.md).
POLE_TOL = 1e-6
#: Iterations allowed for the linker fixed point and the pole multiplier.
MAX_OUTER = 200
#: Relative change of the frozen ring force at which the fixed point of a
#: pressure on a region (``pressure.area``) stops.
RING_TOL = 1e-8


def pole_penalty_weight(scene):
    """Weight mu of the pole-height penalty, pN/nm: ten tether forces f0 per pole height."""
    f0 = closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension)
    return 10.0 * f0 / abs(scene.pole.height)


def make_problem(scene, dt, phi, multiplier, penalty_weight, coat=None, ring=None, edge_radius=None):
    """The fixed-area problem, or (``edge_radius`` given) the patch clamped at that radius.

    Parameters
    ----------
    scene : Scene
    dt : (n,) float
        Node distribution.
    phi : field or None
        Bound-linker fraction (scenes with linkers).
    multiplier, penalty_weight : float
        Pole-height control's multiplier (pN) and penalty weight (pN/nm).
    coat, ring : field or None
        See :func:`energymin.physics.model.build_terms`.
    edge_radius : float or None
        R, nm, of a clamped patch (``membrane.edge = "paper"``).

    Returns
    -------
    Problem or ClampedProblem
    """
    terms = model.build_terms(scene, phi, multiplier, penalty_weight, coat, ring)
    if edge_radius is not None:
        return ClampedProblem(dt=dt, area=scene.membrane.area, terms=terms, kappa=scene.membrane.kappa,
                              edge_radius=edge_radius)
    return Problem(dt=dt, area=scene.membrane.area, terms=terms, kappa=scene.membrane.kappa)


@dataclass
class Tally:
    """What the solve of one scene has spent, and the state its loops carry.

    Counts accumulate over the stages; the loop counts (``pole_iterations``,
    ``linker_iterations``, ``ring_iterations``, ``edge_iterations``) are
    reset by each stage: ``linker_iterations`` and ``ring_iterations`` are
    those of the stage's last loop, ``pole_iterations`` and
    ``edge_iterations`` sums over every pole and edge loop of the stage
    (linker and ring iterations included).  ``linker_stall`` is (iterations, change,
    best) when the linker fixed point stalled; ``edge_failed`` is
    (radius nm, area gap nm^2, tolerance nm^2) of the last clamped solve when
    the edge loop ended unmet.  ``pole_iterations`` counts, in each pole loop,
    the minimisations up to the one after which the pole sat at its height
    for good (the edge root find may minimise on with the pole in place).
    """

    iterations: int = 0
    evaluations: int = 0
    hessian_products: int = 0
    hessians: int = 0
    #: The last modified-Hessian factor (Newton, or the Hessian
    #: preconditioner), carried between the minimisations of the solve.
    hessian_memory: object = field(default_factory=HessianMemory)
    pole_iterations: int = 0
    linker_iterations: int = 0
    linker_stall: object = None
    ring_iterations: int = 0
    #: The edge-radius root find (membrane.edge = "paper"), carried over
    #: between the linker iterations and the stages; None for "frame".
    edge: object = None
    edge_iterations: int = 0
    edge_failed: object = None

    def count(self, minimum):
        """Add what one minimisation (a :class:`~energymin.solvers.result.Minimum`) spent."""
        self.iterations += minimum.iterations
        self.evaluations += minimum.evaluations
        self.hessian_products += minimum.hessian_products
        self.hessians += minimum.hessians

    def budget(self, maxiter):
        """Iterations left of the solve's budget ``solver.maxiter`` (at least 1)."""
        return max(1, maxiter - self.iterations)

    def spent(self, maxiter):
        """True once the solve's budget ``solver.maxiter`` is spent."""
        return self.iterations >= maxiter


def solve_shape(scene, dt, x, phi, multiplier, tally, coat=None):
    """Minimise at a fixed phi; iterate the pole multiplier and a region pressure's ring.

    Pressure on a region (``pressure.area``) is not conservative: the
    minimiser's term holds the ring radius^2 R(a) at the region's edge
    frozen (:mod:`energymin.physics.terms.pressure`), and R is updated from the
    solved shape until it stops changing (relative change of the ring force
    below ``RING_TOL``, or a re-solve that moves nothing).

    Parameters
    ----------
    scene : Scene
    dt, x : (n,) float
        Node distribution and starting segment angles (rad).
    phi : field or None
        Bound-linker fraction held fixed.
    multiplier : float
        Starting holding force of pole-height control, pN.
    tally : Tally
        Updated in place.
    coat : field or None
        Spontaneous curvature instead of the scene's.

    Returns
    -------
    problem : Problem
        The last problem minimised.
    minimum : Minimum
        Its minimum.
    multiplier : float
        The holding force after the last update, pN.
    loops_met : bool
        The pole height, the edge area and the ring each met their
        tolerance (those that apply).
    """
    step = model.pressure_region(scene)
    if step is None:
        return _solve_frozen(scene, dt, x, phi, multiplier, tally, coat)
    start = make_problem(scene, dt, phi, multiplier, 0.0, coat,
                         edge_radius=None if tally.edge is None else tally.edge.radius)
    ring = pressure_term.frozen_ring(start.profile(x))
    fixed = False
    for k in range(MAX_OUTER):
        before = tally.iterations
        prob, m, multiplier, held = _solve_frozen(scene, dt, x, phi, multiplier, tally, coat, ring)
        x = m.x
        p = prob.profile(x)
        new = pressure_term.frozen_ring(p)
        f_old = float(numpy.sum(pressure_term.ring_force(p, step, ring)))
        f_new = float(numpy.sum(pressure_term.ring_force(p, step, new)))
        change = abs(f_new - f_old) / max(abs(f_new), 1e-300)
        tally.ring_iterations = k + 1
        # a re-solve that moved nothing (no iteration in any of its inner
        # pole / edge minimisations) is as fixed as this tolerance can tell
        if change <= RING_TOL or (k > 0 and tally.iterations == before):
            fixed = True
            break
        if tally.spent(scene.solver.maxiter):
            break
        ring = new
    return prob, m, multiplier, held and fixed


def _solve_frozen(scene, dt, x, phi, multiplier, tally, coat=None, ring=None):
    """Minimise at a fixed phi (and frozen ring).

    With pole-height control the multiplier is iterated; with the seed's
    edge condition (``tally.edge`` set) the edge radius is iterated until
    the clamped patch holds ``membrane.area``; both in one loop, each
    minimisation warm-started from the last.
    """
    s = scene.solver
    gtol = s.gtol
    edge = tally.edge
    if scene.pole is None and edge is None:
        prob = make_problem(scene, dt, phi, 0.0, 0.0, coat, ring)
        m = minimize(prob, x, gtol, tally.budget(s.maxiter), s.history, precondition=s.precondition,
                     method=s.method, memory=tally.hessian_memory)
        tally.count(m)
        return prob, m, 0.0, True
    pole = scene.pole is not None
    h = scene.pole.height if pole else None
    mu = pole_penalty_weight(scene) if pole else 0.0
    held = not pole
    placed = edge is None
    inner = gtol
    tally.edge_failed = None
    unheld = -1  # the last minimisation after which the pole was off its height
    for k in range(MAX_OUTER):
        prob = make_problem(scene, dt, phi, multiplier, mu, coat, ring, None if edge is None else edge.radius)
        m = minimize(prob, x, inner, tally.budget(s.maxiter), s.history, precondition=s.precondition,
                     method=s.method, memory=tally.hessian_memory)
        tally.count(m)
        x = m.x
        p = prob.profile(x)
        if pole:
            gap = float(p.pole_height - h)
            multiplier = multiplier - mu * gap
            held = abs(gap) <= max(POLE_TOL, gtol) * abs(h)
            if not held:
                unheld = k
            if m.iterations == 0 and not held:
                # The multiplier moved too little to register at this tolerance:
                # solve more tightly, or the loop would stand still.
                inner = max(0.1 * inner, 1e-10)
        if edge is not None:
            tol = edge.tolerance(p.excess_area, gtol)
            gap_area = edge.gap(p.area)
            placed = abs(gap_area) <= tol
            tally.edge_iterations += 1
            if not placed:
                edge.update(p.area)
                if edge.exhausted:
                    break
        if held and placed:
            break
        if tally.spent(s.maxiter):
            break
    if pole:
        # The pole height's own count: the minimisations up to the one after
        # which it was held for good; the edge root find may go on minimising
        # with the pole in place (those count in edge_iterations only).
        tally.pole_iterations += min(k + 1, unheld + 2)
    if not placed:
        # the radius solved last (edge.radius has moved on to the next try)
        tally.edge_failed = (prob.edge_radius, gap_area, tol)
    # Re-solve is not needed: the multiplier after the update is the
    # derivative of the physical energy with respect to the pole height.
    return prob, m, multiplier, held and placed

