"""The calls a script or a notebook makes where the command line's own functions ask for more.

* :func:`simulate` runs the kinetics of a scene without a work folder to
  look after: with none given, the checkpoints go to a temporary folder that
  is removed when the run returns (the time loop itself,
  :func:`energymin.app.simulate.simulate`, is unchanged).
* :func:`sweep` runs a sweep given as a sweep file or as a
  :class:`~energymin.app.sweep.Sweep` (:func:`energymin.app.sweep.load_sweep`
  reads the one, :func:`energymin.app.sweep.run_sweep` runs the other).

Both are ``energymin.simulate`` and ``energymin.sweep`` on the public face
(docs/api.md).
"""

import tempfile

from energymin.app import simulate as time_loop
from energymin.app import sweep as sweeps

__all__ = ["simulate", "sweep"]


def simulate(scene, workdir=None, resume=False, progress=True, on_step=None):
    """Run the kinetics of a scene with a ``[time]`` table; return the run.

    Parameters
    ----------
    scene : Scene
        A scene with a ``[time]`` table (:func:`energymin.scene.load_scene`).
    workdir : path, optional
        Folder for the checkpoints (created if missing; the caller removes it).
        None: a temporary folder, removed when the run returns, so nothing is
        left on disk and the run cannot be resumed.
    resume : bool
        Continue from the checkpoint in ``workdir`` (same scene and version
        only, else :class:`energymin.app.simulate.CheckpointError`); needs
        ``workdir``.
    progress : bool
        Progress on stderr: a tqdm bar on a terminal or in a notebook, a line every 5% elsewhere.
    on_step : callable, optional
        Called as ``on_step(state, row)`` after every step.

    Returns
    -------
    Run
        The time series (``run.state.rows``; ``run.to_frame()``), the saved
        shapes and the last equilibrium (``run.final``).

    Raises
    ------
    ValueError
        The scene has no ``[time]`` table, or ``resume`` without ``workdir``.
    """
    if scene.time is None:
        raise ValueError(f"simulate: scene {scene.name!r} has no [time] table, so it has no kinetics; "
                         "energymin.solve(scene) finds its equilibrium")
    if workdir is not None:
        return time_loop.simulate(scene, workdir, resume=resume, progress=progress, on_step=on_step)
    if resume:
        raise ValueError("simulate: resume=True needs workdir, the folder that holds the checkpoint")
    with tempfile.TemporaryDirectory(prefix="energymin-kinetics-") as work:
        return time_loop.simulate(scene, work, progress=progress, on_step=on_step)


def sweep(source, outdir, workers=None, scheduler=None, progress=True, overwrite=False, say=None):
    """Run a parameter sweep: each point not done yet becomes a run folder in ``outdir``.

    Parameters
    ----------
    source : path or Sweep
        A sweep file (TOML, docs/sweeps.md) or a sweep already read
        (:func:`energymin.app.sweep.load_sweep`).
    outdir : path
        The sweep folder: one run folder per point and sweep.csv.  An
        existing sweep folder is continued (its finished points are kept), or
        started again with ``overwrite``.
    workers : int, optional
        Local worker processes (default: one per core); ignored with ``scheduler``.
    scheduler : str, optional
        Address of a dask.distributed scheduler (``tcp://host:port``; the
        dask extra), whose workers must see ``outdir``.
    progress : bool
        Progress on stderr: a tqdm bar on a terminal or in a notebook, a line every 5% elsewhere.
    overwrite : bool
        Discard an existing sweep folder (only what energymin wrote in it).
    say : callable, optional
        Called with one-line messages (points to run, workers).

    Returns
    -------
    list of dict
        The rows of sweep.csv, one per point: the swept keys, then "status",
        "reason", "converged", "overhang", "first_overhang_t" (s),
        "neck_radius", "z_max" (nm), "phi_pole", "stop_reason",
        "wall_time_s" (s), "folder" (``pandas.DataFrame(rows)`` is the table).

    Raises
    ------
    SweepError
        A sweep file that cannot be used (naming the file, the point and the key).
    OutputError
        ``outdir`` may not be used (:func:`energymin.output.folders.check_output_dir`).
    """
    if not isinstance(source, sweeps.Sweep):
        source = sweeps.load_sweep(source)
    return sweeps.run_sweep(source, outdir, workers=workers, scheduler=scheduler, progress=progress, say=say,
                            overwrite=overwrite)
