"""Mechanical equilibrium of a scene: the static solver.

:func:`solve` turns a :class:`~energymin.scene.Scene` into an
:class:`Equilibrium`:

1. *Coarse to fine* (here).  The shape is solved on a quarter, then half,
   then the full node count.  The first distribution is graded toward the
   pole (:func:`energymin.solvers.grid.graded`); each later one is adapted
   to the curvature of the shape just solved
   (:func:`energymin.solvers.grid.adapted`), and the angles are carried over
   (:func:`energymin.solvers.grid.resample_angles`).  Starting the full
   problem near its answer is what keeps L-BFGS from stalling on buds and
   tethers.
2. *Linkers without kinetics* are solved to their steady state on each
   stage (:mod:`energymin.solvers.steady_state`).
3. *Pole-height control*, *the seed's edge condition*
   (``membrane.edge = "paper"``, the default; ``"frame"`` leaves the edge
   radius free) and *a pressure on a region* are loops around each
   minimisation (:mod:`energymin.solvers.mechanics`).

"Converged" means every one of these loops met its tolerance: the scaled
gradient below ``solver.gtol``, the pole within ``1e-6 |h|`` of its
height (:data:`energymin.solvers.mechanics.POLE_TOL`), phi changing by less
than :data:`energymin.solvers.steady_state.PHI_TOL`, and the clamped patch's
area within :data:`energymin.solvers.edge.EDGE_TOL` of ``membrane.area``
(or ``solver.gtol`` times the excess area where that is looser,
:meth:`energymin.solvers.edge.EdgeRadius.tolerance`); and every stage was solved.  :func:`_equilibrium` is the one place that
decides it and writes the message that says why not.
"""

import time
from dataclasses import dataclass, field

import numpy

from energymin.physics import closed_forms
from energymin.physics import model
from energymin.physics.profile import self_intersections
from energymin.solvers import grid
from energymin.solvers import guess
from energymin.solvers.edge import EdgeRadius, edge_radius_of
from energymin.solvers.mechanics import MAX_OUTER, POLE_TOL, Tally
from energymin.solvers.problem import Problem
from energymin.scene import scene_to_dict
from energymin.scene.changes import with_changes
from energymin.solvers import records
from energymin.solvers.steady_state import COARSE_PHI_TOL, PHI_TOL, solve_on_grid

__all__ = ["Equilibrium", "solve", "neck_radius", "stage_nodes", "stage_gtol", "EXHAUSTED_EDGE"]

#: An edge radius below this fraction of the flat patch radius is reported:
#: the fixed-area patch has lent most of its area and no longer stands for an
#: unbounded reservoir.
EXHAUSTED_EDGE = 0.5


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
        Minimisations, each followed by a multiplier update, that
        pole-height control needed in the last stage (linker and ring
        iterations included): in each pole loop, those up to the one after
        which the pole sat at its height for good.  Under the seed's edge
        condition the same loop may minimise on to place the edge radius
        with the pole in place; those count in ``edge_iterations`` only.
    edge_iterations : int or None
        Minimisations of the edge-radius root find of the seed's edge
        condition (``membrane.edge = "paper"``) in the last stage, all
        linker and pole iterations included; None for ``"frame"``.
    stages : list of dict
        Nodes, iterations and convergence (scaled gradient) of each
        coarse-to-fine stage; ``"tightened": True`` on a stage solved to
        ``solver.stage_gtol`` and then again to ``solver.gtol`` because its
        resampled profile could not start the next stage, or before the
        solve stopped on its drawn-in edge.
    wall_time_s : float
    message : str
    hessian_products : int
        Hessian-vector products (``solver.method = "trust-krylov"`` only).
    hessians : int
        Hessians taken (``solver.method = "newton"`` or ``"lbfgs-newton"``,
        ``solver.precondition = "hessian"``): dense ones, and sparse KKT
        systems beyond ``MAX_DENSE`` unknowns.
    hessian_memory : HessianMemory or None
        The last modified-Hessian factor of the solve, for a warm start's
        ``solve(..., memory=...)`` (:class:`energymin.solvers.newton.HessianMemory`).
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
    hessians: int = 0
    hessian_memory: object = field(default=None, repr=False, compare=False)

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

    def __repr__(self):
        """One line: the scene, the nodes and the outcome (the arrays are in to_dict())."""
        return (f"Equilibrium(scene={getattr(self.scene, 'name', '?')!r}, nodes={self.nodes}, "
                f"converged={self.converged}, pole_height={self.pole_height:.6g} nm, "
                f"energy={self.energy.get('total', float('nan')):.6g} pN nm)")

    def to_dict(self):
        """The numbers of this equilibrium as plain Python values (:mod:`energymin.solvers.records`).

        Returns
        -------
        dict
            The keys of summary.json that need no revolved mesh, with the
            same meaning: "converged", "message", "nodes", "iterations",
            "evaluations", "hessian_products", "hessians" (dense Hessians of
            the second-order settings), "scaled_gradient", "wall_time_s" (s), "energy" (pN nm per term and "total"),
            "pole_height", "z_max" (nm), "pole_force" (pN or None),
            "phi_pole", "area" (nm^2), "volume" (nm^3), "edge_radius" (nm),
            "overhang", "crosses_itself", "edge_fraction", "neck_radius" (nm
            or None), "linker_iterations", "pole_iterations",
            "edge_iterations", "stages", "scene" (as
            :func:`energymin.scene.scene_to_dict` writes it); and "profile":
            the columns of profile.csv, each a list of n+1 floats from the
            pole to the edge: "s", "r", "z" (nm), "psi" (rad), "H", "C"
            (1/nm), "phi" (None without linkers).
        """
        p = self.profile
        return records.plain({
            "converged": self.converged,
            "message": self.message,
            "nodes": self.nodes,
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "hessian_products": self.hessian_products,
            "hessians": self.hessians,
            "scaled_gradient": self.scaled_gradient,
            "wall_time_s": self.wall_time_s,
            "energy": self.energy,
            "pole_height": self.pole_height,
            "z_max": self.z_max,
            "pole_force": self.pole_force,
            "phi_pole": None if self.phi is None else self.phi[0],
            "area": p.area,
            "volume": p.volume,
            "edge_radius": p.r[-1],
            "overhang": self.overhang,
            "crosses_itself": self.crosses_itself,
            "edge_fraction": self.edge_fraction,
            "neck_radius": self.neck_radius,
            "linker_iterations": self.linker_iterations,
            "pole_iterations": self.pole_iterations,
            "edge_iterations": self.edge_iterations,
            "stages": self.stages,
            "scene": scene_to_dict(self.scene),
            "profile": {**self._profile_columns(), "phi": self.phi},
        })

    def to_frame(self):
        """The profile as a pandas DataFrame: one row per node, pole first.

        Columns s, r, z (nm), psi (rad), H, C (1/nm), phi (NaN without
        linkers), as in profile.csv.  Needs the pandas extra
        (``pip install 'energymin[pandas]'``; ImportError naming it otherwise).
        """
        return records.data_frame(self._profile_columns())

    def _profile_columns(self):
        """The columns of profile.csv, name -> (n+1,) float, pole first (phi NaN without linkers)."""
        p = self.profile
        phi = self.phi if self.phi is not None else numpy.full(p.r.shape, numpy.nan)
        return {"s": p.s, "r": p.r, "z": p.z, "psi": p.psi_node, "H": p.H, "C": self.C, "phi": phi}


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


def solve(scene, x0=None, dt0=None, phi=None, progress=None, coat=None, multiplier=None, adapt=True,
          edge_radius=None, memory=None):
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
    memory : HessianMemory, optional
        A modified-Hessian factor to start from (a warm start's,
        :attr:`Equilibrium.hessian_memory`): used by ``solver.method =
        "newton"`` / ``"lbfgs-newton"`` and ``solver.precondition =
        "hessian"`` while the node distribution is the one it was taken on.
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
    tally = Tally(hessian_memory=memory) if memory is not None else Tally()
    if scene.membrane.edge == "paper":
        if edge_radius is None:
            edge_radius = edge_radius_of(x, dt, scene.membrane.area)
        tally.edge = EdgeRadius(scene.membrane.area, edge_radius)
    stages = []
    stop = None  # why the stages ended before the last one: a _Stop
    sol = None  # the last stage's GridSolution
    loose = False  # whether the last stage was solved to a looser stage_gtol
    tightened = False  # a loose stage was solved again to gtol: so are the rest

    def tighten():
        # Solve the last, loosely solved stage to solver.gtol on its own nodes
        # (before it places the next stage's nodes or ends the solve); True
        # when that spent the iteration budget.
        nonlocal sol, x, multiplier, loose, tightened
        before = tally.iterations
        tally.edge_iterations = 0
        tally.pole_iterations = 0
        sol = solve_on_grid(scene, dt, x, tally=tally, phi=phi, phi_start=sol.phi, coat=coat,
                            multiplier=multiplier, phi_tol=COARSE_PHI_TOL)
        x, multiplier = sol.minimum.x, sol.multiplier
        stages[-1] = {**_stage_record(stages[-1]["nodes"], stages[-1]["iterations"] + tally.iterations - before,
                                      sol), "tightened": True}
        loose, tightened = False, True
        return tally.spent(scene.solver.maxiter)

    for i, count in enumerate(counts):
        if sol is not None or dt.size != count:
            dt_new, x_new = _next_nodes(scene, sol, dt, x, count, adaptive)
            fits = sol is None or Problem(dt_new, scene.membrane.area).admissible(x_new)
            if not fits and loose:
                # The loosely solved stage cannot start the next one (its
                # resampled profile crosses the axis).
                if tighten():  # the budget is spent
                    stop = _Stop("budget")
                    break
                dt_new, x_new = _next_nodes(scene, sol, dt, x, count, adaptive)
                fits = Problem(dt_new, scene.membrane.area).admissible(x_new)
            if not fits:
                # A neck narrower than the new spacing: the resampled profile
                # passes through the axis.  Keep the last stage's solution.
                stop = _Stop("resample", nodes=count + 1)
                break
            x, dt = x_new, dt_new
        before = tally.iterations
        tally.edge_iterations = 0
        tally.pole_iterations = 0
        final = i == len(counts) - 1
        # A stage before the last only places the next one's nodes and starts
        # it: solved to solver.stage_gtol (docs/accuracy.md, "Coarse stages").
        stage_scene = scene if final or tightened else _coarse(scene)
        loose = stage_scene is not scene
        sol = solve_on_grid(stage_scene, dt, x, tally=tally, phi=phi, phi_start=None if sol is None else sol.phi,
                            coat=coat, multiplier=multiplier, phi_tol=PHI_TOL if final else COARSE_PHI_TOL)
        x, multiplier = sol.minimum.x, sol.multiplier
        stages.append(_stage_record(count + 1, tally.iterations - before, sol))
        if progress is not None:
            progress(f"stage {len(stages)}/{len(counts)}: {count + 1} nodes, {stages[-1]['iterations']} iterations")
        if final:
            break
        if tally.spent(scene.solver.maxiter):
            stop = _Stop("budget")
            break
        if loose and _edge_fraction(scene, sol.problem.profile(x)) < EXHAUSTED_EDGE:
            # judged on the shape solved to gtol, not on the loose one (an edge
            # root find at its floor is not re-solved: its radius is final)
            if tighten():  # the budget is spent
                stop = _Stop("budget")
                break
        if _exhausted(scene, sol, x, tally):
            # The patch has lent most of its area: refining will not make a
            # reservoir of it (a force past the tether barrier would pull
            # iterations until maxiter in every stage).  A coarse stage that
            # crosses itself is not a reason to stop: a narrow neck can cross
            # at 50 nodes and open at 200 (the C = 0.016 bud).
            stop = _Stop("exhausted")
            break
    return _equilibrium(scene, sol, tally, stages, len(counts), stop, t_start, coat,
                        loose=stage_gtol(scene.solver) if loose and stop is not None else None)


@dataclass(frozen=True)
class _Stop:
    """Why the coarse-to-fine stages ended before the last one.

    ``reason`` is "resample" (the profile resampled to ``nodes`` nodes
    crosses the axis), "budget" (``solver.maxiter`` spent) or "exhausted"
    (the patch has lent most of its area).
    """

    reason: str
    nodes: int = 0




def _next_nodes(scene, sol, dt, x, count, adaptive):
    """The node distribution of the next stage (adapted to the last stage's
    solution, or uniform) and the angles resampled onto it: (count,) each."""
    if adaptive and sol is not None:
        p = sol.problem.profile(x)
        dt_new = grid.adapted(p.s, p.c1, count, edges=grid.material_edges(scene, p.s, p.r, p.a_node))
    else:
        dt_new = grid.uniform(count)
    return dt_new, grid.resample_angles(dt, x, dt_new)


def _exhausted(scene, sol, x, tally):
    """Whether the patch has lent most of its area (edge drawn in, or the edge root find at its floor)."""
    return bool(_edge_fraction(scene, sol.problem.profile(x)) < EXHAUSTED_EDGE
                or (tally.edge is not None and tally.edge.exhausted))


def _stage_record(nodes, iterations, sol):
    """One entry of :attr:`Equilibrium.stages`."""
    return {
        "nodes": nodes,
        "iterations": iterations,
        "converged": bool(sol.minimum.converged and sol.loops_met),
        "scaled_gradient": sol.minimum.scaled_gradient,
    }


def stage_gtol(solver):
    """The tolerance of the stages before the last: ``solver.stage_gtol`` (None: ``solver.gtol``),
    never tighter than ``solver.gtol``."""
    return solver.gtol if solver.stage_gtol is None else max(solver.stage_gtol, solver.gtol)


def _coarse(scene):
    """The scene solved by a stage before the last: ``solver.gtol`` loosened to :func:`stage_gtol`."""
    s = scene.solver
    loose = stage_gtol(s)
    if loose <= s.gtol:
        return scene
    return with_changes(scene, {"solver.gtol": loose})


def _edge_fraction(scene, profile):
    return float(profile.r[-1] / numpy.sqrt(scene.membrane.area / numpy.pi))


def _equilibrium(scene, sol, tally, stages, stage_count, stop, t_start, coat=None, loose=None):
    """The :class:`Equilibrium` of the last stage solved: the one place that
    decides whether the solve converged, and says why not.

    Parameters
    ----------
    scene : Scene
    sol : GridSolution
        The last stage's solution.
    tally : Tally
    stages : list of dict
        The stages solved.
    stage_count : int
        The stages planned.
    stop : _Stop or None
        Why the stages ended early, if they did.
    t_start : float
        ``time.perf_counter()`` at the start of the solve, s.
    coat : field or None
    loose : float or None
        The ``solver.stage_gtol`` the last stage was solved to, when the
        solve stopped after a loosely solved stage (a minimiser that met it
        met that tolerance, not ``solver.gtol``: the message says so).
    """
    prob, m, multiplier = sol.problem, sol.minimum, sol.multiplier
    x = m.x
    p = prob.profile(x)
    coat = coat if coat is not None else model.coat_of(scene)
    C = coat.at(p.a_node) if coat is not None else numpy.zeros_like(p.r)
    phi_nodes = sol.phi.at(p.a_node) if scene.linkers is not None else None
    parts = prob.breakdown(x)
    parts.pop("total")
    parts.pop("pole", None)
    parts["total"] = float(sum(parts.values()))
    converged = bool(m.converged and sol.loops_met and stop is None)
    notes = [m.message]
    edge_failed = tally.edge_failed
    if loose is not None and m.converged and m.scaled_gradient > scene.solver.gtol:
        # the minimiser met the stage's tolerance, not the scene's
        notes = [f"not converged (scaled gradient {m.scaled_gradient:.3g} > {scene.solver.gtol:g}: the solve"
                 f" stopped after a stage solved to solver.stage_gtol = {loose:g})"]
        if tally.edge is not None and edge_failed is None:
            # the stage placed its edge to the loose tolerance: judge it against gtol's
            gap, tol = tally.edge.gap(p.area), tally.edge.tolerance(p.excess_area, scene.solver.gtol)
            if abs(gap) > tol:
                edge_failed = (prob.edge_radius, gap, tol)
    crosses = bool(len(self_intersections(p.r, p.z)))
    if crosses:
        notes.append("the profile crosses itself (the membrane overlaps; the model has no steric repulsion)")
    edge = _edge_fraction(scene, p)
    exhausted = tally.edge is not None and tally.edge.exhausted
    if edge < EXHAUSTED_EDGE or exhausted:
        converged = False
        if exhausted:
            # Name the radius last solved (the root find's current radius is
            # the floor it would try next, never solved).
            solved, excess = tally.edge.last
            flat = numpy.sqrt(scene.membrane.area / numpy.pi)
            note = (f"stopped: the seed's edge condition lambda(S) = lambda0 finds no edge radius on this patch:"
                    f" clamped at {solved:.6g} nm ({solved / flat:.2f} of the flat patch radius) the patch holds"
                    f" {excess:+.3g} nm^2 more than membrane.area, and the root find goes no lower than"
                    f" {numpy.sqrt(tally.edge.floor) * flat:.4g} nm ({numpy.sqrt(tally.edge.floor):.2f}): no"
                    " equilibrium on this patch; enlarge membrane.area, or use membrane.edge = \"frame\"")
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
    if scene.pole is not None:
        h = scene.pole.height
        tol = max(POLE_TOL, scene.solver.gtol) * abs(h)
        if abs(p.pole_height - h) > tol:
            notes.append(f"pole height not reached: {p.pole_height:.8g} nm against pole.height = {h:g} nm"
                         f" (tolerance {tol:.2g} nm)")
    if scene.linkers is not None and tally.linker_iterations >= MAX_OUTER:
        notes.append("linker steady state not reached")
    if tally.ring_iterations >= MAX_OUTER:
        notes.append(f"the fixed point of the pressure on a region (pressure.area) not reached in {MAX_OUTER} "
                     "iterations of its frozen ring force")
    if tally.edge is not None and edge_failed is not None and not exhausted:  # the exhausted note says it
        radius, gap, tol = edge_failed
        notes.append(
            f"edge condition lambda(S) = lambda0 not met: the patch clamped at edge radius {radius:.6g} nm"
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
    message = "; ".join(notes)
    if stop is not None and stop.reason == "resample":
        message = (f"not converged at {scene.mesh.nodes} nodes: the profile resampled to {stop.nodes} nodes crosses"
                   f" the axis (a neck narrower than the node spacing); the result is stage {len(stages)}'s, at"
                   f" {stages[-1]['nodes']} nodes, where the minimiser said: " + message)
    if stop is not None:
        message += f"; stopped after stage {len(stages)} of {stage_count}"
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
        message=message,
        hessian_products=tally.hessian_products,
        hessians=tally.hessians,
        hessian_memory=tally.hessian_memory,
        crosses_itself=crosses,
        edge_iterations=tally.edge_iterations if tally.edge is not None else None,
    )
