"""Compare two axisymmetric profiles: ``energymin compare A B``.

A and B are energymin output folders (``energymin run`` or ``energymin bvp``:
``summary.json`` and ``profile.csv``) or profile files written by other codes
(CSV or whitespace-separated text, with or without a header).  The
comparison reports

* the pole height of each and their difference (absolute and relative),
* the maximum normal distance between the two profiles (the symmetric
  distance between the polylines) and the same relative to z_max,
* the neck radius of each (None without an overhang) and the difference,
* the energy of each profile evaluated by energymin's discrete energy for
  one scene, term by term, and the patch area of each.

See docs/compare.md for the formats, the rules on columns, order and units,
and exactly how the energy of a foreign profile is evaluated.

The pieces, one module each: :mod:`energymin.verify.profile_files` (reading,
:func:`~energymin.verify.profile_files.read_profile`),
:mod:`energymin.verify.distance`
(:func:`~energymin.verify.distance.max_normal_distance`),
:mod:`energymin.verify.profile_energy`
(:func:`~energymin.verify.profile_energy.discrete_energy`) and
:mod:`energymin.verify.conventions` (sign and unit warnings).  Here:
:func:`compare_runs`, :func:`exceeded`, :func:`format_table`,
:func:`plot_compare` and :func:`cli`, the body of the command.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy

from energymin.output.formats import write_json
from energymin.output import style
from energymin.output.plot import zoom_radius, zoom_window
from energymin.physics.profile import angles_from_points
from energymin.scene import SceneError, load_scene, scene_from_dict
from energymin.solvers.equilibrium import neck_radius
from energymin.verify.conventions import bulge_height, convention_warnings, unit_warnings
from energymin.verify.distance import max_normal_distance
from energymin.verify.profile_energy import as_scene, energy_and_profile, evaluation_nodes
from energymin.verify.profile_files import CompareInputError, ProfileData, parse_columns, read_profile

__all__ = ["compare_runs", "exceeded", "format_table", "plot_compare", "compare_figure", "cli"]


def _rel(a, b):
    """(b - a) / max(|a|, |b|); 0 when both are 0; None when either is None."""
    if a is None or b is None:
        return None
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else (b - a) / scale


def _segment_angles(p):
    _, rr, zz, _ = evaluation_nodes(p.r, p.z)
    psi, _ = angles_from_points(rr, zz)
    return rr, psi


def compare_runs(a, b, scene=None, length_unit_a=1.0, length_unit_b=1.0, columns=None):
    """Compare two profiles: heights, distance, neck radius, energy.

    Parameters
    ----------
    a, b : path or ProfileData
        Run folders or profile files (see :func:`read_profile`), or profiles
        already read.
    scene : Scene, scene dict, path to a scene file, or None
        The scene whose discrete energy both profiles are evaluated with.
        None: the scene of A's run folder, else B's; with neither, the
        energies are None and a note says so.
    length_unit_a, length_unit_b : float
        nm per length unit of each input (ignored for ProfileData inputs).
    columns : str or sequence, optional
        Column names of header-less (or mislabelled) files, for both inputs.

    Returns
    -------
    dict
        ``a``, ``b`` (sources); ``pole_height_a``, ``pole_height_b`` (z at the
        pole, nm), ``pole_height_diff`` (b - a, nm), ``pole_height_rel_diff``
        ((b - a) / max(|a|, |b|)); ``z_max_a``, ``z_max_b`` (nm);
        ``max_normal_distance`` (nm) and ``max_normal_distance_rel`` (over
        max(|z_max_a|, |z_max_b|)); ``neck_radius_a``, ``neck_radius_b``
        (nm or None without an overhang), ``neck_radius_diff`` (b - a or
        None); ``energy_a``, ``energy_b`` (dicts of pN nm per term and
        "total", or None), ``energy_diff`` (dict b - a per term),
        ``energy_rel_diff`` ((E_b - E_a) total over the larger of the two sums
        of |term|, or None); ``area_a``, ``area_b`` (nm^2, the polylines'
        revolved areas), ``scene_area`` and ``area_rel_mismatch_a`` /
        ``_b`` ((area - scene area) / scene area) when there is a scene;
        ``nodes_a``, ``nodes_b``; ``scene`` (its name or None) and
        ``notes`` (list of str).
    """
    pa = a if isinstance(a, ProfileData) else read_profile(a, length_unit_a, columns)
    pb = b if isinstance(b, ProfileData) else read_profile(b, length_unit_b, columns)
    notes = [f"A: {n}" for n in pa.notes] + [f"B: {n}" for n in pb.notes]
    sc = as_scene(scene)
    scene_from = "--scene" if sc is not None else None
    if sc is None:

        for label, p in (("A", pa), ("B", pb)):
            if p.scene:
                sc = scene_from_dict(p.scene, source=f"{p.source}/summary.json[scene]")
                scene_from = f"the scene of {label} ({p.source})"
                break
    out: dict[str, Any] = {"a": pa.source, "b": pb.source, "scene": None if sc is None else sc.name}
    out["pole_height_a"] = float(pa.z[0])
    out["pole_height_b"] = float(pb.z[0])
    out["pole_height_diff"] = out["pole_height_b"] - out["pole_height_a"]
    out["pole_height_rel_diff"] = _rel(out["pole_height_a"], out["pole_height_b"])
    out["z_max_a"] = float(numpy.max(pa.z))
    out["z_max_b"] = float(numpy.max(pb.z))
    d = max_normal_distance(pa.r, pa.z, pb.r, pb.z)
    scale = max(abs(out["z_max_a"]), abs(out["z_max_b"]))
    out["max_normal_distance"] = d
    out["max_normal_distance_rel"] = d / scale if scale > 0 else None
    necks = []
    for p in (pa, pb):
        rr, psi = _segment_angles(p)
        necks.append(neck_radius(rr, psi))
    out["neck_radius_a"], out["neck_radius_b"] = necks
    out["neck_radius_diff"] = None if None in necks else necks[1] - necks[0]

    energies, areas = [], []
    for label, p in (("A", pa), ("B", pb)):
        parts, prof, enotes = energy_and_profile(sc, p.r, p.z, p.phi, p.C)
        areas.append(float(prof.area))
        energies.append(parts if sc is not None else None)
        notes.extend(f"{label}: {n}" for n in enotes)
    out["energy_a"], out["energy_b"] = energies
    if sc is not None:
        ea, eb = energies
        out["energy_diff"] = {k: eb[k] - ea[k] for k in ea if k in eb}
        mag = max(sum(abs(v) for k, v in e.items() if k != "total") for e in energies)
        out["energy_rel_diff"] = 0.0 if mag == 0 else (eb["total"] - ea["total"]) / mag
        notes.insert(0, f"energies: energymin's discrete energy for scene {sc.name!r} ({scene_from})")
    else:
        out["energy_diff"] = None
        out["energy_rel_diff"] = None
        notes.insert(0, "energies omitted: no scene (give --scene, or compare a run folder)")
    out["area_a"], out["area_b"] = areas
    if sc is not None:
        A0 = float(sc.membrane.area)
        out["scene_area"] = A0
        out["area_rel_mismatch_a"] = (areas[0] - A0) / A0
        out["area_rel_mismatch_b"] = (areas[1] - A0) / A0
    else:
        out["scene_area"] = out["area_rel_mismatch_a"] = out["area_rel_mismatch_b"] = None
    out["nodes_a"], out["nodes_b"] = pa.n, pb.n
    out["notes"] = notes
    warnings = list(pa.warnings) + list(pb.warnings)
    warnings += convention_warnings(pa, sc, "A", pb) + convention_warnings(pb, sc, "B", pa)
    warnings += unit_warnings(pa, pb, areas[0], areas[1], sc)
    za, zb = bulge_height(pa), bulge_height(pb)
    if (not any("--flip-z" in w for w in warnings) and za * zb < 0
            and min(abs(za), abs(zb)) > 1e-3 * max(abs(za), abs(zb))):
        warnings.append(f"A and B bulge to opposite sides of their edges ({za:+.4g} and {zb:+.4g} nm): one of them "
                        "has z pointing into the cell; declare --flip-z for that file")
    out["warnings"] = warnings
    return out


def exceeded(result, tolerance):
    """The checks of ``result`` beyond a relative ``tolerance``: list of str.

    Checked: |pole_height_rel_diff|, max_normal_distance_rel and
    |energy_rel_diff| (the last when there are energies).
    """
    bad = []
    for key in ("pole_height_rel_diff", "max_normal_distance_rel", "energy_rel_diff"):
        v = result.get(key)
        if v is not None and abs(v) > tolerance:
            bad.append(f"{key} = {abs(v):.3g} > {tolerance:g}")
    return bad


# --------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------
def _f(v, fmt=".6g"):
    if v is None:
        return "-"
    return format(v, fmt)


def format_table(result):
    """A readable text table of :func:`compare_runs`' result."""
    rows = [
        ("", "A", "B", "B - A", "relative"),
        ("nodes", str(result["nodes_a"]), str(result["nodes_b"]), "", ""),
        ("pole height (nm)", _f(result["pole_height_a"]), _f(result["pole_height_b"]),
         _f(result["pole_height_diff"], ".4g"), _f(result["pole_height_rel_diff"], ".3e")),
        ("z_max (nm)", _f(result["z_max_a"]), _f(result["z_max_b"]),
         _f(result["z_max_b"] - result["z_max_a"], ".4g"), ""),
        ("neck radius (nm)", _f(result["neck_radius_a"]), _f(result["neck_radius_b"]),
         _f(result["neck_radius_diff"], ".4g"), ""),
        ("area (nm^2)", _f(result["area_a"]), _f(result["area_b"]),
         _f(result["area_b"] - result["area_a"], ".4g"), ""),
    ]
    ea, eb = result["energy_a"], result["energy_b"]
    if ea is not None and eb is not None:
        for k in ea:
            rel = _f(result["energy_rel_diff"], ".3e") if k == "total" else ""
            rows.append((f"energy {k} (pN nm)", _f(ea[k]), _f(eb.get(k)), _f(result["energy_diff"].get(k), ".4g"), rel))
    widths = [max(len(r[j]) for r in rows) for j in range(5)]
    lines = [f"A: {result['a']}", f"B: {result['b']}"]
    for i, r in enumerate(rows):
        lines.append("  ".join(c.ljust(widths[0]) if j == 0 else c.rjust(widths[j]) for j, c in enumerate(r)).rstrip())
        if i == 0:
            lines.append("-" * len(lines[-1]))
    lines.append(
        f"max normal distance: {_f(result['max_normal_distance'], '.4g')} nm"
        f" ({_f(result['max_normal_distance_rel'], '.3e')} of z_max)"
    )
    if result.get("scene_area") is not None:
        lines.append(
            f"scene area {result['scene_area']:.6g} nm^2; area mismatch A {result['area_rel_mismatch_a']:+.3e}, "
            f"B {result['area_rel_mismatch_b']:+.3e}"
        )
    lines.extend(f"note: {n}" for n in result["notes"])
    lines.extend(f"warning: {w}" for w in result.get("warnings", []))
    return "\n".join(lines)


def plot_compare(a, b, path, labels=None, dpi=style.DPI, result=None):
    """Overlay two profiles (r, z; equal aspect) and write a PNG.

    The whole profiles in one panel; when the feature is small on the patch
    (:func:`energymin.output.plot.zoom_radius` of either), a second panel
    zooms onto it, r from 0 to the larger of the two zoom radii, at equal
    aspect, never stretched (:func:`energymin.output.plot.zoom_window`).
    Symbols, units, the cortex line and the marks come from
    :mod:`energymin.output.style`.

    Parameters
    ----------
    a, b : ProfileData
    path : str or os.PathLike
        The PNG to write.
    labels : (str, str), optional
        Legend entries (default: the sources).
    dpi : int
    result : dict, optional
        :func:`compare_runs`' result: the title then gives the pole heights'
        relative difference and the maximum normal distance.

    Returns
    -------
    Path
    """
    fig = compare_figure(a, b, labels=labels, result=result)
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def compare_figure(a, b, labels=None, result=None):
    """The figure :func:`plot_compare` writes (a matplotlib Figure, Agg canvas)."""
    labels = labels or (a.source, b.source)
    profiles = [{"s": p.s, "r": p.r, "z": p.z} for p in (a, b)]
    zooms = [zoom_radius(p) for p in profiles]
    zoom = max((z for z in zooms if z is not None), default=None)
    ncols = 2 if zoom is not None else 1
    fig = style.new_figure(style.PANEL_WIDTH * ncols + 0.6, style.PANEL_HEIGHT + 0.4)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    for k, ax in enumerate(axes):
        ax.plot(a.r, a.z, color="C0", lw=2.0, label=labels[0])
        ax.plot(b.r, b.z, color="C3", lw=1.0, ls="--", label=labels[1])
        ax.axhline(0.0, **style.CORTEX)
        ax.set_xlabel(style.label("r"))
        ax.set_ylabel(style.label("z"))
        if k == 0:
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title("whole profiles", fontsize=style.TITLE_SIZE)
            ax.legend(fontsize=style.NOTE_SIZE, loc="best")
        else:
            wins = [zoom_window(p, zoom) for p in profiles]
            zlo = min(w[1][0] for w in wins)
            zhi = max(w[1][1] for w in wins)
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlim(0.0, zoom)
            ax.set_ylim(zlo, zhi)
            ax.set_title(f"zoom: {style.symbol('r')} < {zoom:.0f} nm (equal aspect)", fontsize=style.TITLE_SIZE)
    if result is not None:
        d, rel = result.get("max_normal_distance"), result.get("pole_height_rel_diff")
        parts = []
        if rel is not None:
            parts.append(f"{style.symbol('pole_height')}: B - A = {rel:+.3g} relative")
        if d is not None:
            parts.append(f"max normal distance {d:.3g} nm")
        if parts:
            fig.suptitle("; ".join(parts), fontsize=style.TITLE_SIZE)
    return fig


# --------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------
def cli(args, out=None, err=None):
    """Run ``energymin compare`` from parsed arguments; return the exit code.

    0: compared (and within ``--tolerance`` when given); 1: a tolerance was
    exceeded (stderr says which); 2: bad input (stderr names the file or
    option and what was wrong; nothing is written).  The output files
    (``--plot``, ``--json``) have been checked by the command line
    (:func:`energymin.app.cli.check_output_file`) before this is called.
    """
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        if args.length_unit is not None and (args.length_unit_a is not None or args.length_unit_b is not None):
            raise CompareInputError("--length-unit and --length-unit-a/-b: give one or the other")
        ua = args.length_unit if args.length_unit is not None else args.length_unit_a
        ub = args.length_unit if args.length_unit is not None else args.length_unit_b
        ua = 1.0 if ua is None else ua
        ub = 1.0 if ub is None else ub
        for name, v in (("A", ua), ("B", ub)):
            if not (math.isfinite(v) and v > 0):
                raise CompareInputError(f"length unit of {name} must be a finite number > 0 (got {v:g})")
        if args.tolerance is not None and not (math.isfinite(args.tolerance) and args.tolerance >= 0):
            raise CompareInputError(f"--tolerance must be a finite number >= 0 (got {args.tolerance:g})")
        parse_columns(args.columns)
        scene = load_scene(args.scene) if args.scene else None
        declared = dict(flip_z=bool(getattr(args, "flip_z", False)), psi_sign=getattr(args, "psi_sign", None) or 1,
                        H_sign=getattr(args, "H_sign", None) or 1, order=getattr(args, "order", None) or "auto")
        pa = read_profile(args.a, ua, args.columns, **declared)
        pb = read_profile(args.b, ub, args.columns, **declared)
        result = compare_runs(pa, pb, scene=scene)
    except (CompareInputError, SceneError) as exc:
        print(f"energymin: compare: {exc}", file=err)
        return 2
    bad = exceeded(result, args.tolerance) if args.tolerance is not None else []
    print(format_table(result), file=out)
    for w in result["warnings"]:
        print(f"energymin: compare: warning: {w}", file=err)
    if args.tolerance is not None:
        result["tolerance"] = args.tolerance
        result["exceeded"] = bad
        if not bad:
            print(f"within tolerance {args.tolerance:g}", file=out)
    if args.json:
        write_json(args.json, result)
    if args.plot:
        plot_compare(pa, pb, args.plot, result=result)
    if bad:
        print(f"energymin: compare: tolerance {args.tolerance:g} exceeded: {'; '.join(bad)}", file=err)
        return 1
    return 0
