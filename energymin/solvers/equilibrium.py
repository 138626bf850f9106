"""Mechanical equilibrium of a scene: the static solver.

:func:`solve` turns a :class:`~energymin.scene.Scene` into an
:class:`Equilibrium`:

1. *Coarse to fine.*  The shape is solved on a quarter, then half, then the
   full node count.  The first distribution is graded toward the pole
   (:func:`energymin.solvers.grid.graded`); each later one is adapted to the
   curvature of the shape just solved (:func:`energymin.solvers.grid.adapted`), and
   the angles are carried over (:func:`energymin.solvers.grid.resample_angles`).
   Starting the full problem near its answer is what keeps L-BFGS from
   stalling on buds and tethers.
2. *Pole-height control* is an augmented Lagrangian: each inner L-BFGS
   solve is followed by the multiplier update f <- f - mu (z_pole - h)
   until the pole sits at h; f is the holding force.
3. *Linkers without kinetics* are solved to their steady state: the shape
   is minimised at a given phi(a), phi is set to phi_eq(z) of that shape on
   the material coordinate, and so on until phi stops changing (a damped
   fixed-point iteration with Anderson acceleration; the count is
   reported).
4. *The seed's edge condition* (``membrane.edge = "paper"``, the default)
   clamps the edge radius R and finds the R at which the clamped patch
   holds ``membrane.area`` (:mod:`energymin.solvers.edge`), in the same loop as the
   pole multiplier; ``"frame"`` leaves the edge radius free.

"Converged" means every one of these loops met its tolerance: the scaled
gradient below ``solver.gtol``, the pole within ``1e-6 |h|`` of its
height, phi changing by less than ``PHI_TOL``, and the clamped patch's area
within :data:`energymin.solvers.edge.EDGE_TOL` of ``membrane.area``.
"""

import time
from dataclasses import dataclass, field, replace

import numpy

from energymin.physics import closed_forms
from energymin.solvers import grid
from energymin.solvers import guess
from energymin.physics import model
from energymin.physics.fields import MaterialField
from energymin.solvers.fixedpoint import Anderson
from energymin.solvers.minimizer import minimize
from energymin.solvers.edge import ClampedProblem, EdgeRadius, edge_radius_of
from energymin.solvers.problem import Problem
from energymin.physics.profile import self_intersections
from energymin.physics.terms import pressure as pressure_term
from energymin.physics.units import KBT

__all__ = ["Equilibrium", "solve", "solve_on_grid", "stage_nodes", "PHI_TOL", "POLE_TOL"]

#: Fixed-point tolerance on phi (max change at the nodes between iterations).
PHI_TOL = 1e-5
#: The same on the coarse stages, which only prepare a starting point.
COARSE_PHI_TOL = 1e-4
#: Relative tolerance on the pole height under pole-height control, at most;
#: a looser solver tolerance loosens it to ``solver.gtol`` (tightening the
#: height far below the shape's own accuracy only costs iterations: measured
#: on the 50-node tether at gtol 1e-4, 818 evaluations against 261, the same
#: force to 1e-5; docs/accuracy.md).
POLE_TOL = 1e-6
#: An edge radius below this fraction of the flat patch radius is reported:
#: the fixed-area patch has lent most of its area and no longer stands for an
#: unbounded reservoir.
EXHAUSTED_EDGE = 0.5
#: The linker fixed point stops when its change has not halved for this many
#: iterations (a converging one halves every 1 to 3; measured on a 30 pN
#: force held by soft-binding linkers it wandered between 0.005 and 0.3 for
#: 60 iterations of 1 to 3 s each).
LINKER_STALL = 15
#: Iterations allowed for the linker fixed point and the pole multiplier.
MAX_OUTER = 200
#: Relative change of the frozen ring force at which the fixed point of a
#: pressure on a region (``pressure.area``) stops.
RING_TOL = 1e-8


@dataclass(frozen=True)
class Equilibrium:
    """An equilibrium shape and how it was found.

    Attributes
    ----------
    scene : Scene
    problem : Problem
        The final problem (its node distribution and terms).
    x : (n,) float
        Segment angles, rad.
    profile : Profile
        Geometry of the shape (numpy arrays).
    C : (n+1,) float
        Spontaneous curvature at the nodes, 1/nm (zeros without a coat).
    phi : (n+1,) float or None
        Bound-linker fraction at the nodes (None without linkers).
    energy : dict
        Energy of each modelled term and "total", pN nm.  Pole-height
        control's constraint term is not physical energy and is not listed.
    converged : bool
    scaled_gradient : float
    iterations, evaluations : int
        L-BFGS iterations and energy evaluations over all stages and loops.
    pole_force : float or None
        Force holding a prescribed pole height, pN (positive pulls outward).
    linker_iterations : int or None
        Fixed-point iterations of the linker steady state (last stage).
    pole_iterations : int or None
        Multiplier updates of pole-height control (last stage).
    edge_iterations : int or None
        Minimisations of the edge-radius root find of the seed's edge
        condition (``membrane.edge = "paper"``) in the last stage, all
        linker and pole iterations included; None for ``"frame"``.
    stages : list of dict
        Nodes, iterations and convergence of each coarse-to-fine stage.
    wall_time_s : float
    message : str
    hessian_products : int
        Hessian-vector products (``solver.method = "trust-krylov"`` only).
    crosses_itself : bool
        Two non-adjacent segments of the profile cross or touch (the
        membrane overlaps itself: not an embedded surface).
    """

    scene: object
    problem: Problem
    x: numpy.ndarray
    profile: object
    C: numpy.ndarray
    phi: object
    energy: dict
    converged: bool
    scaled_gradient: float
    iterations: int
    evaluations: int
    pole_force: object
    linker_iterations: object
    pole_iterations: object
    stages: list = field(default_factory=list)
    wall_time_s: float = 0.0
    hessian_products: int = 0
    crosses_itself: bool = False
    message: str = ""
    edge_iterations: object = None

    @property
    def nodes(self):
        """Number of profile nodes (segments + 1)."""
        return self.x.size + 1

    @property
    def pole_height(self):
        """Height of the pole above the cortex plane, nm."""
        return float(self.profile.z[0])

    @property
    def z_max(self):
        """Largest height on the profile, nm."""
        return float(numpy.max(self.profile.z))

    @property
    def overhang(self):
        """True where the tangent passes the vertical somewhere (r decreasing)."""
        return bool(numpy.any(numpy.cos(self.x) < 0.0))

    @property
    def neck_radius(self):
        """Narrowest radius beyond the overhang, nm, or None without one."""
        return neck_radius(self.profile.r, self.x)

    @property
    def edge_fraction(self):
        """Edge radius over the flat patch radius sqrt(area / pi)."""
        return _edge_fraction(self.scene, self.profile)


def neck_radius(r, psi):
    """Radius at the first local minimum of r after the first overhang.

    Parameters
    ----------
    r : (n+1,) float
        Node radii, pole first.
    psi : (n,) float
        Segment angles.
    """
    back = numpy.flatnonzero(numpy.cos(psi) < 0.0)
    if back.size == 0:
        return None
    start = back[0]
    forward = numpy.flatnonzero(numpy.cos(psi[start:]) >= 0.0)
    end = start + (forward[0] if forward.size else psi.size - start)
    return float(r[end])


def stage_nodes(segments, from_flat=True, adaptive=True):
    """Segment counts of the coarse-to-fine stages, ending at ``segments``.

    From a flat start: a quarter, a half, then all (none below 40); from a
    shaped guess: straight to all.  An adaptive distribution then solves
    once more at full size on a distribution adapted to that solution.
    """
    counts = [segments]
    if from_flat:
        counts = sorted({max(40, segments // 4), max(40, segments // 2), segments})
        counts = [c for c in counts if c <= segments]
    if adaptive:
        counts.append(segments)
    return counts


def _pole_penalty_weight(scene):
    f0 = closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension)
    return 10.0 * f0 / abs(scene.pole.height)


def _make_problem(scene, dt, phi, multiplier, penalty_weight, coat=None, ring=None, edge_radius=None):
    """The fixed-area problem, or (``edge_radius`` given) the patch clamped at that radius."""
    terms = model.build_terms(scene, phi, multiplier, penalty_weight, coat, ring)
    if edge_radius is not None:
        return ClampedProblem(dt=dt, area=scene.membrane.area, terms=terms, kappa=scene.membrane.kappa,
                              edge_radius=edge_radius)
    return Problem(dt=dt, area=scene.membrane.area, terms=terms, kappa=scene.membrane.kappa)


@dataclass
class _Tally:
    iterations: int = 0
    evaluations: int = 0
    hessian_products: int = 0
    pole_iterations: int = 0
    linker_iterations: int = 0
    linker_stall: object = None
    ring_iterations: int = 0
    #: The edge-radius root find (membrane.edge = "paper"), carried over
    #: between the linker iterations and the stages; None for "frame".
    edge: object = None
    edge_iterations: int = 0
    edge_failed: object = None

    def budget(self, maxiter):
        """Iterations left of the solve's budget ``solver.maxiter`` (at least 1)."""
        return max(1, maxiter - self.iterations)

    def spent(self, maxiter):
        return self.iterations >= maxiter


def _solve_mechanics(scene, dt, x, phi, multiplier, tally, coat=None):
    """Minimise at a fixed phi; iterate the pole multiplier and a region pressure's ring.

    Pressure on a region (``pressure.area``) is not conservative: the
    minimiser's term holds the ring radius^2 R(a) at the region's edge
    frozen (:mod:`energymin.physics.terms.pressure`), and R is updated from the
    solved shape until it stops changing (relative change of the ring force
    below ``RING_TOL``, or a re-solve that moves nothing).
    """
    step = model.pressure_region(scene)
    if step is None:
        return _solve_frozen(scene, dt, x, phi, multiplier, tally, coat)
    start = _make_problem(scene, dt, phi, multiplier, 0.0, coat,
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
        prob = _make_problem(scene, dt, phi, 0.0, 0.0, coat, ring)
        m = minimize(prob, x, gtol, tally.budget(s.maxiter), s.history, precondition=s.precondition,
                     method=s.method)
        tally.iterations += m.iterations
        tally.evaluations += m.evaluations
        tally.hessian_products += m.hessian_products
        return prob, m, 0.0, True
    pole = scene.pole is not None
    h = scene.pole.height if pole else None
    mu = _pole_penalty_weight(scene) if pole else 0.0
    held = not pole
    placed = edge is None
    inner = gtol
    tally.edge_failed = None
    for k in range(MAX_OUTER):
        prob = _make_problem(scene, dt, phi, multiplier, mu, coat, ring, None if edge is None else edge.radius)
        m = minimize(prob, x, inner, tally.budget(s.maxiter), s.history, precondition=s.precondition,
                     method=s.method)
        tally.iterations += m.iterations
        tally.evaluations += m.evaluations
        tally.hessian_products += m.hessian_products
        x = m.x
        p = prob.profile(x)
        if pole:
            gap = float(p.pole_height - h)
            multiplier = multiplier - mu * gap
            tally.pole_iterations = k + 1
            held = abs(gap) <= max(POLE_TOL, gtol) * abs(h)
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
    if not placed:
        tally.edge_failed = (gap_area, tol)
    # Re-solve is not needed: the multiplier after the update is the
    # derivative of the physical energy with respect to the pole height.
    return prob, m, multiplier, held and placed


def _phi_steady(scene, profile):
    lk = scene.linkers
    return closed_forms.phi_eq(profile.z, lk.stiffness, lk.bond_length, lk.zeta, KBT, lk.bell)


def solve_on_grid(
    scene, dt, x, phi=None, multiplier=0.0, tally=None, phi_tol=PHI_TOL, phi_start=None, coat=None
):
    """Equilibrium on one node distribution, warm-started from ``x``.

    With linkers and no ``phi`` given (and no fixed phi in the scene), the
    linker steady state is found by fixed-point iteration.

    Parameters
    ----------
    scene : Scene
    dt : (n,) float
        Node distribution.
    x : (n,) float
        Starting segment angles.
    phi : field or None
        A given bound fraction (held fixed), e.g. from the kinetics.
    phi_start : field or None
        Where the linker fixed point starts (e.g. the previous stage's
        steady state); default: phi_eq at z = 0.
    coat : coat field or None
        Spontaneous curvature to use instead of the scene's (e.g. C following
        [PS] in the kinetics).
    multiplier : float
        Starting holding force for pole-height control, pN.
    phi_tol : float
        Tolerance of the linker fixed point.

    Returns
    -------
    prob, minimum, multiplier, phi_field, ok : tuple
        ``ok`` is False when the pole or linker loop did not meet its
        tolerance.
    """
    tally = tally if tally is not None else _Tally()
    steady = scene.linkers is not None and phi is None and scene.linkers.phi is None
    if scene.linkers is not None and phi is None:
        phi = phi_start if phi_start is not None else model.initial_phi(scene)
    if not steady:
        prob, m, multiplier, held = _solve_mechanics(scene, dt, x, phi, multiplier, tally, coat)
        return prob, m, multiplier, phi, held
    ok = False
    tally.linker_iterations = 0
    tally.linker_stall = None
    best, best_k = numpy.inf, 0
    mixer = Anderson(memory=5)
    for k in range(MAX_OUTER):
        prob, m, multiplier, held = _solve_mechanics(scene, dt, x, phi, multiplier, tally, coat)
        x = m.x
        if tally.edge is not None and tally.edge.exhausted:
            break
        p = prob.profile(x)
        old = phi.at(p.a_node)
        target = _phi_steady(scene, p)
        change = float(numpy.max(numpy.abs(target - old)))
        tally.linker_iterations = k + 1
        if change <= phi_tol:
            ok = held and m.converged
            break
        if tally.spent(scene.solver.maxiter):
            break
        if change < 0.5 * best:
            best, best_k = change, k
        elif k - best_k >= LINKER_STALL:
            tally.linker_stall = (k + 1, change, best)
            break
        phi = MaterialField(p.a_node, mixer.update(old, target))
    return prob, m, multiplier, phi, ok


def solve(scene, x0=None, dt0=None, phi=None, progress=None, coat=None, multiplier=None, adapt=True,
          edge_radius=None):
    """Mechanical equilibrium of a static scene.

    Parameters
    ----------
    scene : Scene
    x0, dt0 : (m,) float, optional
        A warm start: segment angles and their node distribution (any m).
        Given both, the coarse-to-fine stages are skipped.
    phi : field, optional
        Hold the bound-linker fraction at this field instead of solving for
        the steady state.
    coat : coat field, optional
        Spontaneous curvature instead of the scene's.
    multiplier : float, optional
        Starting holding force of pole-height control (a warm start), pN.
    adapt : bool
        With an adaptive distribution, end with a solve on a distribution
        adapted to the solution.  False keeps a warm start's distribution
        (the kinetics regrid on their own schedule).
    edge_radius : float, optional
        With ``membrane.edge = "paper"``, the edge radius the root find for
        the clamped patch starts from (a warm start's, nm); default: the
        radius the fixed-area profile of the start has.
    progress : callable, optional
        Called with a short message after each stage.

    Returns
    -------
    Equilibrium
    """
    t_start = time.perf_counter()
    n = scene.mesh.nodes - 1  # segments
    adaptive = scene.mesh.distribution == "adaptive"
    if x0 is not None and dt0 is not None:
        counts = stage_nodes(n, from_flat=False, adaptive=adaptive and adapt)
        dt = numpy.asarray(dt0, float)
        x = numpy.asarray(x0, float)
    else:
        dt, x = guess.initial_guess(scene, n)
        counts = stage_nodes(n, from_flat=not numpy.any(x), adaptive=adaptive)
        if counts[0] != n:
            dt, x = guess.initial_guess(scene, counts[0])
    if multiplier is None:
        multiplier = 0.0
        if scene.pole is not None:
            multiplier = float(closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension))
    tally = _Tally()
    if scene.membrane.edge == "paper":
        if edge_radius is None:
            edge_radius = edge_radius_of(x, dt, scene.membrane.area)
        tally.edge = EdgeRadius(scene.membrane.area, edge_radius)
    stages = []
    stopped_early = False
    resample_failed = None
    prob = None
    phi_field = None  # the linker steady state carries over between stages
    for i, count in enumerate(counts):
        if prob is not None or dt.size != count:
            if adaptive and prob is not None:
                p = prob.profile(x)
                dt_new = grid.adapted(p.s, p.c1, count)
            else:
                dt_new = grid.uniform(count)
            x_new = grid.resample_angles(dt, x, dt_new)
            if prob is not None and not Problem(dt_new, scene.membrane.area).admissible(x_new):
                # A neck narrower than the new spacing: the resampled profile
                # passes through the axis.  Keep the last stage's solution.
                ok = False
                stopped_early = True
                resample_failed = count + 1
                break
            x, dt = x_new, dt_new
        before = tally.iterations
        tally.edge_iterations = 0
        final = i == len(counts) - 1
        prob, m, multiplier, phi_field, ok = solve_on_grid(
            scene, dt, x, phi, multiplier, tally, PHI_TOL if final else COARSE_PHI_TOL, phi_field, coat
        )
        x = m.x
        stages.append(
            {
                "nodes": count + 1,
                "iterations": tally.iterations - before,
                "converged": bool(m.converged and ok),
                "scaled_gradient": m.scaled_gradient,
            }
        )
        if progress is not None:
            progress(f"stage {len(stages)}/{len(counts)}: {count + 1} nodes, {stages[-1]['iterations']} iterations")
        if i < len(counts) - 1 and tally.spent(scene.solver.maxiter):
            ok = False
            stopped_early = True
            break
        if i < len(counts) - 1 and (_edge_fraction(scene, prob.profile(x)) < EXHAUSTED_EDGE
                                    or (tally.edge is not None and tally.edge.exhausted)):
            # The patch has lent most of its area: refining will not make a
            # reservoir of it (a force past the tether barrier would pull
            # iterations until maxiter in every stage).  A coarse stage that
            # crosses itself is not a reason to stop: a narrow neck can cross
            # at 50 nodes and open at 200 (the C = 0.016 bud).
            ok = False
            stopped_early = True
            break
    eq = _equilibrium(scene, prob, x, m, multiplier, phi_field, ok, tally, stages, t_start, coat)
    if resample_failed is not None:
        eq = replace(eq, converged=False, message=(
            f"not converged at {scene.mesh.nodes} nodes: the profile resampled to {resample_failed} nodes crosses"
            f" the axis (a neck narrower than the node spacing); the result is stage {len(stages)}'s, at"
            f" {stages[-1]['nodes']} nodes, where the minimiser said: " + eq.message))
    if stopped_early:
        eq = replace(eq, message=eq.message + f"; stopped after stage {len(stages)} of {len(counts)}")
    return eq


def _edge_fraction(scene, profile):
    return float(profile.r[-1] / numpy.sqrt(scene.membrane.area / numpy.pi))


def _equilibrium(scene, prob, x, m, multiplier, phi_field, ok, tally, stages, t_start, coat=None):
    p = prob.profile(x)
    coat = coat if coat is not None else model.coat_of(scene)
    C = coat.at(p.a_node) if coat is not None else numpy.zeros_like(p.r)
    phi_nodes = phi_field.at(p.a_node) if scene.linkers is not None else None
    parts = prob.breakdown(x)
    parts.pop("total")
    parts.pop("pole", None)
    parts["total"] = float(sum(parts.values()))
    converged = bool(m.converged and ok)
    notes = [m.message]
    crosses = bool(len(self_intersections(p.r, p.z)))
    if crosses:
        notes.append("the profile crosses itself (the membrane overlaps; the model has no steric repulsion)")
    edge = _edge_fraction(scene, p)
    exhausted = tally.edge is not None and tally.edge.exhausted
    if edge < EXHAUSTED_EDGE or exhausted:
        converged = False
        if exhausted:
            note = (f"stopped: the seed's edge condition lambda(S) = lambda0 asks for an edge radius below"
                    f" {tally.edge.radius:.4g} nm ({numpy.sqrt(tally.edge.floor):.2f} of the flat patch radius) and"
                    " the patch still holds more than membrane.area there: no equilibrium on this patch; enlarge"
                    " membrane.area, or use membrane.edge = \"frame\"")
        else:
            note = (f"stopped: the edge is drawn in to {edge:.2f} of the flat patch radius (limit {EXHAUSTED_EDGE}):"
                    " the patch no longer stands for a reservoir; enlarge membrane.area")
        if scene.force is not None and scene.linkers is None:
            f0 = float(closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension))
            if abs(scene.force.value) > f0:
                note += (f" (the force {scene.force.value:g} pN exceeds the tether barrier f0 = {f0:.4g} pN: on an"
                         " unbounded reservoir there is no equilibrium; use [pole] for force-extension)")
        notes.append(note)
    if tally.spent(scene.solver.maxiter):
        notes.append(f"the iteration budget solver.maxiter = {scene.solver.maxiter} is spent")
    if scene.pole is not None and tally.pole_iterations >= MAX_OUTER:
        notes.append("pole height not reached")
    if scene.linkers is not None and tally.linker_iterations >= MAX_OUTER:
        notes.append("linker steady state not reached")
    if tally.ring_iterations >= MAX_OUTER:
        notes.append(f"the fixed point of the pressure on a region (pressure.area) not reached in {MAX_OUTER} "
                     "iterations of its frozen ring force")
    if tally.edge is not None and tally.edge_failed is not None:
        gap, tol = tally.edge_failed
        notes.append(
            f"edge condition lambda(S) = lambda0 not met: the patch clamped at edge radius {tally.edge.radius:.6g} nm"
            f" holds {gap:+.3g} nm^2 more than membrane.area (tolerance {tol:.2g} nm^2) after"
            f" {tally.edge_iterations} edge iterations"
        )
    if scene.linkers is not None and tally.linker_stall is not None:
        k, change, best = tally.linker_stall
        notes.append(
            f"linker steady state not found: the fixed point stalled (phi still changes by {change:.2g} after {k}"
            f" iterations, best {best:.2g}; tolerance {PHI_TOL:g}): the bound linkers may not hold this load"
            " in a steady state (they let go as the membrane lifts)"
        )
    return Equilibrium(
        scene=scene,
        problem=prob,
        x=x,
        profile=p,
        C=numpy.asarray(C, float),
        phi=None if phi_nodes is None else numpy.asarray(phi_nodes, float),
        energy=parts,
        converged=converged,
        scaled_gradient=m.scaled_gradient,
        iterations=tally.iterations,
        evaluations=tally.evaluations,
        pole_force=float(multiplier) if scene.pole is not None else None,
        linker_iterations=tally.linker_iterations if scene.linkers is not None else None,
        pole_iterations=tally.pole_iterations if scene.pole is not None else None,
        stages=stages,
        wall_time_s=time.perf_counter() - t_start,
        message="; ".join(notes),
        hessian_products=tally.hessian_products,
        crosses_itself=crosses,
        edge_iterations=tally.edge_iterations if tally.edge is not None else None,
    )
