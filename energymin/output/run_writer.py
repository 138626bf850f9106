"""Writing a run folder: what ``energymin run`` writes.

A static run's folder (interface.md) holds summary.json (:func:`summarize`),
profile.csv (:func:`profile_columns`) and the revolved surface as shape.ply /
shape.glb / shape.vtk with per-vertex H, C and phi (:func:`write_run`); a kinetics run
adds timeseries.csv (:data:`~energymin.output.names.TIMESERIES_COLUMNS`), its saved
shapes in result.npz and the first overhang as first_overhang.ply
(:func:`write_kinetics_run`). Every folder is written atomically
(:func:`energymin.output.folders.atomic_output_dir`): a finished folder or none.
:func:`energymin.output.runs.read_run` reads one back.
"""

from __future__ import annotations

import numpy

from energymin import __version__
from energymin.output import folders, mesh_files
from energymin.output.formats import write_json, write_profile_csv, write_timeseries_csv
from energymin.output.mesh import polygon_factors, revolved_area_volume
from energymin.output.names import (
    PROFILE_COLUMNS, PROFILE_FILE, RESULT_FILE, RESULT_FORMAT, SUMMARY_FILE, TIMESERIES_COLUMNS, TIMESERIES_FILE,
)
from energymin.output.series import write_series
from energymin.scene import scene_to_dict

__all__ = ["N_THETA", "profile_columns", "summarize", "write_run", "write_kinetics_run"]

#: Angular resolution of the revolved mesh written and checked.
N_THETA = 64


def profile_columns(eq):
    """The columns of profile.csv of an equilibrium, in :data:`PROFILE_COLUMNS` order.

    Parameters
    ----------
    eq : energymin.solvers.equilibrium.Equilibrium

    Returns
    -------
    dict of str -> (n+1,) float
        s, r, z (nm), psi (rad), H, C (1/nm) and phi (NaN without linkers), pole first.
    """
    p = eq.profile
    phi = eq.phi if eq.phi is not None else numpy.full(p.r.shape, numpy.nan)
    values = {"s": p.s, "r": p.r, "z": p.z, "psi": p.psi_node, "H": p.H, "C": eq.C, "phi": phi}
    return {name: values[name] for name in PROFILE_COLUMNS}


def summarize(eq, n_theta=N_THETA):
    """The summary.json content of an equilibrium (a dict of plain values).

    Parameters
    ----------
    eq : energymin.solvers.equilibrium.Equilibrium
    n_theta : int
        Vertices per ring of the revolved mesh whose area and volume are reported.
    """
    p = eq.profile
    revolved = revolved_area_volume(p.r, p.z, n_theta)
    factors = polygon_factors(n_theta)
    neck = eq.neck_radius
    return {
        "converged": eq.converged,
        "message": eq.message,
        "nodes": eq.nodes,
        "iterations": eq.iterations,
        "evaluations": eq.evaluations,
        "hessian_products": eq.hessian_products,
        "hessians": eq.hessians,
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
    ``overwrite`` is true (:func:`energymin.output.folders.check_output_dir`); otherwise
    :class:`energymin.output.folders.OutputError`.
    """
    summary = summarize(eq, n_theta)
    cols = profile_columns(eq)
    with folders.atomic_output_dir(outdir, overwrite=overwrite, kind="run") as tmp:
        write_json(tmp / SUMMARY_FILE, summary)
        write_profile_csv(tmp / PROFILE_FILE, cols)
        fields = {"H": cols["H"], "C": cols["C"]}
        if eq.phi is not None:
            fields["phi"] = cols["phi"]
        mesh_files.write_mesh_files(tmp, eq.profile.r, eq.profile.z, fields, n_theta=n_theta, stem="shape")
    return summary


def result_arrays(shapes):
    """The arrays of result.npz for a kinetics run's saved shapes.

    Parameters
    ----------
    shapes : list of dict
        Each with "t" (s) and the :data:`PROFILE_COLUMNS` as (n_k,) arrays, pole first.

    Returns
    -------
    dict of str -> ndarray
        ``format`` (:data:`RESULT_FORMAT`), ``t`` (m,) s, ``nodes`` (m,) int (n_k, the
        nodes of shape k), and per column an (m, max n_k) float array whose row k
        holds shape k in its first n_k entries and NaN after them
        (:func:`energymin.output.runs.read_shapes` reads them back). Also, for
        readers of format 1, the flat keys ``<column>_<k>`` and ``count``
        (deprecated: they will be dropped in a later release).
    """
    m = len(shapes)
    nodes = numpy.array([len(s["r"]) for s in shapes], dtype=int)
    width = int(nodes.max()) if m else 0
    out = {"format": numpy.array(RESULT_FORMAT), "t": numpy.array([s["t"] for s in shapes], dtype=float),
           "nodes": nodes, "count": numpy.array(m)}
    for col in PROFILE_COLUMNS:
        table = numpy.full((m, width), numpy.nan)
        for k, s in enumerate(shapes):
            table[k, : nodes[k]] = numpy.asarray(s[col], dtype=float)
        out[col] = table
    for k, s in enumerate(shapes):
        for col in PROFILE_COLUMNS:
            out[f"{col}_{k}"] = numpy.asarray(s[col], dtype=float)
    return out


def write_kinetics_run(run, outdir, n_theta=N_THETA, overwrite=False):
    """Write the output folder of a kinetics run atomically; return the summary.

    An existing ``outdir`` is replaced only when it is an energymin folder and
    ``overwrite`` is true (:func:`energymin.output.folders.check_output_dir`).

    Parameters
    ----------
    run : energymin.app.simulate.Run
        Its ``final`` equilibrium, ``state`` (rows of the time series, saved shapes
        with "t" and :data:`PROFILE_COLUMNS`, events), ``scene``, ``stop_reason``,
        ``ok`` and ``wall_time_s``.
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
    with folders.atomic_output_dir(outdir, overwrite=overwrite, kind="kinetics") as tmp:
        write_json(tmp / SUMMARY_FILE, summary)
        write_profile_csv(tmp / PROFILE_FILE, profile_columns(eq))
        terms = [k for k in rows[0] if k.startswith("energy_")]
        write_timeseries_csv(tmp / TIMESERIES_FILE, rows, list(TIMESERIES_COLUMNS) + terms)
        numpy.savez(tmp / RESULT_FILE, **result_arrays(st.shapes))
        write_series(tmp, st.shapes, n_theta=n_theta)
        fields = {"H": eq.profile.H, "C": eq.C}
        if eq.phi is not None:
            fields["phi"] = eq.phi
        mesh_files.write_mesh_files(tmp, eq.profile.r, eq.profile.z, fields, n_theta=n_theta, stem="shape")
        t_oh = st.events.get("first_overhang_t")
        if t_oh is not None:
            s = next(s for s in st.shapes if s["t"] == t_oh)
            f = {"H": s["H"], "C": s["C"]}
            if eq.phi is not None:
                f["phi"] = s["phi"]
            mesh_files.write_mesh_files(tmp, s["r"], s["z"], f, n_theta=n_theta, stem="first_overhang",
                                        formats=("ply",))
    return summary
