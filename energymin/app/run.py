"""Run a scene and write its output folder.

:func:`summarize` turns an :class:`~energymin.solvers.equilibrium.Equilibrium` into
the summary of interface.md; :func:`write_run` writes the folder atomically
(a finished folder or none): summary.json, profile.csv and the revolved
surface as shape.ply / shape.glb / shape.vtk with per-vertex H, C and phi.
"""

import numpy

from energymin import __version__
from energymin.output import io
from energymin.output import mesh
from energymin.output.plot import plot_run
from energymin.solvers.equilibrium import solve
from energymin.scene import scene_to_dict

__all__ = ["summarize", "profile_columns", "write_run", "write_and_plot", "run_scene", "N_THETA"]

#: Angular resolution of the revolved mesh written and checked.
N_THETA = 64


def profile_columns(eq):
    """The columns of profile.csv, each (n+1,), pole first."""
    p = eq.profile
    phi = eq.phi if eq.phi is not None else numpy.full(p.r.shape, numpy.nan)
    return {"s": p.s, "r": p.r, "z": p.z, "psi": p.psi_node, "H": p.H, "C": eq.C, "phi": phi}


def summarize(eq, n_theta=N_THETA):
    """The summary.json content of an equilibrium (a dict of plain values)."""
    p = eq.profile
    revolved = mesh.revolved_area_volume(p.r, p.z, n_theta)
    factors = mesh.polygon_factors(n_theta)
    neck = eq.neck_radius
    return {
        "converged": eq.converged,
        "message": eq.message,
        "nodes": eq.nodes,
        "iterations": eq.iterations,
        "evaluations": eq.evaluations,
        "hessian_products": eq.hessian_products,
        "scaled_gradient": eq.scaled_gradient,
        "wall_time_s": eq.wall_time_s,
        "energy": eq.energy,
        "pole_height": eq.pole_height,
        "z_max": eq.z_max,
        "pole_force": eq.pole_force,
        "phi_pole": None if eq.phi is None else float(eq.phi[0]),
        "area": float(p.area),
        "volume": float(p.volume),
        "edge_radius": float(p.r[-1]),
        "mesh_area": revolved.area,
        "mesh_volume": revolved.volume,
        "mesh_n_theta": n_theta,
        "mesh_area_factor_bounds": list(factors.area_bounds),
        "mesh_volume_factor": factors.volume,
        "overhang": eq.overhang,
        "crosses_itself": eq.crosses_itself,
        "edge_fraction": eq.edge_fraction,
        "neck_radius": neck,
        "linker_iterations": eq.linker_iterations,
        "pole_iterations": eq.pole_iterations,
        "edge_iterations": eq.edge_iterations,
        "stages": eq.stages,
        "scene": scene_to_dict(eq.scene),
        "version": __version__,
    }


def write_run(eq, outdir, n_theta=N_THETA, overwrite=False):
    """Write the output folder of an equilibrium atomically; return the summary.

    An existing ``outdir`` is replaced only when it is an energymin folder and
    ``overwrite`` is true (:func:`energymin.output.io.check_output_dir`); otherwise
    :class:`energymin.output.io.OutputError`.
    """
    summary = summarize(eq, n_theta)
    cols = profile_columns(eq)
    with io.atomic_output_dir(outdir, overwrite=overwrite, kind="run") as tmp:
        io.write_json(tmp / io.SUMMARY_FILE, summary)
        io.write_profile_csv(tmp / io.PROFILE_FILE, cols)
        fields = {"H": cols["H"], "C": cols["C"]}
        if eq.phi is not None:
            fields["phi"] = cols["phi"]
        mesh.write_mesh_files(tmp, eq.profile.r, eq.profile.z, fields, n_theta=n_theta, stem="shape")
    return summary


def run_scene(scene, outdir=None, progress=None, overwrite=False):
    """Solve a scene and (if ``outdir``) write its folder.

    ``outdir`` is checked before solving (:func:`energymin.output.io.check_output_dir`:
    :class:`energymin.output.io.OutputError` when it may not be used), and its lock is held
    through the solve and the write.

    Returns
    -------
    eq : Equilibrium
    summary : dict
    """
    if outdir is None:
        eq = solve(scene, progress=progress)
        return eq, summarize(eq)
    with io.claim_output_dir(outdir, overwrite=overwrite, kind="run"):
        eq = solve(scene, progress=progress)
        summary = write_run(eq, outdir, overwrite=overwrite)
    return eq, summary


def write_and_plot(eq, outdir, overwrite=False):
    """Write the output folder of an equilibrium and draw its figures."""

    summary = write_run(eq, outdir, overwrite=overwrite)
    plot_run(outdir)
    return summary
