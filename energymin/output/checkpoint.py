"""Checkpoints of a kinetics run: the state of the time loop in a file, and its work folder.

A kinetics run writing ``OUTDIR`` keeps its checkpoint in the work folder
``OUTDIR.partial`` beside it (:func:`work_folder`), written atomically
(:func:`save_checkpoint`: a complete checkpoint or none). The restored :class:`State`
is exactly the state the uninterrupted run had, so a resumed time series is the same.

A checkpoint carries what it was made from: the scene (as a dict), the SHA-256 of its
canonical JSON (:func:`energymin.output.provenance.scene_hash`), the energymin version
and the checkpoint format (:data:`CHECKPOINT_FORMAT`). It is resumed only for the same
scene and version (:func:`load_checkpoint`, :func:`checkpoint_problem`); anything
else, and a checkpoint that cannot be read, raises :class:`CheckpointError` (exit 2 on
the command line) and leaves the work folder as it was (docs/reliability.md).

Format 2 (checkpoint.npz, ``numpy.savez``)
    ``step``, ``t`` (s), ``multiplier`` (pN, the pole-height multiplier),
    ``edge_radius`` (nm; NaN for ``membrane.edge = "frame"``; absent in format 1):
    0-d arrays. ``x`` (n,) tangent angles (rad) and ``dt_grid`` (n,) segment fractions
    of the last equilibrium; ``a_material`` (m,) nm^2, the material grid; ``phi`` and
    ``ps`` (m,) when modelled; ``shape<k>_<col>`` (n+1,) for each saved shape ``k`` and
    column of :data:`~energymin.output.names.PROFILE_COLUMNS`; ``meta``: a JSON string
    with the generator state, the time-series rows, the events, the saved shapes'
    times, which fields are present, and the version, format, scene and scene hash.
"""

import json
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path

import numpy

from energymin import __version__
from energymin.output import folders
from energymin.output.formats import NPZ_ERRORS, to_jsonable
from energymin.output.names import CHECKPOINT_FILE, MARKER_FILE, PROFILE_COLUMNS
from energymin.output.provenance import scene_differences, scene_hash
from energymin.scene import scene_to_dict

__all__ = [
    "CHECKPOINT_FORMAT", "State", "CheckpointError", "work_folder", "save_checkpoint", "read_checkpoint",
    "checkpoint_problem", "load_checkpoint", "clean_work_folder", "prepare_work_folder",
]

#: Layout of checkpoint.npz: 2 adds the scene, its hash and the format (1: none of them).
CHECKPOINT_FORMAT = 2
#: What to do with a checkpoint that cannot be resumed.
_DISCARD = "rerun with --overwrite (and without --resume) to discard it and start again; nothing was changed"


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
    shapes: list = field(default_factory=list)  # dicts with "t" and PROFILE_COLUMNS
    events: dict = field(default_factory=dict)
    #: Edge radius of the last equilibrium under membrane.edge = "paper"
    #: (its clamped patch), nm; None for "frame".  The next solve starts its
    #: edge root find there, and a resumed run restarts exactly where it stopped.
    edge_radius: object = None


class CheckpointError(folders.OutputError):
    """A checkpoint that cannot be resumed (unreadable, or made from another scene or
    version); the message names the file and what differs. The work folder is kept."""


def work_folder(outdir):
    """The work folder of a kinetics run: ``OUTDIR.partial`` beside ``OUTDIR``."""
    outdir = folders._output_path(outdir)
    return outdir.with_name(outdir.name + ".partial")


def save_checkpoint(work, state, scene):
    """Write ``work/checkpoint.npz`` atomically: a temporary name unique to this write, then a rename.

    Parameters
    ----------
    work : pathlib.Path
        The work folder (exists).
    state : State
    scene : Scene
        The scene the run was made from (recorded with its hash).
    """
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
                    "scene": to_jsonable(scene_dict),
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
        for col in PROFILE_COLUMNS:
            arrays[f"shape{k}_{col}"] = shape[col]
    tmp = work / f".checkpoint.tmp-{secrets.token_hex(4)}.npz"
    try:
        numpy.savez(tmp, **arrays)
        os.replace(tmp, work / CHECKPOINT_FILE)
    finally:
        if tmp.exists():
            tmp.unlink()


def _json_default(obj):
    """numpy scalars and arrays in the checkpoint's meta as JSON values (NaN stays NaN)."""
    if isinstance(obj, (numpy.integer,)):
        return int(obj)
    if isinstance(obj, (numpy.floating,)):
        return float(obj)
    if isinstance(obj, numpy.ndarray):
        return obj.tolist()
    if isinstance(obj, (numpy.bool_,)):
        return bool(obj)
    raise TypeError(type(obj))


def read_checkpoint(work):
    """Read ``work/checkpoint.npz``: (State, meta dict).

    Raises :class:`CheckpointError` naming the file when it cannot be read
    (truncated, not a checkpoint, keys missing); the file is left as it is.
    """
    path = Path(work) / CHECKPOINT_FILE
    try:
        with numpy.load(path, allow_pickle=False) as f:
            # Anything but a JSON object fails at meta["shape_times"] (TypeError).
            meta = json.loads(str(f["meta"]))
            shapes = []
            for k, t in enumerate(meta["shape_times"]):
                shapes.append({"t": t, **{col: f[f"shape{k}_{col}"] for col in PROFILE_COLUMNS}})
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
    except (KeyError,) + NPZ_ERRORS as exc:  # a key missing; a damaged archive (formats.NPZ_ERRORS)
        raise CheckpointError(path, f"cannot be read as an energymin checkpoint ({type(exc).__name__}: "
                                    f"{exc}); the partial run is kept", _DISCARD) from None
    return state, meta


def _scene_problem(meta, scene):
    """Why a checkpoint with this ``meta`` cannot be resumed for ``scene`` (a sentence), or None."""
    if meta.get("format") != CHECKPOINT_FORMAT or "scene" not in meta:
        return (f"was written in checkpoint format {meta.get('format', 1)} (energymin "
                f"{meta.get('version', '?')}), which does not record its scene, so it cannot be "
                f"checked against this one")
    if meta.get("version") != __version__:
        return (f"was written by energymin {meta.get('version')}; this is energymin {__version__}, "
                f"and a run is resumed only by the version that started it")
    now = scene_to_dict(scene)
    diff = scene_differences(meta["scene"], now)
    if diff or meta.get("scene_hash") != scene_hash(now):
        return ("was made from a different scene: " + "; ".join(diff or ["(scene hash differs)"]))
    return None


def checkpoint_problem(work, scene):
    """Why the checkpoint in ``work`` cannot be resumed for ``scene`` (a sentence), or None.

    None also when there is no checkpoint. Resumable means: readable, of this format,
    written by this energymin version, from the same scene (every key, compared as
    :func:`energymin.output.provenance.scene_differences` does, and the hash of its
    canonical form).
    """
    if not (Path(work) / CHECKPOINT_FILE).exists():
        return None
    try:
        _, meta = read_checkpoint(work)
    except CheckpointError as err:
        return err.problem
    return _scene_problem(meta, scene)


def load_checkpoint(work, scene):
    """The state of the checkpoint in ``work``, read once, when it can be resumed for ``scene``.

    Raises
    ------
    CheckpointError
        Naming the file, what is wrong (:func:`checkpoint_problem`'s sentence) and
        what to do; the work folder is left as it is.
    """
    state, meta = read_checkpoint(work)
    problem = _scene_problem(meta, scene)
    if problem is not None:
        hint = _DISCARD
        if problem.startswith("was made from"):
            hint = "resume with the scene it was made from, or " + _DISCARD
        elif problem.startswith("was written by energymin"):
            hint = "resume it with that version, or " + _DISCARD
        raise CheckpointError(Path(work) / CHECKPOINT_FILE, problem, hint)
    return state


def clean_work_folder(work):
    """Remove checkpoint temporaries of killed writers from ``work`` (the caller holds the lock)."""
    for p in work.iterdir():
        if p.name != CHECKPOINT_FILE and p.name != MARKER_FILE and (
            p.name == "checkpoint.npz.tmp.npz" or (p.name.startswith(".checkpoint.tmp-") and p.suffix == ".npz")
        ):
            p.unlink(missing_ok=True)


def prepare_work_folder(work, scene, resume, overwrite):
    """Apply the rules for an existing work folder before anything is computed.

    Parameters
    ----------
    work : pathlib.Path
        The work folder (:func:`work_folder`); it may not exist.
    scene : Scene
    resume, overwrite : bool
        The user asked to continue (``--resume``) or to discard (``--overwrite``) an
        unfinished run.

    Returns
    -------
    State or None
        The state to resume from (the checkpoint read once, and checked against
        ``scene``), or None to start afresh.

    Raises
    ------
    energymin.output.folders.OutputError
        A folder that is not energymin's; an unfinished run without ``resume`` or
        ``overwrite``.
    CheckpointError
        ``resume`` against a checkpoint that cannot be resumed.
    """
    if not os.path.lexists(work):
        return None
    info = folders.folder_info(work)
    if info is None or info["family"] != "partial":
        raise folders.OutputError(work, "exists but is not an energymin work folder; energymin uses it for "
                                        "its checkpoints and will not touch it",
                                  "move it away or choose another -o")
    if not (work / CHECKPOINT_FILE).exists():
        return None  # killed before its first checkpoint: nothing to lose
    if resume:
        return load_checkpoint(work, scene)  # raises when it cannot be resumed
    if overwrite:
        left = folders.remove_owned(work)
        if left:
            raise folders.OutputError(work, f"holds files energymin did not write ({', '.join(left)})",
                                      "move them out; the checkpoint was discarded")
        return None
    try:
        state, _ = read_checkpoint(work)
        where = f" (checkpoint at step {state.step}, t = {state.t:g} s)"
    except CheckpointError:
        where = " (its checkpoint cannot be read)"
    raise folders.OutputError(work, f"holds an unfinished run{where}",
                              "add --resume to continue it, or --overwrite to discard it and start again")
