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
   without its coarse stages), to a tolerance relative to the change over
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
the same.  On completion the output folder is written (as for static runs)
and the work folder removed.

A checkpoint carries what it was made from: the scene (as a dict), the
SHA-256 of its canonical JSON, the energymin version and the checkpoint
format (:data:`CHECKPOINT_FORMAT`).  It is resumed only for the same scene
and version; anything else, and a checkpoint that cannot be read, raises
:class:`CheckpointError` (exit 2 on the command line) and leaves the work
folder as it was (docs/reliability.md).
"""

import hashlib
import json
import os
import secrets
import sys
import time
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy
from autograd import value_and_grad

from energymin import __version__
from energymin.physics import closed_forms
from energymin.solvers import grid
from energymin.output import io
from energymin.output.names import CHECKPOINT_FILE
from energymin.output import mesh
from energymin.physics import model
from energymin.app.run import profile_columns, summarize
from energymin.solvers.equilibrium import EXHAUSTED_EDGE, solve
from energymin.solvers.stopping import scaled_gradient
from energymin.physics.fields import CoatStep, MaterialField, ScaledCoat
from energymin.kinetics import lipids as ps_kinetics
from energymin.kinetics import linkers as linker_kinetics
from energymin.kinetics import noise as noise_model
from energymin.scene import scene_to_dict

__all__ = [
    "State", "Run", "simulate", "material_grid", "self_touching", "runaway_cause", "CHECKPOINT",
    "CHECKPOINT_FORMAT", "CheckpointError", "scene_hash", "read_checkpoint", "checkpoint_problem",
    "run_kinetics", "write_kinetics_run", "work_folder",
]

CHECKPOINT = CHECKPOINT_FILE
#: Layout of checkpoint.npz: 2 adds the scene, its hash and the format (1: none of them).
CHECKPOINT_FORMAT = 2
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
SHAPE_COLUMNS = ("s", "r", "z", "psi", "H", "C", "phi")
TIMESERIES = (
    "step", "t", "pole_height", "z_max", "phi_pole", "C_pole", "energy", "overhang",
    "neck_radius", "iterations", "substeps", "converged", "max_abs_psi", "event",
)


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
    """True where two far-apart parts of the profile come within ``gap``.

    "Far apart" is more than 2 pi gap of arclength: a smooth turn of radius
    gap brings its ends no closer than 2 gap, so only a real contact of two
    parts of the membrane (a closing neck) counts.  Distances from every
    node to every segment, vectorised (O(n^2) memory).
    """
    p = numpy.stack([r, z], axis=1)
    s = numpy.concatenate([[0.0], numpy.cumsum(numpy.hypot(numpy.diff(r), numpy.diff(z)))])
    a, b = p[:-1], p[1:]
    ab = b - a
    L2 = numpy.maximum(numpy.sum(ab * ab, axis=1), 1e-300)
    d = p[:, None, :] - a[None, :, :]
    t = numpy.clip(numpy.sum(d * ab[None], axis=2) / L2[None], 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    dist = numpy.linalg.norm(p[:, None, :] - closest, axis=2)
    s_seg = s[:-1][None, :] + t * numpy.sqrt(L2)[None, :]
    near = numpy.abs(s[:, None] - s_seg) <= 2.0 * numpy.pi * gap
    dist = numpy.where(near, numpy.inf, dist)
    return bool(numpy.min(dist) < gap)


@dataclass
class State:
    """Everything the loop needs to continue: what a checkpoint holds."""

    step: int
    t: float
    x: numpy.ndarray
    dt_grid: numpy.ndarray
    multiplier: float
    a_material: numpy.ndarray
    phi: object  # (m,) or None
    ps: object  # (m,) or None
    rng_state: object
    rows: list = field(default_factory=list)
    shapes: list = field(default_factory=list)  # dicts with "t" and SHAPE_COLUMNS
    events: dict = field(default_factory=dict)
    #: Edge radius of the last equilibrium under membrane.edge = "paper"
    #: (its clamped patch), nm; None for "frame".  The next solve starts its
    #: edge root find there, and a resumed run restarts exactly where it stopped.
    edge_radius: object = None


@dataclass
class Run:
    """A finished (or stopped) kinetics run."""

    scene: object
    state: State
    final: object  # Equilibrium at the end
    stop_reason: str
    ok: bool
    wall_time_s: float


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


def _equilibrate(scene, state, phi, ps, x0=None, dt0=None, edge_radius=None):
    """The equilibrium at the fields ``phi``, ``ps``; warm-started from ``x0``, ``dt0``
    (and, under the paper edge, the edge radius that start was clamped at:
    ``edge_radius``, default the state's)."""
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
    # under membrane.edge = "paper"), with the step's new fields.
    prob = replace(
        eq.problem,
        terms=model.build_terms(scene, _phi_field(state.a_material, phi), state.multiplier, 0.0,
                                _coat(scene, state.a_material, ps)),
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
    p = eq.profile
    phi = eq.phi if eq.phi is not None else numpy.full(p.r.shape, numpy.nan)
    cols = {"s": p.s, "r": p.r, "z": p.z, "psi": p.psi_node, "H": p.H, "C": eq.C, "phi": phi}
    return {"t": t, **{k: numpy.asarray(v, float) for k, v in cols.items()}}


def _solve_step(scene, state, warm, phi, ps):
    """The equilibrium at the step's fields, warm-started from ``warm``.

    Solved to the step's relative tolerance (:func:`_step_scene`).  Where
    that target lies below what rounding lets the scaled gradient reach
    (measured 2.2e-9 on a near-flat 40-node patch under 2 pN, whose small
    angles make the relative measure coarse), the solve is judged again at
    ``solver.gtol`` from where it stopped.
    """
    tight = _step_scene(scene, state, warm, phi, ps)
    trial = _equilibrate(tight, state, phi, ps, x0=warm.x, dt0=warm.problem.dt, edge_radius=_edge_radius(warm))
    if (not trial.converged and tight.solver.gtol < scene.solver.gtol
            and trial.scaled_gradient <= scene.solver.gtol):
        again = _equilibrate(scene, state, phi, ps, x0=trial.x, dt0=trial.problem.dt,
                             edge_radius=_edge_radius(trial))
        trial = replace(again, iterations=again.iterations + trial.iterations,
                        evaluations=again.evaluations + trial.evaluations)
    return trial


def _one_step(scene, state, eq, phi, ps, dt, rng):
    """Fields and equilibrium one step of length dt on from ``eq``: (eq, phi, ps).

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
        pred = _solve_step(scene, state, eq, pred_phi, pred_ps)
        if not pred.converged:
            return pred, pred_phi, pred_ps
        end = _shape_on_material(state, pred)
        mid = tuple(0.5 * (u + v) for u, v in zip(start, end))
        new_phi, new_ps = _kinetics(scene, phi, ps, mid, dt, rng)
        warm = pred
    else:
        new_phi, new_ps = _kinetics(scene, phi, ps, start, dt, rng)
        warm = eq
    trial = _solve_step(scene, state, warm, new_phi, new_ps)
    if warm is not eq:  # the step's work counts both solves
        trial = replace(trial, iterations=trial.iterations + warm.iterations,
                        evaluations=trial.evaluations + warm.evaluations)
    return trial, new_phi, new_ps


def _advance(scene, state, eq, phi, ps, dt, rng, depth):
    """One step of length dt from equilibrium ``eq``; halves on failure.

    Returns (eq, phi, ps, substeps, ok).
    """
    rng_before = rng.bit_generator.state
    trial, new_phi, new_ps = _one_step(scene, state, eq, phi, ps, dt, rng)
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
    dt_new = grid.adapted(p.s, p.c1, eq.x.size)
    return grid.resample_angles(eq.problem.dt, eq.x, dt_new), dt_new


class CheckpointError(io.OutputError):
    """A checkpoint that cannot be resumed (unreadable, or made from another scene or
    version); the message names the file and what differs. The work folder is kept."""


def scene_hash(scene_dict):
    """SHA-256 (hex) of a scene dict's canonical JSON (sorted keys, no spaces)."""
    text = json.dumps(io.to_jsonable(scene_dict), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _save_checkpoint(work, state, scene):
    """Write checkpoint.npz atomically: a temporary name unique to this write, then a rename."""
    scene_dict = scene_to_dict(scene)
    arrays = {
        "step": numpy.array(state.step),
        "t": numpy.array(state.t),
        "x": state.x,
        "dt_grid": state.dt_grid,
        "multiplier": numpy.array(state.multiplier),
        "edge_radius": numpy.array(numpy.nan if state.edge_radius is None else state.edge_radius),
        "a_material": state.a_material,
        "meta": numpy.array(
            json.dumps(
                {
                    "rng_state": state.rng_state,
                    "rows": state.rows,
                    "events": state.events,
                    "shape_times": [s["t"] for s in state.shapes],
                    "has_phi": state.phi is not None,
                    "has_ps": state.ps is not None,
                    "version": __version__,
                    "format": CHECKPOINT_FORMAT,
                    "scene": io.to_jsonable(scene_dict),
                    "scene_hash": scene_hash(scene_dict),
                },
                default=_json_default,
            )
        ),
    }
    if state.phi is not None:
        arrays["phi"] = state.phi
    if state.ps is not None:
        arrays["ps"] = state.ps
    for k, shape in enumerate(state.shapes):
        for col in SHAPE_COLUMNS:
            arrays[f"shape{k}_{col}"] = shape[col]
    tmp = work / f".checkpoint.tmp-{secrets.token_hex(4)}.npz"
    try:
        numpy.savez(tmp, **arrays)
        os.replace(tmp, work / CHECKPOINT)
    finally:
        if tmp.exists():
            tmp.unlink()


def _json_default(obj):
    if isinstance(obj, (numpy.integer,)):
        return int(obj)
    if isinstance(obj, (numpy.floating,)):
        return float(obj)
    if isinstance(obj, numpy.ndarray):
        return obj.tolist()
    if isinstance(obj, (numpy.bool_,)):
        return bool(obj)
    raise TypeError(type(obj))


_DISCARD = "rerun with --overwrite (and without --resume) to discard it and start again; nothing was changed"


def read_checkpoint(work):
    """Read ``work/checkpoint.npz``: (State, meta dict).

    Raises :class:`CheckpointError` naming the file when it cannot be read
    (truncated, not a checkpoint, keys missing); the file is left as it is.
    """
    path = Path(work) / CHECKPOINT
    try:
        with numpy.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            shapes = []
            for k, t in enumerate(meta["shape_times"]):
                shapes.append({"t": t, **{col: f[f"shape{k}_{col}"] for col in SHAPE_COLUMNS}})
            state = State(
                step=int(f["step"]),
                t=float(f["t"]),
                x=f["x"],
                dt_grid=f["dt_grid"],
                multiplier=float(f["multiplier"]),
                a_material=f["a_material"],
                phi=f["phi"] if meta["has_phi"] else None,
                ps=f["ps"] if meta["has_ps"] else None,
                rng_state=meta["rng_state"],
                rows=meta["rows"],
                shapes=shapes,
                events=meta["events"],
                edge_radius=(float(f["edge_radius"]) if "edge_radius" in f.files
                             and not numpy.isnan(f["edge_radius"]) else None),  # format 1 has none
            )
    except (OSError, EOFError, ValueError, KeyError, TypeError, IndexError, zipfile.BadZipFile) as exc:
        raise CheckpointError(path, f"cannot be read as an energymin checkpoint ({type(exc).__name__}: "
                                    f"{exc}); the partial run is kept", _DISCARD) from None
    if not isinstance(meta, dict):
        raise CheckpointError(path, "cannot be read as an energymin checkpoint", _DISCARD)
    return state, meta


def checkpoint_problem(work, scene):
    """Why the checkpoint in ``work`` cannot be resumed for ``scene`` (a sentence), or None.

    None also when there is no checkpoint. Resumable means: readable, of this format,
    written by this energymin version, from the same scene (every key, compared as
    :func:`energymin.output.io.scene_differences` does, and the hash of its canonical form).
    """
    path = Path(work) / CHECKPOINT
    if not path.exists():
        return None
    try:
        state, meta = read_checkpoint(work)
    except CheckpointError as err:
        return err.problem
    if meta.get("format") != CHECKPOINT_FORMAT or "scene" not in meta:
        return (f"was written in checkpoint format {meta.get('format', 1)} (energymin "
                f"{meta.get('version', '?')}), which does not record its scene, so it cannot be "
                f"checked against this one")
    if meta.get("version") != __version__:
        return (f"was written by energymin {meta.get('version')}; this is energymin {__version__}, "
                f"and a run is resumed only by the version that started it")
    now = scene_to_dict(scene)
    diff = io.scene_differences(meta["scene"], now)
    if diff or meta.get("scene_hash") != scene_hash(now):
        return ("was made from a different scene: " + "; ".join(diff or ["(scene hash differs)"]))
    return None


def _load_checkpoint(work, scene):
    """The state of a resumable checkpoint; :class:`CheckpointError` otherwise."""
    problem = checkpoint_problem(work, scene)
    if problem is not None:
        hint = _DISCARD
        if problem.startswith("was made from"):
            hint = "resume with the scene it was made from, or " + _DISCARD
        elif problem.startswith("was written by energymin"):
            hint = "resume it with that version, or " + _DISCARD
        raise CheckpointError(Path(work) / CHECKPOINT, problem, hint)
    return read_checkpoint(work)[0]


def _clean_work(work):
    """Remove checkpoint temporaries of killed writers (the caller holds the lock)."""
    for p in work.iterdir():
        if p.name != CHECKPOINT and p.name != io.MARKER_FILE and (
            p.name == "checkpoint.npz.tmp.npz" or (p.name.startswith(".checkpoint.tmp-") and p.suffix == ".npz")
        ):
            p.unlink(missing_ok=True)


class _Progress:
    """A one-line progress display on stderr (only on a terminal)."""

    def __init__(self, total, enabled):
        self.total = total
        self.enabled = enabled and sys.stderr.isatty()
        self.start = time.perf_counter()

    def update(self, state, row):
        if not self.enabled:
            return
        k = state.step
        frac = k / self.total
        bar = "#" * int(30 * frac)
        phi = "" if row["phi_pole"] is None else f" phi_pole {row['phi_pole']:.3f}"
        elapsed = time.perf_counter() - self.start
        sys.stderr.write(
            f"\r[{bar:<30}] step {k}/{self.total} t {state.t:8.1f} s z_max {row['z_max']:8.2f} nm{phi}"
            f" {elapsed:6.1f} s"
        )
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")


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


def simulate(scene, workdir, resume=False, progress=True, on_step=None):
    """Run the kinetics of a scene with a ``[time]`` table.

    Parameters
    ----------
    scene : Scene
    workdir : path
        Folder for checkpoints (created; the caller removes it when done).
    resume : bool
        Continue from the checkpoint in ``workdir`` if there is one; it must have
        been made from the same scene by this version (:func:`checkpoint_problem`),
        otherwise :class:`CheckpointError` before anything is computed.
    progress : bool
        Show a progress line on a terminal.
    on_step : callable, optional
        Called as ``on_step(state, row)`` after every step (tests use it).

    Returns
    -------
    Run
    """
    t_start = time.perf_counter()
    work = Path(workdir)
    if not work.is_dir():
        work.mkdir(parents=True, exist_ok=True)
        io.mark_folder(work, "partial")
    tm = scene.time
    if resume and (work / CHECKPOINT).exists():
        state = _load_checkpoint(work, scene)
        _clean_work(work)
        eq = _equilibrate(scene, state, state.phi, state.ps, x0=state.x, dt0=state.dt_grid)
    else:
        state, eq = _initial_state(scene)
        state.rows.append(_row(0, 0.0, eq, 0))
        state.shapes.append(_shape(0.0, eq))
        _save_checkpoint(work, state, scene)
    rng = numpy.random.default_rng()
    rng.bit_generator.state = state.rng_state
    stop_reason = "completed"
    ok = True
    bar = _Progress(tm.steps, progress)
    while state.step < tm.steps:
        if state.step > 0 and state.step % tm.regrid_every == 0 and scene.mesh.distribution == "adaptive":
            x, dt_grid = _regrid(scene, eq)
            eq = _equilibrate(scene, state, state.phi, state.ps, x0=x, dt0=dt_grid)
        eq, phi, ps, substeps, converged = _advance(scene, state, eq, state.phi, state.ps, tm.step, rng, 0)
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
        bar.update(state, row)
        if stop_reason != "completed" or state.step % tm.checkpoint_every == 0 or state.step == tm.steps:
            _save_checkpoint(work, state, scene)
        if stop_reason != "completed":
            break
    bar.close()
    state.events["stop_reason"] = stop_reason
    return Run(scene, state, eq, stop_reason, ok, time.perf_counter() - t_start)


def write_kinetics_run(run, outdir, n_theta=64, overwrite=False):
    """Write the output folder of a kinetics run atomically; return the summary.

    An existing ``outdir`` is replaced only when it is an energymin folder and
    ``overwrite`` is true (:func:`energymin.output.io.check_output_dir`).
    """

    eq = run.final
    summary = summarize(eq, n_theta)
    st = run.state
    rows = st.rows
    summary.update(
        {
            "converged": bool(run.ok and all(r["converged"] for r in rows)),
            "kinetics": {
                "steps": st.step,
                "t_end": st.t,
                "step": run.scene.time.step,
                "iterations_total": int(sum(r["iterations"] for r in rows)),
                "iterations_per_step_median": float(numpy.median([r["iterations"] for r in rows[1:]]))
                if len(rows) > 1 else None,
                "halved_steps": int(sum(1 for r in rows if r["substeps"] > 1)),
                "wall_time_s": run.wall_time_s,
            },
            "events": {
                "first_overhang_t": st.events.get("first_overhang_t"),
                "stop_t": st.events.get("stop_t"),
                "stop_reason": run.stop_reason,
                "runaway_t": st.events.get("runaway_t"),
                "runaway": st.events.get("runaway"),
            },
            "wall_time_s": run.wall_time_s,
        }
    )
    summary["scene"] = scene_to_dict(run.scene)
    with io.atomic_output_dir(outdir, overwrite=overwrite, kind="kinetics") as tmp:
        io.write_json(tmp / io.SUMMARY_FILE, summary)
        io.write_profile_csv(tmp / io.PROFILE_FILE, profile_columns(eq))
        terms = [k for k in rows[0] if k.startswith("energy_")]
        io.write_timeseries_csv(tmp / io.TIMESERIES_FILE, rows, list(TIMESERIES) + terms)
        shapes = {"t": numpy.array([s["t"] for s in st.shapes])}
        for k, s in enumerate(st.shapes):
            for col in SHAPE_COLUMNS:
                shapes[f"{col}_{k}"] = s[col]
        shapes["count"] = numpy.array(len(st.shapes))
        numpy.savez(tmp / io.RESULT_FILE, **shapes)
        fields = {"H": eq.profile.H, "C": eq.C}
        if eq.phi is not None:
            fields["phi"] = eq.phi
        mesh.write_mesh_files(tmp, eq.profile.r, eq.profile.z, fields, n_theta=n_theta, stem="shape")
        t_oh = st.events.get("first_overhang_t")
        if t_oh is not None:
            s = next(s for s in st.shapes if s["t"] == t_oh)
            f = {"H": s["H"], "C": s["C"]}
            if eq.phi is not None:
                f["phi"] = s["phi"]
            mesh.write_mesh_files(tmp, s["r"], s["z"], f, n_theta=n_theta, stem="first_overhang",
                                  formats=("ply",))
    return summary


def work_folder(outdir):
    """The work folder of a kinetics run: ``OUTDIR.partial`` beside ``OUTDIR``."""
    outdir = io._output_path(outdir)
    return outdir.with_name(outdir.name + ".partial")


def finished_run(outdir, scene):
    """Whether ``outdir`` holds a finished energymin run of this very scene.

    False when it holds no energymin run; :class:`energymin.output.io.OutputError` naming
    the keys when it holds a run of another scene.
    """
    outdir = Path(outdir)
    info = io.folder_info(outdir)
    if info is None or info["family"] != "run" or not (outdir / io.SUMMARY_FILE).is_file():
        return False
    try:
        old = io.read_json(outdir / io.SUMMARY_FILE).get("scene")
    except (OSError, ValueError, AttributeError):
        old = None
    diff = io.scene_differences(old, scene_to_dict(scene)) if isinstance(old, dict) else ["scene unreadable"]
    if diff:
        raise io.OutputError(outdir, "holds a finished run of a different scene (" + "; ".join(diff) + ")",
                             "add --overwrite to replace it, or choose another folder")
    return True


def _prepare_work(work, scene, resume, overwrite):
    """Apply the rules for an existing work folder before anything is computed.

    Returns whether to resume. Raises :class:`energymin.output.io.OutputError` (a folder that
    is not energymin's; an unfinished run without ``resume`` or ``overwrite``) or
    :class:`CheckpointError` (``resume`` against a checkpoint that cannot be resumed).
    """
    if not os.path.lexists(work):
        return False
    info = io.folder_info(work)
    if info is None or info["family"] != "partial":
        raise io.OutputError(work, "exists but is not an energymin work folder; energymin uses it for "
                                   "its checkpoints and will not touch it", "move it away or choose another -o")
    if not (work / CHECKPOINT).exists():
        return False  # killed before its first checkpoint: nothing to lose
    if resume:
        _load_checkpoint(work, scene)  # raises when it cannot be resumed
        return True
    if overwrite:
        left = io.remove_owned(work)
        if left:
            raise io.OutputError(work, f"holds files energymin did not write ({', '.join(left)})",
                                 "move them out; the checkpoint was discarded")
        return False
    try:
        state, _ = read_checkpoint(work)
        where = f" (checkpoint at step {state.step}, t = {state.t:g} s)"
    except CheckpointError:
        where = " (its checkpoint cannot be read)"
    raise io.OutputError(work, f"holds an unfinished run{where}",
                         "add --resume to continue it, or --overwrite to discard it and start again")


def run_kinetics(scene, outdir, resume=False, progress=True, overwrite=False):
    """Simulate and write the output folder; the work folder is OUTDIR.partial.

    Everything about the folders is decided before the first solve, under the lock of
    OUTDIR (which covers OUTDIR.partial): OUTDIR by :func:`energymin.output.io.check_output_dir`;
    an existing OUTDIR.partial with a checkpoint is continued with ``resume`` (when
    made from the same scene and version, else :class:`CheckpointError`), discarded
    with ``overwrite``, and otherwise refused (:class:`energymin.output.io.OutputError`).

    Returns
    -------
    run : Run
    summary : dict
    """
    outdir = Path(outdir)
    work = work_folder(outdir)
    with io.claim_output_dir(outdir, overwrite=overwrite, kind="kinetics"):
        resume = _prepare_work(work, scene, resume, overwrite)
        run = simulate(scene, work, resume=resume, progress=progress)
        summary = write_kinetics_run(run, outdir, overwrite=overwrite)
        io.remove_owned(work)
    return run, summary
