"""Run a static scene: solve it and write its output folder.

:func:`run_scene` checks the output folder before solving and holds its lock through
the solve and the write (:func:`energymin.output.folders.claim_output_dir`); the folder
itself (summary.json, profile.csv, the revolved meshes) is written by
:func:`energymin.output.run_writer.write_run`.
"""

from energymin.output import folders
from energymin.output.run_writer import summarize, write_run
from energymin.solvers.equilibrium import solve

__all__ = ["write_and_plot", "run_scene"]


def run_scene(scene, outdir=None, progress=None, overwrite=False):
    """Solve a scene and (if ``outdir``) write its folder.

    ``outdir`` is checked before solving (:func:`energymin.output.folders.check_output_dir`:
    :class:`energymin.output.folders.OutputError` when it may not be used), and its lock is
    held through the solve and the write.

    Returns
    -------
    eq : Equilibrium
    summary : dict
    """
    if outdir is None:
        eq = solve(scene, progress=progress)
        return eq, summarize(eq)
    with folders.claim_output_dir(outdir, overwrite=overwrite, kind="run"):
        eq = solve(scene, progress=progress)
        summary = write_run(eq, outdir, overwrite=overwrite)
    return eq, summary


def write_and_plot(eq, outdir, overwrite=False):
    """Write the output folder of an equilibrium and draw its figures."""
    from energymin.output.plot import plot_run  # lazy: a run that draws nothing does not load matplotlib (start-up time)

    summary = write_run(eq, outdir, overwrite=overwrite)
    plot_run(outdir)
    return summary
