"""Quasi-static kinetics: the time loop.

Time enters through the kinetics only.  Each step of length dt

1. advances the bound-linker fraction phi (Bell's law, the exact solution at
   fixed height, :func:`energymin.kinetics.linkers.step`) and the outer-leaflet
   [PS] (the exact solution at fixed mean curvature,
   :func:`energymin.kinetics.lipids.step`), adds the spatio-temporal noise,
   all on a fixed *material grid* of area coordinates, using the shape at the
   start of the step (``time.coupling = "split"``: first-order operator
   splitting) or, with ``"heun"``, the mean of the start shape and a
   predicted end shape (a second-order predictor-corrector, two solves);
2. brings the membrane back to mechanical equilibrium at those fields,
   warm-started from the previous shape (:func:`energymin.solvers.equilibrium.solve`
   without its coarse stages) or, with ``simulate(..., trend_steps=2 or 3)``,
   from the shape and edge radius extrapolated from the last steps
   (:func:`extrapolated_start`), to a tolerance relative to the change over
   the step (``time.relative_gtol``);
3. records a row of the time series and looks for events: the first
   overhang (psi past the vertical: the microparticle criterion) and
   pinch-off (a neck narrower than ``time.pinch_radius`` or a profile that
   touches itself), which ends the run.

A step whose minimisation does not converge is redone as two half steps,
recursively up to ``time.max_halvings`` times; the row reports how many
substeps it took.  A step that still fails stops the run (exit code 1).

The run's state is checkpointed every ``time.checkpoint_every`` steps into
the work folder ``OUTDIR.partial`` (atomically: a checkpoint is complete or
absent); ``resume=True`` continues from the last one.  The restored state is
exactly the state the uninterrupted run had, so the resumed time series is
the same.  On completion the output folder is written (as for static runs,
:func:`energymin.output.run_writer.write_kinetics_run`) and the work folder
removed.  A checkpoint is resumed only for the scene and version it was made
from (:mod:`energymin.output.checkpoint`: its format, the rules for the work
folder and :class:`~energymin.output.checkpoint.CheckpointError`).
"""

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy
from autograd import value_and_grad

from energymin.physics import closed_forms
from energymin.solvers import grid
from energymin.output import folders
from energymin.output.checkpoint import (
    State, clean_work_folder, load_checkpoint, prepare_work_folder, save_checkpoint, work_folder,
)
from energymin.output.names import CHECKPOINT_FILE
from energymin.output.progress import Progress
from energymin.output.run_writer import profile_columns, write_kinetics_run
from energymin.physics import model
from energymin.solvers.equilibrium import EXHAUSTED_EDGE, solve
from energymin.solvers.stopping import scaled_gradient
from energymin.physics.fields import CoatStep, MaterialField, ScaledCoat
from energymin.physics.profile import self_contact
from energymin.kinetics import lipids as ps_kinetics
from energymin.kinetics import linkers as linker_kinetics
from energymin.kinetics import noise as noise_model
from energymin.scene import scene_to_dict
from energymin.physics.terms import pressure as pressure_term
from energymin.solvers import records

__all__ = ["Run", "simulate", "material_grid", "self_touching", "runaway_cause", "run_kinetics",
           "extrapolated_start", "TREND_STEPS"]

#: The tightest tolerance a step's solve is given (``time.relative_gtol``):
#: above the rounding floor of the scaled gradient, measured 4e-12 at 100
#: nodes and 7e-11 at 400 on the WT bud.
MIN_STEP_GTOL = 1e-9
#: A bound fraction at the pole below this counts as "the linkers let go"
#: (:func:`runaway_cause`).
RUNAWAY_PHI = 0.01
#: The least rise of the pole over ``time.runaway_steps`` steps, as a
#: fraction of its height, that :func:`runaway_cause` reads as a runaway.
RUNAWAY_RISE = 0.1
#: The most equilibria a step's start is extrapolated from
#: (:func:`extrapolated_start`, ``simulate(..., trend_steps=...)``): 3, a
#: quadratic in time.  On the WT bud (examples/wt_bud, 100 nodes) steps 2-30
#: took 397 evaluations from the last shape, 307 from a linear and 251 from
#: a quadratic extrapolation; but a runaway (no equilibrium: fig6's PS + F)
#: ran on to another length and stop time (docs/performance.md), so the
#: default stays the last shape (1).
TREND_STEPS = 3
#: Weights of the polynomial extrapolation one step on through k equally
#: spaced points, oldest first.
_EXTRAPOLATION = {1: (1.0,), 2: (-1.0, 2.0), 3: (1.0, -3.0, 3.0)}


def material_grid(scene, n):
    """Area coordinates at which the kinetic fields are carried, (m,) nm^2.

    Uniform in the flat radius sqrt(a) over the patch (4 n points) and, with
    a coat, denser over twice the coat radius (2 n points), so that the
    coat and the region where linkers let go are well sampled.
    """
    area = scene.membrane.area
    pts = [area * numpy.linspace(0.0, 1.0, 4 * n + 1) ** 2]
    if scene.curvature is not None:
        reach = min(4.0 * scene.curvature.area, area)
        pts.append(reach * numpy.linspace(0.0, 1.0, 2 * n + 1) ** 2)
    return numpy.unique(numpy.concatenate(pts))


def self_touching(r, z, gap):
    """True where two far-apart parts of the profile come within ``gap``
    (:func:`energymin.physics.profile.self_contact`: the pinch-off test)."""
    return self_contact(r, z, gap)


@dataclass
class Run:
    """A finished (or stopped) kinetics run."""

    scene: object
    state: State
    final: object  # Equilibrium at the end
    stop_reason: str
    ok: bool
    wall_time_s: float

    def __repr__(self):
        """One line: the scene, the steps and how the run ended (the arrays are in to_dict())."""
        return (f"Run(scene={getattr(self.scene, 'name', '?')!r}, steps={self.state.step}, t={self.state.t:g} s, "
                f"ok={self.ok}, stop_reason={self.stop_reason!r})")

    def to_dict(self):
        """The numbers of this run as plain Python values (:mod:`energymin.solvers.records`).

        Returns
        -------
        dict
            "ok", "stop_reason", "wall_time_s" (s), "steps" (taken),
            "t_end" (s), "events" (the times of the first overhang, the stop
            and a runaway, s, and the stop reason), "scene" (as
            :func:`energymin.scene.scene_to_dict` writes it);
            "timeseries": the columns of timeseries.csv, each a list with one
            entry per step from step 0 (t in s, heights and radii in nm,
            energies in pN nm); "shapes": the saved shapes, each a dict of
            "t" (s) and the profile columns s, r, z (nm), psi (rad), H, C
            (1/nm), phi (lists, pole first; None where phi is not modelled);
            "final": the last equilibrium's
            :meth:`~energymin.solvers.equilibrium.Equilibrium.to_dict`.
        """
        rows = self.state.rows
        return records.plain({
            "ok": self.ok,
            "stop_reason": self.stop_reason,
            "wall_time_s": self.wall_time_s,
            "steps": self.state.step,
            "t_end": self.state.t,
            "events": {k: self.state.events.get(k) for k in
                       ("first_overhang_t", "stop_t", "runaway_t", "runaway")} | {"stop_reason": self.stop_reason},
            "scene": scene_to_dict(self.scene),
            "timeseries": {k: [row[k] for row in rows] for k in rows[0]} if rows else {},
            "shapes": self.state.shapes,
            "final": self.final.to_dict(),
        })

    def to_frame(self):
        """The time series as a pandas DataFrame: one row per step from step 0.

        The columns of timeseries.csv (t in s, heights and radii in nm,
        energies in pN nm).  Needs the pandas extra
        (``pip install 'energymin[pandas]'``; ImportError naming it otherwise).
        """
        return records.data_frame(self.state.rows)


def _coat(scene, a_material, ps):
    if scene.lipids is None:
        return None
    c = scene.curvature
    g = MaterialField(a_material, scene.lipids.gamma * ps)
    return ScaledCoat(CoatStep(1.0, c.area, c.edge_width), g)


def _phi_field(a_material, phi):
    return None if phi is None else MaterialField(a_material, phi)


def _edge_radius(eq):
    """The edge radius ``eq`` was clamped at (membrane.edge = "paper"), nm; None otherwise."""
    return getattr(eq.problem, "edge_radius", None)


def _equilibrate(scene, state, phi, ps, x0=None, dt0=None, edge_radius=None, memory=None):
    """The equilibrium at the fields ``phi``, ``ps``; warm-started from ``x0``, ``dt0``
    (and, under the paper edge, the edge radius that start was clamped at:
    ``edge_radius``, default the state's; and the warm start's Hessian factor
    ``memory``, which second-order solver settings reuse on the same nodes)."""
    if edge_radius is None and x0 is not None:
        edge_radius = state.edge_radius
    return solve(
        scene,
        x0=x0,
        dt0=dt0,
        phi=_phi_field(state.a_material, phi),
        coat=_coat(scene, state.a_material, ps),
        multiplier=state.multiplier if scene.pole is not None else None,
        edge_radius=edge_radius,
        adapt=x0 is None,
        memory=memory,
    )


def _shape_on_material(state, eq):
    """Height z (nm) and mean curvature H (1/nm) of ``eq`` on the material grid, (m,) each."""
    p = eq.profile
    a = state.a_material
    return numpy.interp(a, p.a_node, p.z), numpy.interp(a, p.a_node, p.H)


def _kinetics(scene, phi, ps, shape, dt, rng, noise=True):
    """Advance phi and [PS] over dt at a fixed shape; returns new arrays.

    Parameters
    ----------
    phi, ps : (m,) float or None
        Fields on the material grid at the start of the step.
    shape : tuple of (m,) float
        Height z (nm) and mean curvature H (1/nm) held during the step.
    noise : bool
        Add the spatio-temporal noise (the Heun predictor does not).
    """
    z, H = shape
    new_phi, new_ps = phi, ps
    if phi is not None:
        lk = scene.linkers
        new_phi = linker_kinetics.step(phi, z, dt, lk.stiffness, lk.bond_length, lk.k_on, lk.zeta,
                                       bell=lk.bell)
        if noise and scene.noise is not None:
            new_phi = noise_model.perturb(new_phi, scene.noise.amplitude, dt, rng)
    if ps is not None:
        new_ps = ps_kinetics.step(ps, H, dt, ps_kinetics.params(scene.lipids))
    return new_phi, new_ps


def _warm_start_gradient(scene, state, eq, phi, ps):
    """Scaled gradient of the shape ``eq`` under the fields ``phi``, ``ps``.

    What the step's minimisation starts from: it grows with the change of
    the fields over the step (at a pole-height multiplier held fixed).
    """
    # The problem eq was solved as (fixed area, or clamped at its edge radius
    # under membrane.edge = "paper"), with the step's new fields.  Pressure on
    # a region (pressure.area) is minimised with its ring frozen at the start
    # shape (equilibrium._solve_mechanics): the unfrozen term's gradient is
    # not the minimiser's (2.8e-4 against 4e-7 at a 60-node equilibrium).
    ring = None
    if model.pressure_region(scene) is not None:
        ring = pressure_term.frozen_ring(eq.problem.profile(eq.x))
    prob = replace(
        eq.problem,
        terms=model.build_terms(scene, _phi_field(state.a_material, phi), state.multiplier, 0.0,
                                _coat(scene, state.a_material, ps), ring),
    )
    _, grad = value_and_grad(prob.energy)(eq.x)
    return scaled_gradient(prob, eq.x, grad)


def _step_scene(scene, state, eq, phi, ps):
    """The scene with the step's tolerance (``time.relative_gtol``) as ``solver.gtol``.

    A fixed tolerance lets a warm start that is already within it stand
    (zero iterations) however the fields moved, and the error it leaves does
    not shrink with the step: on the WT bud at ``solver.gtol = 1e-4`` the
    z_max errors of 80 to 2.5 s steps scattered between 0.04 and 4.3 nm
    with no order (docs/kinetics.md#step-convergence).
    Reducing the warm start's gradient by a fixed factor makes the solve's
    error proportional to the change over the step.
    """
    g0 = _warm_start_gradient(scene, state, eq, phi, ps)
    tol = max(MIN_STEP_GTOL, min(scene.solver.gtol, scene.time.relative_gtol * g0))
    return replace(scene, solver=replace(scene.solver, gtol=tol))


def _row(step, t, eq, substeps):
    return {
        "step": step,
        "t": t,
        "pole_height": eq.pole_height,
        "z_max": eq.z_max,
        "phi_pole": None if eq.phi is None else float(eq.phi[0]),
        "C_pole": float(eq.C[0]),
        "energy": eq.energy["total"],
        **{f"energy_{k}": v for k, v in eq.energy.items() if k != "total"},
        "overhang": eq.overhang,
        "neck_radius": eq.neck_radius,
        "iterations": eq.iterations,
        "substeps": substeps,
        "converged": eq.converged,
        # The largest |tangent angle|, rad: past pi/2 is an overhang; between
        # two rows it locates the overhang's onset within a step.
        "max_abs_psi": float(numpy.max(numpy.abs(eq.x))),
        "event": "",
    }


def runaway_cause(scene, rows):
    """Why the recent steps are a runaway, or None.

    A pull above what the membrane alone can hold, once the linkers under
    it have let go, has no steady state: the pole rises step after step by
    an amount set by the step (the kinetics see the shape of the step's
    start), and a length read at the end would be the step's, not the
    physics'.  All of these must hold at the last row:

    * a point force F above the tether barrier f0 = 2 pi sqrt(kappa lambda0)
      (:func:`energymin.physics.closed_forms.tether_force`);
    * the linkers at the pole let go: phi_pole < :data:`RUNAWAY_PHI`;
    * the pole rose in each of the last ``time.runaway_steps`` steps, the
      last rise at least half the first (a relaxation toward a steady state
      slows instead), by at least :data:`RUNAWAY_RISE` of its height in all.

    Parameters
    ----------
    scene : Scene
    rows : list of dict
        The time series so far (``_row`` dicts, step 0 first).

    Returns
    -------
    str or None
    """
    n = scene.time.runaway_steps
    if n == 0 or scene.force is None or scene.linkers is None or len(rows) <= n:
        return None
    f0 = float(closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension))
    force = scene.force.value
    phi = rows[-1]["phi_pole"]
    if force <= f0 or phi is None or phi >= RUNAWAY_PHI:
        return None
    heights = numpy.array([r["pole_height"] for r in rows[-(n + 1):]])
    rises = numpy.diff(heights)
    total = heights[-1] - heights[0]
    if not (numpy.all(rises > 0) and rises[-1] >= 0.5 * rises[0] and total >= RUNAWAY_RISE * heights[-1]):
        return None
    span = rows[-1]["t"] - rows[-(n + 1)]["t"]
    return (
        f"runaway: the {force:g} pN force is above the tether barrier 2 pi sqrt(kappa lambda0) = {f0:.3g} pN,"
        f" the linkers at the pole have let go (phi_pole {phi:.2g} < {RUNAWAY_PHI:g}) and the pole rose"
        f" {total:.4g} nm in the last {n} steps ({total / span:.3g} nm/s, not slowing): no steady state,"
        " the length reached depends on the step"
    )


def _exhausted_cause(scene, eq):
    """A failed step whose patch is drawn in under a force above the barrier: a runaway, or None."""
    if scene.force is None or eq.edge_fraction >= EXHAUSTED_EDGE:
        return None
    f0 = float(closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension))
    if scene.force.value <= f0:
        return None
    return (
        f"runaway: the {scene.force.value:g} pN force is above the tether barrier 2 pi sqrt(kappa lambda0) ="
        f" {f0:.3g} pN and has drawn the patch edge in to {eq.edge_fraction:.2f} of its flat radius"
        " (the reservoir is exhausted): no steady state"
    )


def _shape(t, eq):
    """A saved shape: the time t (s) and the profile's columns (profile.csv's, (n+1,) each)."""
    return {"t": t, **{k: numpy.asarray(v, float) for k, v in profile_columns(eq).items()}}


def extrapolated_start(trend):
    """Segment angles and edge radius one step on from the last equilibria.

    The polynomial through the last ``k`` equilibria (k <= :data:`TREND_STEPS`,
    equally spaced in time, all on one node distribution), evaluated one
    step on: the last one (k = 1), ``2 x_n - x_(n-1)``, or
    ``3 x_n - 3 x_(n-1) + x_(n-2)``.  The shape and the edge radius are
    extrapolated each; an extrapolated shape that crosses the axis is
    replaced by the last one.  Only the start of the minimisation moves: the
    equilibrium it finds, and its tolerance, are the step's.

    Parameters
    ----------
    trend : list of Equilibrium
        Oldest first, at least one; the last is the step's warm start.

    Returns
    -------
    x : (n,) float
        Segment angles, rad.
    edge_radius : float or None
        nm, under ``membrane.edge = "paper"``; None otherwise.
    """
    last = trend[-1]
    if len(trend) == 1:
        return last.x, _edge_radius(last)
    weights = _EXTRAPOLATION[len(trend)]
    x = sum(w * eq.x for w, eq in zip(weights, trend))
    if not last.problem.admissible(x):
        x = last.x
    radius = _edge_radius(last)
    if radius is not None:
        radius = float(sum(w * _edge_radius(eq) for w, eq in zip(weights, trend)))
    return x, radius


def _solve_step(scene, state, warm, phi, ps, trend=None):
    """The equilibrium at the step's fields, warm-started from ``warm``.

    ``trend`` (the equilibria that led to ``warm``, ending with it): start
    from their extrapolation (:func:`extrapolated_start`) instead.
    Solved to the step's relative tolerance (:func:`_step_scene`).  Where
    that target lies below what rounding lets the scaled gradient reach
    (measured 2.2e-9 on a near-flat 40-node patch under 2 pN, whose small
    angles make the relative measure coarse), the solve is judged again at
    ``solver.gtol`` from where it stopped.
    """
    tight = _step_scene(scene, state, warm, phi, ps)
    x0, radius = extrapolated_start(trend or [warm])
    trial = _equilibrate(tight, state, phi, ps, x0=x0, dt0=warm.problem.dt, edge_radius=radius,
                         memory=warm.hessian_memory)
    if (not trial.converged and tight.solver.gtol < scene.solver.gtol
            and trial.scaled_gradient <= scene.solver.gtol):
        again = _equilibrate(scene, state, phi, ps, x0=trial.x, dt0=trial.problem.dt,
                             edge_radius=_edge_radius(trial), memory=trial.hessian_memory)
        trial = replace(again, iterations=again.iterations + trial.iterations,
                        evaluations=again.evaluations + trial.evaluations)
    return trial


def _one_step(scene, state, eq, phi, ps, dt, rng, trend=None):
    """Fields and equilibrium one step of length dt on from ``eq``: (eq, phi, ps).

    ``trend``: the equilibria of the steps of length dt that led to ``eq``
    (ending with it), whose extrapolation the first solve starts from.

    ``time.coupling = "split"``: the kinetics at the shape of ``eq``, then
    the equilibrium.  ``"heun"``: that is the predictor; the corrector
    advances the fields from the start again, at the mean of the start
    shape and the predicted one (on the material grid), and solves again,
    warm-started from the prediction.  The noise is drawn once, in the
    corrector.  Both kinetic updates are exact at a frozen shape, so the
    corrector's frozen mid-step shape makes the step second order.
    """
    start = _shape_on_material(state, eq)
    if scene.time.coupling == "heun":
        pred_phi, pred_ps = _kinetics(scene, phi, ps, start, dt, rng, noise=False)
        pred = _solve_step(scene, state, eq, pred_phi, pred_ps, trend)
        if not pred.converged:
            return pred, pred_phi, pred_ps
        end = _shape_on_material(state, pred)
        mid = tuple(0.5 * (u + v) for u, v in zip(start, end))
        new_phi, new_ps = _kinetics(scene, phi, ps, mid, dt, rng)
        warm = pred
    else:
        new_phi, new_ps = _kinetics(scene, phi, ps, start, dt, rng)
        warm = eq
    trial = _solve_step(scene, state, warm, new_phi, new_ps, trend if warm is eq else None)
    if warm is not eq:  # the step's work counts both solves
        trial = replace(trial, iterations=trial.iterations + warm.iterations,
                        evaluations=trial.evaluations + warm.evaluations)
    return trial, new_phi, new_ps


def _advance(scene, state, eq, phi, ps, dt, rng, depth, trend=None):
    """One step of length dt from equilibrium ``eq``; halves on failure.

    ``trend`` (see :func:`_one_step`) serves the whole step only: the half
    steps start from the last shape.  Returns (eq, phi, ps, substeps, ok).
    """
    rng_before = rng.bit_generator.state
    trial, new_phi, new_ps = _one_step(scene, state, eq, phi, ps, dt, rng, trend)
    if trial.converged or depth >= scene.time.max_halvings:
        return trial, new_phi, new_ps, 1, trial.converged
    rng.bit_generator.state = rng_before
    half = 0.5 * dt
    eq1, phi1, ps1, n1, ok1 = _advance(scene, state, eq, phi, ps, half, rng, depth + 1)
    if not ok1:
        return eq1, phi1, ps1, n1, False
    eq2, phi2, ps2, n2, ok2 = _advance(scene, state, eq1, phi1, ps1, half, rng, depth + 1)
    return eq2, phi2, ps2, n1 + n2, ok2


def _regrid(scene, eq):
    """The warm start carried to an adapted node distribution."""
    p = eq.profile
    dt_new = grid.adapted(p.s, p.c1, eq.x.size, edges=grid.material_edges(scene, p.s, p.r, p.a_node))
    return grid.resample_angles(eq.problem.dt, eq.x, dt_new), dt_new



def _initial_state(scene):
    n = scene.mesh.nodes - 1
    a_mat = material_grid(scene, n)
    seed = scene.noise.seed if scene.noise is not None else 0
    rng = numpy.random.default_rng(seed)
    phi = None
    if scene.linkers is not None:
        lk = scene.linkers
        phi0 = lk.phi if lk.phi is not None else 1.0 / (1.0 + lk.zeta)
        phi = numpy.full(a_mat.shape, float(phi0))
        if scene.noise is not None:
            phi = noise_model.initial(phi, scene.noise.initial, rng)
    ps = None
    if scene.lipids is not None:
        ps = numpy.full(a_mat.shape, float(ps_kinetics.params(scene.lipids).ps0))
    state = State(
        step=0, t=0.0, x=numpy.zeros(n), dt_grid=grid.uniform(n), multiplier=0.0,
        a_material=a_mat, phi=phi, ps=ps, rng_state=rng.bit_generator.state,
    )
    eq = _equilibrate(scene, state, phi, ps)
    state.x, state.dt_grid = eq.x, eq.problem.dt
    state.edge_radius = _edge_radius(eq)
    state.multiplier = eq.pole_force or 0.0
    return state, eq


def simulate(scene, workdir, resume=False, progress=True, on_step=None, resume_from=None, trend_steps=1):
    """Run the kinetics of a scene with a ``[time]`` table.

    Parameters
    ----------
    scene : Scene
    workdir : path
        Folder for checkpoints (created; the caller removes it when done).
    resume : bool
        Continue from the checkpoint in ``workdir`` if there is one; it must have
        been made from the same scene by this version
        (:func:`energymin.output.checkpoint.checkpoint_problem`), otherwise
        :class:`~energymin.output.checkpoint.CheckpointError` before anything is computed.
    progress : bool
        Show a progress line on a terminal.
    on_step : callable, optional
        Called as ``on_step(state, row)`` after every step (tests use it).
    resume_from : energymin.output.checkpoint.State, optional
        The state of the checkpoint in ``workdir``, already read and checked
        (:func:`energymin.output.checkpoint.load_checkpoint`; :func:`run_kinetics`
        passes what :func:`energymin.output.checkpoint.prepare_work_folder` read):
        continued without reading the file again, whatever ``resume``.
    trend_steps : {1, 2, 3}
        Start each step's minimisation from the last shape (1, the default)
        or from the extrapolation through the last 2 or 3 whole steps on the
        same node distribution (:func:`extrapolated_start`).  Fewer
        evaluations where the shape follows the fields smoothly; where the
        load has no equilibrium (a runaway) the steps' shapes depend on
        their start, and the run does not end where the default's does.

    Returns
    -------
    Run
    """
    if trend_steps not in _EXTRAPOLATION:
        raise ValueError(f"trend_steps must be 1, 2 or 3 (at most TREND_STEPS = {TREND_STEPS}), got {trend_steps!r}")
    t_start = time.perf_counter()
    work = Path(workdir)
    if not work.is_dir():
        work.mkdir(parents=True, exist_ok=True)
        folders.mark_folder(work, "partial")
    tm = scene.time
    state = resume_from
    if state is None and resume and (work / CHECKPOINT_FILE).exists():
        state = load_checkpoint(work, scene)
    if state is not None:
        clean_work_folder(work)
        eq = _equilibrate(scene, state, state.phi, state.ps, x0=state.x, dt0=state.dt_grid)
    else:
        state, eq = _initial_state(scene)
        state.rows.append(_row(0, 0.0, eq, 0))
        state.shapes.append(_shape(0.0, eq))
        save_checkpoint(work, state, scene)
    rng = numpy.random.default_rng()
    rng.bit_generator.state = state.rng_state
    stop_reason = "completed"
    ok = True
    # The equilibria of the last whole steps on the current node distribution,
    # oldest first, ending with eq: what the next step's start is extrapolated
    # from.  Emptied where a resumed run would have none (a checkpoint), at a
    # regrid and after a halved step.
    trend = [eq]
    bar = Progress(tm.steps, progress, unit="step", label=scene.name, initial=state.step)
    try:
        while state.step < tm.steps:
            if state.step > 0 and state.step % tm.regrid_every == 0 and scene.mesh.distribution == "adaptive":
                x, dt_grid = _regrid(scene, eq)
                eq = _equilibrate(scene, state, state.phi, state.ps, x0=x, dt0=dt_grid)
                trend = [eq]
            eq, phi, ps, substeps, converged = _advance(scene, state, eq, state.phi, state.ps, tm.step, rng, 0,
                                                        trend)
            trend = (trend + [eq])[-trend_steps:] if substeps == 1 else [eq]
            state.step += 1
            state.t = tm.step * state.step
            state.phi, state.ps = phi, ps
            state.x, state.dt_grid = eq.x, eq.problem.dt
            state.edge_radius = _edge_radius(eq)
            state.multiplier = eq.pole_force or 0.0
            state.rng_state = rng.bit_generator.state
            row = _row(state.step, state.t, eq, substeps)
            state.rows.append(row)
            events = []
            if eq.overhang and "first_overhang_t" not in state.events:
                state.events["first_overhang_t"] = state.t
                state.shapes.append(_shape(state.t, eq))
                events.append("first_overhang")
            elif state.step % tm.save_every == 0 or state.step == tm.steps:
                state.shapes.append(_shape(state.t, eq))
            neck = eq.neck_radius
            runaway = _exhausted_cause(scene, eq) if not converged else runaway_cause(scene, state.rows)
            if runaway is not None:
                stop_reason = runaway
                ok = False
                state.events["runaway_t"] = state.t
                state.events["runaway"] = runaway
                events.append("runaway")
            elif not converged:
                stop_reason = f"minimisation failed at t = {state.t:g} s after {tm.max_halvings} halvings: {eq.message}"
                ok = False
            elif neck is not None and neck < tm.pinch_radius:
                stop_reason = f"pinch-off: neck radius {neck:.3g} nm < {tm.pinch_radius:g} nm"
                events.append("pinch-off")
            elif self_touching(eq.profile.r, eq.profile.z, tm.pinch_radius):
                stop_reason = "pinch-off: the profile touches itself"
                events.append("pinch-off")
            row["event"] = " ".join(events)
            if stop_reason != "completed":
                state.events["stop_t"] = state.t
                if not any(s["t"] == state.t for s in state.shapes):
                    state.shapes.append(_shape(state.t, eq))
            if on_step is not None:
                on_step(state, row)
            bar.update(t=f"{state.t:g} s", z_max=f"{row['z_max']:.1f} nm",
                       phi_pole=None if row["phi_pole"] is None else f"{row['phi_pole']:.3f}")
            if stop_reason != "completed" or state.step % tm.checkpoint_every == 0 or state.step == tm.steps:
                save_checkpoint(work, state, scene)
                # A checkpoint does not hold the Hessian factor that second-order
                # settings carry from step to step (solver.method newton, ...), and
                # a resumed run starts without one: so does the run itself from here,
                # and a resumed run continues it to the bit (tests/test_kinetics_resume*).
                if eq.hessian_memory is not None:
                    eq.hessian_memory.forget()
                # Nor does it hold the trend: a resumed run starts the next step
                # from the last shape, and so does this one.
                trend = [eq]
            if stop_reason != "completed":
                break
    finally:
        bar.close()
    state.events["stop_reason"] = stop_reason
    return Run(scene, state, eq, stop_reason, ok, time.perf_counter() - t_start)


def run_kinetics(scene, outdir, resume=False, progress=True, overwrite=False):
    """Simulate and write the output folder; the work folder is OUTDIR.partial.

    Everything about the folders is decided before the first solve, under the lock of
    OUTDIR (which covers OUTDIR.partial): OUTDIR by
    :func:`energymin.output.folders.check_output_dir`; an existing OUTDIR.partial with a
    checkpoint is continued with ``resume`` (when made from the same scene and version,
    else :class:`~energymin.output.checkpoint.CheckpointError`), discarded with
    ``overwrite``, and otherwise refused (:class:`energymin.output.folders.OutputError`);
    :func:`energymin.output.checkpoint.prepare_work_folder`.

    Returns
    -------
    run : Run
    summary : dict
    """
    outdir = Path(outdir)
    work = work_folder(outdir)
    with folders.claim_output_dir(outdir, overwrite=overwrite, kind="kinetics"):
        start = prepare_work_folder(work, scene, resume, overwrite)
        run = simulate(scene, work, progress=progress, resume_from=start)
        summary = write_kinetics_run(run, outdir, overwrite=overwrite)
        folders.remove_owned(work)
    return run, summary
