"""One run of ``energymin bvp``: the energymin guess, the BVP solve, the output folder.

:func:`run_bvp` solves the scene with energymin (with the BVP's edge
condition), hands the shape to :func:`energymin.verify.bvp.solve_scene`,
refuses a solution that crosses the axis (:class:`BvpFailed`, nothing
written) and writes the output folder atomically (:func:`write_bvp_run`),
with the summary.json keys of ``energymin run`` plus the BVP's own
(:func:`summarize`).
"""

import time

import numpy

from energymin import __version__
from energymin.output import folders, formats
from energymin.output.names import PROFILE_FILE, SUMMARY_FILE
from energymin.output import mesh, mesh_files
from energymin.scene import scene_to_dict
from energymin.solvers.equilibrium import solve
from energymin.verify.bvp import check_static, edge_condition, solve_scene, with_edge

__all__ = ["BvpFailed", "run_bvp", "summarize", "write_bvp_run"]


class BvpFailed(RuntimeError):
    """solve_bvp ended on a profile that cannot be written (exit code 1, nothing written)."""


def summarize(res, n_theta=64):
    """summary.json content of a BVP solution (the keys of `energymin run`, plus the BVP's own).

    Parameters
    ----------
    res : BvpResult
    n_theta : int
        Angular resolution of the revolved mesh whose area and volume are reported.
    """
    revolved = mesh.revolved_area_volume(res.r, res.z, n_theta)
    e = {k: v for k, v in res.energy.items() if not k.startswith("_")}
    eq = res.guess
    return {
        "method": "bvp",
        "converged": res.converged,
        "message": res.message,
        "nodes": int(res.r.size),
        "iterations": res.iterations,
        "wall_time_s": res.wall_time_s,
        "guess_wall_time_s": res.guess_wall_time_s,
        "guess_nodes": None if eq is None else eq.nodes,
        "energy": e,
        "pole_height": res.pole_height,
        "z_max": res.z_max,
        "pole_force": res.pole_force,
        "phi_pole": None if res.phi is None else float(res.phi[0]),
        "area": res.energy["_area"],
        "volume": res.energy["_volume"],
        "edge_radius": float(res.r[-1]),
        "mesh_area": revolved.area,
        "mesh_volume": revolved.volume,
        "mesh_n_theta": n_theta,
        "overhang": res.overhang,
        "neck_radius": res.neck_radius,
        "bvp_residual": res.residual,
        "bvp_mesh_nodes": res.mesh_nodes,
        "bvp_tol": None,
        "bvp_hamiltonian_max": res.hamiltonian,
        "bvp_edge_condition": res.model.edge,
        "bvp_edge_tension": res.edge_tension,
        "bvp_pole_offset_nm": res.model.eps * res.model.ell,
        "bvp_length_unit_nm": res.model.ell,
        "scene": scene_to_dict(res.scene),
        "version": __version__,
    }


def write_bvp_run(res, outdir, tol=None, n_theta=64, overwrite=False):
    """Write the output folder of a BVP solution atomically; return the summary.

    Same layout as `energymin run`: summary.json, profile.csv (s, r, z,
    psi, H, C, phi; one row per mesh node plus the pole), shape meshes.
    """
    summary = summarize(res, n_theta)
    summary["bvp_tol"] = tol
    phi = res.phi if res.phi is not None else numpy.full(res.r.shape, numpy.nan)
    cols = {"s": res.s, "r": res.r, "z": res.z, "psi": res.psi, "H": res.H, "C": res.C, "phi": phi}
    with folders.atomic_output_dir(outdir, overwrite=overwrite, kind="bvp") as tmp:
        formats.write_json(tmp / SUMMARY_FILE, summary)
        formats.write_profile_csv(tmp / PROFILE_FILE, cols)
        fields = {"H": res.H, "C": res.C}
        if res.phi is not None:
            fields["phi"] = res.phi
        mesh_files.write_mesh_files(tmp, res.r, res.z, fields, n_theta=n_theta, stem="shape")
    return summary


def run_bvp(scene, outdir=None, tol=1e-6, max_nodes=100000, edge=None, progress=None,
            overwrite=False):
    """Energymin guess, BVP solve and (if ``outdir``) the output folder.

    The energymin guess is solved with the BVP's edge condition ``edge``
    (None: the scene's ``membrane.edge``), so that with linkers both use
    the steady state of the same problem.

    Returns
    -------
    res : BvpResult
    summary : dict
    """
    check_static(scene)
    edge = edge_condition(scene.membrane.edge if edge is None else edge)
    scene = with_edge(scene, edge)
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    eq = solve(scene, progress=progress)
    guess_time = time.perf_counter() - t0
    say(f"guess: energymin {eq.nodes} nodes, {'converged' if eq.converged else 'NOT converged'}, {guess_time:.2f} s"
        + ("" if eq.converged else f" ({eq.message}); solve_bvp starts from it anyway"))
    res = solve_scene(scene, tol=tol, max_nodes=max_nodes, eq=eq, edge=edge)
    res.guess_wall_time_s = guess_time
    r = numpy.asarray(res.r, dtype=float)
    if not numpy.all(numpy.isfinite(r)) or numpy.any(r < -mesh.AXIS_RTOL * numpy.max(numpy.abs(r))):
        raise BvpFailed(f"solve_bvp ended on a profile that crosses the axis (min r = {numpy.nanmin(r):.3g} nm), "
                        f"not a surface: {'converged' if res.converged else 'not converged'} ({res.message}); "
                        "nothing written")
    if outdir is not None:
        summary = write_bvp_run(res, outdir, tol=tol, overwrite=overwrite)
    else:
        summary = summarize(res)
        summary["bvp_tol"] = tol
    return res, summary
