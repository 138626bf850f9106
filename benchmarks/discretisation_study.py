"""Discretisation study of energymin: accuracy, node distribution, coat edge, conditioning.

    nice -n 19 python benchmarks/discretisation_study.py            # the full study
    python benchmarks/discretisation_study.py --quick               # small sizes, a smoke run
    python benchmarks/discretisation_study.py --sections 1,2 --no-figures

Prints markdown tables on stdout and progress on stderr, and writes the figures
to ``docs/figures/`` (``--figures DIR`` to change).  docs/discretisation.md
quotes its output.  Only iteration counts and errors are reported, never
timings.

Sections (``--sections``):

1. sampled geometry: closed sphere (uniform and graded spacing), catenoid
   (H = 0), cylinder (exact);
2. the pole: H at the pole of sampled spheres; the pole height of a
   point-force equilibrium against the node count;
3. node distribution: a tether under pole-height control and a coat bud,
   solved on uniform and adaptive distributions;
4. the coat edge: the package's cell-averaged spontaneous curvature
   against point sampling C at the nodes and against integrating (H - C)^2
   exactly over each cell (the form the package used before cc8fb32);
5. conditioning: the exact Hessian at the solution, raw, with the diagonal
   and with the Gauss-Newton preconditioner (:mod:`energymin.solvers.precondition`),
   L-BFGS iterations with each, and the iterations of the package's
   minimiser with either preconditioner on four scenes;
6. the unknowns: segment angles against node coordinates (r_i, z_i).
7. solver tolerance against discretisation error.

Every function returns plain rows (lists of dicts) so that the smoke test
(tests/test_study_smoke.py) can run it at tiny sizes.
"""

import argparse
import sys
import time
from pathlib import Path

import autograd
import autograd.numpy as anp
import numpy
from scipy.optimize import minimize as scipy_minimize

from energymin.output import style
from energymin.physics import closed_forms
from energymin.solvers import grid
from energymin.solvers import guess
from energymin.solvers.equilibrium import solve
from energymin.physics.fields import CoatStep
from energymin.solvers.minimizer import minimize
from energymin.solvers.problem import Problem
from energymin.solvers.stopping import scaled_gradient
from energymin.physics.profile import angles_from_points, build_profile
from energymin.scene import scene_from_dict
from energymin.physics.terms import bending, tension

try:  # the Gauss-Newton preconditioner (energymin >= e1bde48)
    from energymin.solvers.precondition import Preconditioner, gauss_newton
    from energymin.physics.terms import Term
except ImportError:  # pragma: no cover - older package
    Preconditioner = gauss_newton = Term = None

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"

#: Solver tolerance of the sweeps and of the reference runs.  The default
#: (1e-6) leaves a solver error comparable to the discretisation error at
#: >= 800 nodes (section 7), so the study asks for more.
GTOL = 1e-8
GTOL_REF = 1e-9
#: The tether's scaled gradient stalls near 2e-8 on coarse grids (rounding),
#: so its sweeps ask for 1e-7 and its reference for 1e-8.
TETHER_GTOL = 1e-7
TETHER_GTOL_REF = 1e-8

R_SPHERE = 100.0  # nm
KAPPA = 370.26  # pN nm

# --------------------------------------------------------------------------- helpers


def progress(msg):
    print(f"[study {time.process_time():7.1f}s cpu] {msg}", file=sys.stderr, flush=True)


def fit_order(ns, errors):
    """Least-squares slope of -log(error) against log(n)."""
    ns = numpy.asarray(ns, float)
    errors = numpy.abs(numpy.asarray(errors, float))
    ok = errors > 0
    if ok.sum() < 2:
        return float("nan")
    return float(-numpy.polyfit(numpy.log(ns[ok]), numpy.log(errors[ok]), 1)[0])


def markdown(rows, columns, formats=None):
    """A markdown table of ``rows`` (dicts) with the given column keys."""
    formats = formats or {}
    head = "| " + " | ".join(columns) + " |"
    sep = "|" + "|".join("---" for _ in columns) + "|"
    lines = [head, sep]
    for row in rows:
        cells = []
        for c in columns:
            v = row.get(c, "")
            f = formats.get(c)
            if v is None:
                cells.append("-")
            elif f is not None and isinstance(v, (float, int, numpy.floating)) and not isinstance(v, bool):
                cells.append(format(v, f))
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- scenes


def tether_scene(nodes, distribution="adaptive", gtol=GTOL, height=3000.0, area=4.0e7, edge="frame"):
    """The tether of examples/tether: kappa 370.26 pN nm, 0.01 pN/nm, pole at 3000 nm.

    ``edge`` is ``membrane.edge``: "frame", the condition docs/discretisation.md
    was measured with (the package default is now "paper", docs/model.md).
    """
    return scene_from_dict(
        {
            "name": "tether",
            "membrane": {"kappa": 370.26, "tension": 0.01, "area": float(area), "edge": edge},
            "mesh": {"nodes": int(nodes), "distribution": distribution},
            "pole": {"height": float(height)},
            "solver": {"gtol": gtol},
        }
    )


def bud_scene(nodes, distribution="adaptive", gtol=GTOL, edge_width=None):
    """The coat bud of examples/bud: 90 kBT, 0.001 pN/nm, C 0.013 1/nm on 50265 nm^2."""
    curv = {"value": 0.013, "area": 50265.0}
    if edge_width is not None:
        curv["edge_width"] = float(edge_width)
    return scene_from_dict(
        {
            "name": "bud",
            "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
            "mesh": {"nodes": int(nodes), "distribution": distribution},
            "curvature": curv,
            "solver": {"gtol": gtol},
        }
    )


def force_scene(nodes, distribution="adaptive", gtol=GTOL, force=0.1):
    """A small point force (0.1 pN) on a 90 kBT membrane at 0.001 pN/nm: a near-flat dimple."""
    return scene_from_dict(
        {
            "name": "point_force",
            "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
            "mesh": {"nodes": int(nodes), "distribution": distribution},
            "force": {"value": force},
            "solver": {"gtol": gtol},
        }
    )


_CACHE = {}


def solved(scene_fn, nodes, distribution="adaptive", gtol=GTOL, **kw):
    """solve(scene), memoised on the arguments (the sections share runs)."""
    key = (scene_fn.__name__, int(nodes), distribution, float(gtol), tuple(sorted(kw.items())))
    if key not in _CACHE:
        scene = scene_fn(nodes, distribution, gtol, **kw)
        eq = solve(scene)
        progress(
            f"{scene.name} {nodes} nodes {distribution} gtol {gtol:g}: "
            f"converged {eq.converged}, {eq.iterations} iterations"
        )
        _CACHE[key] = eq
    return _CACHE[key]


def tube_radius(profile):
    """Median r over the nodes where the tangent is within 0.01 rad of vertical."""
    psi = numpy.asarray(profile.psi_node)
    on_tube = numpy.abs(psi + 0.5 * numpy.pi) < 0.01
    if not numpy.any(on_tube):
        return float("nan")
    return float(numpy.median(numpy.asarray(profile.r)[on_tube]))


# =========================================================================== 1. geometry


def sphere_nodes(n, spacing):
    """Polar angles of n + 1 nodes on a half great circle, pole to pole.

    ``uniform``: equal arcs.  ``graded``: the package's graded distribution
    (:func:`energymin.solvers.grid.graded`, half the nodes in the first quarter of
    the arc, neighbour ratio <= 1.3).  ``smooth``: a smooth map
    u - 0.4 sin(2 pi u) / (2 pi) (spacing varies by a factor 2.3).
    """
    if spacing == "uniform":
        u = numpy.linspace(0.0, 1.0, n + 1)
    elif spacing == "graded":
        u = numpy.concatenate([[0.0], numpy.cumsum(grid.graded(n, 0.25))])
        u[-1] = 1.0
    elif spacing == "smooth":
        u = numpy.linspace(0.0, 1.0, n + 1)
        u = u - 0.4 * numpy.sin(2.0 * numpy.pi * u) / (2.0 * numpy.pi)
    else:
        raise ValueError(spacing)
    return numpy.pi * u


def sampled_sphere(n, spacing="uniform", radius=R_SPHERE):
    """The closed sphere sampled at n + 1 exact points: a Profile with both poles."""
    t = sphere_nodes(n, spacing)
    r = radius * numpy.sin(t)
    r[0] = r[-1] = 0.0
    z = radius * numpy.cos(t)
    psi, lengths = angles_from_points(r, z)
    return build_profile(psi, lengths, closed=True, psi_end=-numpy.pi)


def sphere_study(ns=(16, 32, 64, 128, 256, 512), spacings=("uniform", "graded", "smooth")):
    """Bending energy (exact 4 pi kappa) and H at the poles (exact 1/R) of sampled spheres.

    Returns rows {spacing, n, energy_error, pole_H_error, max_H_error} and
    the fitted orders {spacing: {quantity: order}}.
    """
    rows, orders = [], {}
    exact = closed_forms.sphere_bending_energy(KAPPA)
    for sp in spacings:
        sub = []
        for n in ns:
            p = sampled_sphere(n, sp)
            e = KAPPA * numpy.sum(p.H**2 * p.cell_area)
            HR = numpy.asarray(p.H) * R_SPHERE
            sub.append(
                {
                    "spacing": sp,
                    "n": n,
                    "energy_error": abs(e / exact - 1.0),
                    "pole_H_error": max(abs(HR[0] - 1.0), abs(HR[-1] - 1.0)),
                    "max_H_error": float(numpy.max(numpy.abs(HR - 1.0))),
                }
            )
        orders[sp] = {k: fit_order(ns, [r[k] for r in sub]) for k in ("energy_error", "pole_H_error", "max_H_error")}
        rows += sub
    return rows, orders


def catenoid_profile(n, c=50.0, s_max=200.0, m_disc=8):
    """A flat disc joined to the catenoid r = c cosh(z/c) (H = 0), the catenoid
    sampled uniformly in arclength over s_max from one c above its neck.

    Returns the profile and the indices of the catenoid's interior nodes
    (the kinked junction and the end node excluded).
    """
    s0 = c * numpy.sinh(1.0)
    s = s0 + numpy.linspace(0.0, s_max, n + 1)
    u = c * numpy.arcsinh(s / c)
    r_cat = c * numpy.cosh(u / c)
    z_cat = -(u - c)
    r = numpy.concatenate([numpy.linspace(0.0, r_cat[0], m_disc + 1)[:-1], r_cat])
    z = numpy.concatenate([numpy.zeros(m_disc), z_cat])
    psi, lengths = angles_from_points(r, z)
    psi_end = -numpy.arctan(1.0 / numpy.sinh(u[-1] / c))
    p = build_profile(psi, lengths, psi_end=psi_end)
    return p, numpy.arange(m_disc + 1, r.size - 1)


def catenoid_study(ns=(16, 32, 64, 128, 256, 512), c=50.0):
    """max |H| c and the bending energy (in units of 4 pi kappa) on the catenoid, both -> 0."""
    rows = []
    for n in ns:
        p, inner = catenoid_profile(n, c)
        H = numpy.asarray(p.H)[inner]
        e = numpy.sum(H**2 * numpy.asarray(p.cell_area)[inner]) / (4.0 * numpy.pi)
        rows.append({"n": n, "max_Hc": float(numpy.max(numpy.abs(H)) * c), "energy": float(e)})
    orders = {k: fit_order(ns, [r[k] for r in rows]) for k in ("max_Hc", "energy")}
    return rows, orders


def cylinder_study(radius=73.0, length=1000.0, n_tube=50):
    """The tube nodes of a sampled capped cylinder: c1 = 0 and c2 = 1/R exactly.

    Returns {energy_relative_error, max_c1_R, H_error}, all at rounding level.
    """
    t = numpy.linspace(0.0, 0.5 * numpy.pi, 41)
    r_cap, z_cap = radius * numpy.sin(t), radius * numpy.cos(t)
    r_cap[-1] = radius
    z_tube = -numpy.linspace(0.0, length, n_tube + 1)[1:]
    r = numpy.concatenate([r_cap, numpy.full(n_tube, radius)])
    z = numpy.concatenate([z_cap, z_tube])
    psi, lengths = angles_from_points(r, z)
    p = build_profile(psi, lengths, psi_end=-0.5 * numpy.pi)
    tube = numpy.arange(41, r.size - 1)
    e = KAPPA * numpy.sum(p.H[tube] ** 2 * p.cell_area[tube])
    exact = closed_forms.cylinder_bending_energy(KAPPA, radius, numpy.sum(p.cell_length[tube]))
    return {
        "energy_relative_error": float(abs(e / exact - 1.0)),
        "max_c1_R": float(numpy.max(numpy.abs(p.c1[tube])) * radius),
        "H_error": float(numpy.max(numpy.abs(p.H[tube] * 2.0 * radius - 1.0))),
    }


# =========================================================================== 2. the pole


def point_force_study(nodes=(50, 100, 200, 400, 800), ref_nodes=1600, force=0.1):
    """Pole height and H at the pole of a point-force equilibrium against the node count.

    Returns rows {distribution, nodes, z_pole, z_error, H_pole, iterations,
    converged}, the reference run's values, the linear (Monge) theory on
    the clamped disc, and fitted orders.
    """
    ref = solved(force_scene, ref_nodes, "adaptive", GTOL_REF, force=force)
    z_ref = ref.pole_height
    rows = []
    for dist in ("uniform", "adaptive"):
        for n in nodes:
            eq = solved(force_scene, n, dist, GTOL, force=force)
            rows.append(
                {
                    "distribution": dist,
                    "nodes": n,
                    "z_pole": eq.pole_height,
                    "z_error": abs(eq.pole_height / z_ref - 1.0),
                    "H_pole": float(eq.profile.H[0]),
                    "iterations": eq.iterations,
                    "converged": eq.converged,
                }
            )
    sc = ref.scene
    linear = closed_forms.point_force_height_disc(
        force, sc.membrane.kappa, sc.membrane.tension, numpy.sqrt(sc.membrane.area / numpy.pi)
    )
    orders = {}
    for dist in ("uniform", "adaptive"):
        sub = [r for r in rows if r["distribution"] == dist]
        ns = [r["nodes"] for r in sub]
        orders[dist] = {
            "z_error": fit_order(ns, [r["z_error"] for r in sub]),
            # H at the pole grows like ln(nodes): slope of H against ln(nodes)
            "H_pole_per_ln_nodes": float(numpy.polyfit(numpy.log(ns), [r["H_pole"] for r in sub], 1)[0]),
        }
    info = {
        "ref_nodes": ref_nodes,
        "z_ref": z_ref,
        "H_ref": float(ref.profile.H[0]),
        "ref_converged": ref.converged,
        "linear_theory": linear,
        "max_abs_psi": float(numpy.max(numpy.abs(ref.x))),
        # A - pi r_edge^2 as the package sums it, against A: the digits a
        # difference of the two would lose
        "excess_area": float(ref.profile.excess_area),
        "area": float(ref.profile.area),
        # linear theory near the pole: H = -(F / (2 pi kappa)) ln r + const
        "H_slope_theory": force / (2.0 * numpy.pi * sc.membrane.kappa),
    }
    return rows, orders, info


# =========================================================================== 3. node distribution


def tether_study(nodes=(50, 100, 200, 400, 800), ref_nodes=1600):
    """Tube radius and holding force of the tether, uniform against adaptive.

    Errors against the finest adaptive run; the closed forms of an
    infinitely long tube (R0, f0) are reported alongside.
    """
    ref = solved(tether_scene, ref_nodes, "adaptive", TETHER_GTOL_REF)
    R_ref, f_ref = tube_radius(ref.profile), ref.pole_force
    rows = []
    for dist in ("uniform", "adaptive"):
        for n in nodes:
            eq = solved(tether_scene, n, dist, TETHER_GTOL)
            R = tube_radius(eq.profile)
            rows.append(
                {
                    "distribution": dist,
                    "nodes": n,
                    "force": eq.pole_force,
                    "force_error": abs(eq.pole_force / f_ref - 1.0),
                    "radius": R,
                    "radius_error": abs(R / R_ref - 1.0),
                    "iterations": eq.iterations,
                    "converged": eq.converged,
                }
            )
    sc = ref.scene
    info = {
        "ref_nodes": ref_nodes,
        "R_ref": R_ref,
        "f_ref": f_ref,
        "ref_converged": ref.converged,
        "R0": closed_forms.tether_radius(sc.membrane.kappa, sc.membrane.tension),
        "f0": closed_forms.tether_force(sc.membrane.kappa, sc.membrane.tension),
    }
    return rows, _orders(rows, ("force_error", "radius_error")), info


def edge_stress_study(areas=(1.0e7, 4.0e7, 1.6e8), nodes=400, height=6000.0, edge="frame"):
    """Why the converged tether misses R0 and f0: the tension of the patch.

    A tether 6000 nm tall has a perfect cylinder in its middle (0.4 h < z <
    0.6 h); its radius R gives the membrane tension sigma = kappa / (4 R^2)
    that the shape equation sees.  The fixed-area patch with the edge work
    lambda0 pi r_edge^2 balances, at its clamped edge (psi = 0), the
    meridional stress sigma - kappa c1(S)^2 / 4 against lambda0, so
    sigma = lambda0 + kappa c1(S)^2 / 4: the far field of a tether is a
    logarithmic funnel whose slope the clamp must bend back to zero.  c1(S)
    is the discrete meridional curvature of the edge node.  With ``edge =
    "paper"`` (the seed's lambda(S) = lambda0) sigma is lambda0 instead.
    """
    rows = []
    for area in areas:
        eq = solved(tether_scene, nodes, "adaptive", TETHER_GTOL, height=height, area=area, edge=edge)
        sc = eq.scene
        kappa, lam = sc.membrane.kappa, sc.membrane.tension
        p = eq.profile
        z, r = numpy.asarray(p.z), numpy.asarray(p.r)
        mid = (z > 0.4 * height) & (z < 0.6 * height)
        R = float(numpy.mean(r[mid]))
        sigma = kappa / (4.0 * R**2)
        c1e = float(p.c1[-1])
        rows.append(
            {
                "area": area,
                "r_edge": float(r[-1]),
                "nodes": nodes,
                "R_mid": R,
                "R_spread": float(numpy.ptp(r[mid])),
                "R_over_R0_m1": R / closed_forms.tether_radius(kappa, lam) - 1.0,
                "F_over_f0_m1": eq.pole_force / closed_forms.tether_force(kappa, lam) - 1.0,
                "sigma_over_lambda0_m1": sigma / lam - 1.0,
                "edge_stress_over_lambda0": kappa * c1e**2 / (4.0 * lam),
                "converged": eq.converged,
            }
        )
    return rows


def bud_study(nodes=(50, 100, 200, 400, 800), ref_nodes=5000, check_nodes=3200):
    """Pole height and bending energy of the coat bud, uniform against adaptive."""
    ref = solved(bud_scene, ref_nodes, "adaptive", GTOL_REF)
    z_ref, eb_ref, et_ref = ref.pole_height, ref.energy["bending"], ref.energy["total"]
    rows = []
    for dist in ("uniform", "adaptive"):
        for n in nodes:
            eq = solved(bud_scene, n, dist, GTOL)
            rows.append(
                {
                    "distribution": dist,
                    "nodes": n,
                    "z_pole": eq.pole_height,
                    "z_error": abs(eq.pole_height / z_ref - 1.0),
                    "bending": eq.energy["bending"],
                    "bending_error": abs(eq.energy["bending"] / eb_ref - 1.0),
                    "total_error": abs(eq.energy["total"] / et_ref - 1.0),
                    "overhang": eq.overhang,
                    "iterations": eq.iterations,
                    "converged": eq.converged,
                }
            )
    half = solved(bud_scene, check_nodes, "adaptive", GTOL_REF)
    info = {
        "ref_nodes": ref_nodes,
        "z_ref": z_ref,
        "bending_ref": eb_ref,
        "total_ref": et_ref,
        "ref_converged": ref.converged,
        "check_nodes": half.nodes,
        "check_z": half.pole_height,
        "check_bending": half.energy["bending"],
        "check_total": half.energy["total"],
        "neck_ref": ref.neck_radius,
    }
    return rows, _orders(rows, ("z_error", "bending_error", "total_error")), info


def _orders(rows, keys):
    out = {}
    for dist in sorted({r["distribution"] for r in rows}):
        sub = [r for r in rows if r["distribution"] == dist]
        out[dist] = {k: fit_order([r["nodes"] for r in sub], [r[k] for r in sub]) for k in keys}
    return out


# =========================================================================== 4. coat edge


def point_sampled_bending(kappa, coat):
    """The alternative: C sampled at the nodes, kappa * sum (H_i - C(a_i))^2 A_i."""

    def energy(p):
        return kappa * anp.sum((p.H - coat.at(p.a_node)) ** 2 * p.cell_area)

    return energy


def integrated_bending(kappa, coat):
    """The alternative the package used first: (H - C)^2 integrated exactly
    over each cell with H constant there,
    kappa * sum [H_i^2 A_i - 2 H_i int_i C + int_i C^2]
    = kappa * sum A_i (H_i - Cbar_i)^2 + kappa * sum A_i Var_i(C).
    """

    def energy(p):
        int_c, int_c2 = coat.integrals(bending.cell_bounds(p))
        return kappa * anp.sum(p.H**2 * p.cell_area - 2.0 * p.H * int_c + int_c2)

    return energy


#: "averaged" is the package's form (terms/bending.py): C averaged exactly
#: over each cell, kappa * sum A_i (H_i - Cbar_i)^2.
VARIANTS = {
    "integrated": integrated_bending,
    "point": point_sampled_bending,
    "averaged": lambda kappa, coat: bending.term(kappa, coat),
}


def coat_variant(eq, variant, gtol=GTOL):
    """Re-minimise a solved bud with another bending energy, on the same node
    distribution and from the same point.  Returns (z_pole, bending, total,
    iterations, converged)."""
    sc = eq.scene
    if variant == "averaged":
        return eq.pole_height, eq.energy["bending"], eq.energy["total"], eq.iterations, eq.converged
    kappa = sc.membrane.kappa
    coat = CoatStep(sc.curvature.value, sc.curvature.area, sc.curvature.edge_width)
    fn = VARIANTS[variant](kappa, coat)
    if Term is not None and hasattr(bending, "curvature"):
        # the same preconditioner as the package's bending term
        fn = Term(fn, lambda lin: bending.hessian_estimate(lin, kappa))
    prob = Problem(
        eq.problem.dt,
        sc.membrane.area,
        {"bending": fn, "tension": tension.term(sc.membrane.tension)},
        kappa,
    )
    m = minimize(prob, eq.x, gtol, sc.solver.maxiter, sc.solver.history)
    parts = prob.breakdown(m.x)
    return float(prob.profile(m.x).z[0]), parts["bending"], parts["total"], m.iterations, m.converged


def variance_penalty(eq):
    """kappa * sum_i A_i Var_i(C) on a solved bud: what the integrated form adds to the averaged one."""
    sc = eq.scene
    coat = CoatStep(sc.curvature.value, sc.curvature.area, sc.curvature.edge_width)
    p = eq.profile
    ic, ic2 = coat.integrals(numpy.asarray(bending.cell_bounds(p)))
    return float(sc.membrane.kappa * numpy.sum(ic2 - ic**2 / numpy.asarray(p.cell_area)))


def edge_cell_area(eq):
    """Area of the dual cell that contains the coat edge, nm^2."""
    p = eq.profile
    bounds = numpy.asarray(bending.cell_bounds(p))
    i = int(numpy.searchsorted(bounds, eq.scene.curvature.area)) - 1
    return float(p.cell_area[i])


def coat_study(nodes=(100, 200, 400, 800), ref_nodes=3200, widths=(None, 50265.0 / 200.0), variants=("integrated", "point", "averaged")):
    """The three forms of the spontaneous-curvature integral on the bud, adaptive nodes.

    For each edge width (None: the default area/20) the bud is solved by the
    package, then re-minimised with each variant on the same distribution
    from the same point.  The reference of a width is the cell-averaged
    variant at ``ref_nodes``; the three variants there are reported to show
    its uncertainty.
    """
    rows, refs = [], {}
    for w in widths:
        kw = {} if w is None else {"edge_width": w}
        ref_eq = solved(bud_scene, ref_nodes, "adaptive", GTOL_REF, **kw)
        width = ref_eq.scene.curvature.edge_width
        ref_vals = {v: coat_variant(ref_eq, v, GTOL_REF) for v in variants}
        progress(f"coat reference, width {width:g}: " + ", ".join(f"{v} {ref_vals[v][2]:.5f}" for v in variants))
        base = "averaged" if "averaged" in variants else variants[0]
        z_ref, eb_ref, et_ref = ref_vals[base][:3]
        refs[width] = {
            "nodes": ref_nodes,
            "variant": base,
            "values": {v: {"z_pole": ref_vals[v][0], "bending": ref_vals[v][1], "total": ref_vals[v][2]} for v in variants},
            "edge_cell_area": edge_cell_area(ref_eq),
        }
        for n in nodes:
            eq = solved(bud_scene, n, "adaptive", GTOL, **kw)
            for v in variants:
                z, eb, et, it, conv = coat_variant(eq, v)
                rows.append(
                    {
                        "edge_width": width,
                        "variant": v,
                        "nodes": n,
                        "z_pole": z,
                        "z_error": abs(z / z_ref - 1.0),
                        "bending": eb,
                        "total": et,
                        "total_error": abs(et / et_ref - 1.0),
                        "total_abs_error": et - et_ref,
                        "edge_cell_area": edge_cell_area(eq),
                        "variance_penalty": variance_penalty(eq) if v == "integrated" else None,
                        "iterations": it,
                        "converged": conv,
                    }
                )
    orders = {}
    for w in refs:
        for v in variants:
            sub = [r for r in rows if r["edge_width"] == w and r["variant"] == v]
            orders[(w, v)] = {
                k: fit_order([r["nodes"] for r in sub], [r[k] for r in sub]) for k in ("z_error", "total_error")
            }
    return rows, orders, refs


# =========================================================================== 5. conditioning


def hessian_spectrum(problem, x):
    """Eigenvalues of the exact Hessian (autograd), raw and diagonally preconditioned.

    The preconditioned unknowns are those of :func:`energymin.solvers.minimizer.minimize`:
    x = y * s, s_j = sqrt(min D / D_j), D the Hessian diagonal estimate, so the
    Hessian in y is S H S.
    """
    H = numpy.asarray(autograd.hessian(problem.energy)(numpy.asarray(x, float)))
    H = 0.5 * (H + H.T)
    D = problem.hessian_diagonal(x)
    s = numpy.sqrt(numpy.min(D) / D)
    ev_raw = numpy.linalg.eigvalsh(H)
    ev_pre = numpy.linalg.eigvalsh(s[:, None] * H * s[None, :])
    ratio = D / numpy.diag(H)
    return ev_raw, ev_pre, ratio


def gauss_newton_spectrum(problem, x):
    """Eigenvalues of M^-1 H, M the package's Gauss-Newton estimate at x (None if unavailable)."""
    if gauss_newton is None:
        return None
    M = gauss_newton(problem, numpy.asarray(x, float))
    if M is None:
        return None
    import scipy.linalg

    H = numpy.asarray(autograd.hessian(problem.energy)(numpy.asarray(x, float)))
    H = 0.5 * (H + H.T)
    M = M + 1e-10 * numpy.diag(numpy.maximum(numpy.diag(M), 1e-300))
    return scipy.linalg.eigh(H, M, eigvals_only=True)


def lbfgs(problem, x0, precondition="diagonal", gtol=GTOL, maxiter=20000, history=20):
    """One scipy L-BFGS-B run as in energymin.solvers.minimizer (same stop rule, no restarts).

    ``precondition``: "none" (x = x0 + y), "diagonal" (x = x0 + y s,
    s_j = sqrt(min D / D_j), D the Hessian diagonal estimate) or "gauss-newton"
    (the package's :class:`~energymin.solvers.precondition.Preconditioner`).
    Returns (iterations, scaled gradient reached, energy, reached gtol).
    """
    x0 = numpy.asarray(x0, float)
    D = problem.hessian_diagonal(x0)
    if precondition == "gauss-newton":
        pc = Preconditioner(problem, x0, "gauss-newton")
        if pc.kind != "gauss-newton":
            raise RuntimeError("no Gauss-Newton estimate for this problem")
        to_x, grad_y = pc.to_x, pc.gradient
    else:
        scale = numpy.sqrt(numpy.min(D) / D) if precondition == "diagonal" else numpy.ones_like(x0)
        to_x, grad_y = (lambda y: x0 + y * scale), (lambda g: g * scale)
    vg = autograd.value_and_grad(problem.energy)
    last = {}

    def f(y):
        x = to_x(y)
        if not problem.admissible(x):
            return 1e6 * (1.0 + abs(last.get("v", 0.0))), numpy.zeros_like(y)
        v, g = vg(x)
        last.update(x=x, g=g, v=v / problem.kappa)
        return v / problem.kappa, grad_y(g) / problem.kappa

    def cb(intermediate_result):
        if "g" in last and scaled_gradient(problem, last["x"], last["g"], D) <= gtol:
            raise StopIteration

    res = scipy_minimize(
        f, numpy.zeros_like(x0), jac=True, method="L-BFGS-B", callback=cb,
        options={"maxiter": maxiter, "maxcor": history, "ftol": 0.0, "gtol": 0.0, "maxls": 40, "maxfun": 10 * maxiter},
    )
    x = to_x(res.x)
    v, g = vg(x)
    sg = scaled_gradient(problem, x, g)
    return int(res.nit), float(sg), float(v), bool(sg <= gtol)


def _start(eq):
    """The package's starting guess for the scene, carried onto the final distribution."""
    dt_g, x_g = guess.initial_guess(eq.scene, eq.problem.n)
    return grid.resample_angles(dt_g, x_g, eq.problem.dt)


def conditioning_study(nodes=200, scenes=("tether", "point force"), distributions=("adaptive", "uniform"), gtols=None):
    """Condition numbers of the Hessian at the solution and L-BFGS iterations from the
    package's starting guess, with and without the preconditioner.

    The problem is the final one of the solve (for the tether: with the
    converged pole multiplier and the penalty of pole-height control).
    """
    rows, spectra = [], {}
    fns = {"tether": tether_scene, "point force": force_scene}
    solve_gtol = {"tether": TETHER_GTOL_REF, "point force": GTOL_REF}
    gtols = gtols or {"tether": TETHER_GTOL, "point force": GTOL}
    for name in scenes:
        gtol = gtols[name]
        for dist in distributions:
            eq = solved(fns[name], nodes, dist, solve_gtol[name])
            prob, x = eq.problem, eq.x
            ev_raw, ev_pre, ratio = hessian_spectrum(prob, x)
            ev_gn = gauss_newton_spectrum(prob, x)
            spectra[(name, dist)] = (ev_raw, ev_pre, ev_gn)
            x0 = _start(eq)
            it_pre, sg_pre, e_pre, ok_pre = lbfgs(prob, x0, "diagonal", gtol)
            it_raw, sg_raw, e_raw, ok_raw = lbfgs(prob, x0, "none", gtol)
            if ev_gn is not None:
                it_gn, sg_gn, e_gn, ok_gn = lbfgs(prob, x0, "gauss-newton", gtol)
            else:
                it_gn = sg_gn = e_gn = ok_gn = None
            e_ref = float(prob.energy(x))
            rows.append(
                {
                    "scene": name,
                    "distribution": dist,
                    "n": prob.n,
                    "gtol": gtol,
                    "lambda_min": float(ev_raw[0]),
                    "cond_raw": float(ev_raw[-1] / ev_raw[0]),
                    "cond_pre": float(ev_pre[-1] / ev_pre[0]),
                    "D_over_diag_min": float(ratio.min()),
                    "D_over_diag_max": float(ratio.max()),
                    "iter_pre": it_pre,
                    "sg_pre": sg_pre,
                    "ok_pre": ok_pre,
                    "dE_pre": (e_pre - e_ref) / abs(e_ref),
                    "iter_raw": it_raw,
                    "sg_raw": sg_raw,
                    "ok_raw": ok_raw,
                    "dE_raw": (e_raw - e_ref) / abs(e_ref),
                    "cond_gn": None if ev_gn is None else float(ev_gn[-1] / ev_gn[0]),
                    "iter_gn": it_gn,
                    "ok_gn": ok_gn,
                    "sg_gn": sg_gn,
                }
            )
            progress(f"conditioning {name} {dist}: cond {rows[-1]['cond_raw']:.3g} -> {rows[-1]['cond_pre']:.3g}; "
                     f"iterations {it_pre} (pre) vs {it_raw} (raw) vs {it_gn} (gauss-newton)")
    return rows, spectra


def confined_force_scene(nodes, distribution="adaptive", gtol=GTOL, force=0.1):
    """The 0.1 pN point force of :func:`force_scene` on a patch confined by linkers
    (k_lin 0.1 pN/nm, default density 4e-4 /nm^2, phi held at 0.5: a uniform
    confinement k = 2e-5 pN/nm^3, length (kappa/k)^(1/4) = 65 nm)."""
    return scene_from_dict(
        {
            "name": "confined_force",
            "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
            "mesh": {"nodes": int(nodes), "distribution": distribution},
            "force": {"value": force},
            "linkers": {"stiffness": 0.1, "phi": 0.5},
            "solver": {"gtol": gtol},
        }
    )


def preconditioner_study(nodes=200, runs=(("tether", GTOL), ("tether", TETHER_GTOL), ("point force", GTOL),
                                         ("bud", GTOL), ("confined force", GTOL))):
    """Iterations of the package's minimiser (:func:`energymin.solvers.minimizer.minimize`,
    restarts included) to ``gtol`` with the diagonal and the Gauss-Newton
    preconditioner, from the same start: the package's starting guess on the
    final distribution of an adaptive solve, for the final problem of that
    solve (for the tether: the converged pole multiplier and the penalty).
    ``runs``: (scene, gtol) pairs; the tether's scaled gradient stalls near
    2e-8 through rounding, so it is also run to 1e-7.
    """
    fns = {"tether": tether_scene, "point force": force_scene, "bud": bud_scene,
           "confined force": confined_force_scene}
    solve_gtol = {"tether": TETHER_GTOL_REF}
    rows = []
    for name, gtol in runs:
        eq = solved(fns[name], nodes, "adaptive", solve_gtol.get(name, GTOL_REF))
        prob = eq.problem
        x0 = _start(eq)
        row = {"scene": name, "n": prob.n, "gtol": gtol}
        for kind, key in (("diagonal", "diag"), ("gauss-newton", "gn")):
            m = minimize(prob, x0, gtol, precondition=kind)
            row[f"iter_{key}"] = m.iterations
            row[f"restarts_{key}"] = m.restarts
            row[f"ok_{key}"] = m.converged
            row[f"sg_{key}"] = m.scaled_gradient
            row[f"dE_{key}"] = (m.energy - float(prob.energy(eq.x))) / abs(float(prob.energy(eq.x)))
        row["kind_gn"] = Preconditioner(prob, x0, "gauss-newton").kind
        rows.append(row)
        progress(f"preconditioner {name} gtol {gtol:g}: diagonal {row['iter_diag']} ({row['ok_diag']}), "
                 f"gauss-newton {row['iter_gn']} ({row['ok_gn']})")
    return rows


# =========================================================================== 6. the unknowns


def node_coordinate_energy(problem):
    """The same discrete energy as a function of node coordinates
    q = (r_1 .. r_n, z_0 .. z_{n-1}), with r_0 = 0 and z_n = 0 imposed, the
    segment lengths and angles free (so the area is free too)."""
    n = problem.n

    def unpack(q):
        r = anp.concatenate([anp.zeros(1), q[:n]])
        z = anp.concatenate([q[n:], anp.zeros(1)])
        return r, z

    def energy(q):
        r, z = unpack(q)
        dr, dz = r[1:] - r[:-1], z[1:] - z[:-1]
        p = build_profile(anp.arctan2(dz, dr), anp.sqrt(dr**2 + dz**2))
        total = 0.0
        for fn in problem.terms.values():
            total = total + fn(p)
        return total

    return energy, unpack


def unknowns_study(nodes=100, maxiter=3000, force=0.1):
    """Segment angles against node coordinates on the small point-force scene.

    At the solution of the angle problem: the spectrum of the Hessian in
    node coordinates (tangential sliding of nodes is a near-null, partly
    negative, direction) against that in angles; then L-BFGS in node
    coordinates from the flat start, capped at ``maxiter`` iterations,
    against the package's minimiser in angles from the same start.
    """
    eq = solved(force_scene, nodes, "adaptive", GTOL_REF, force=force)
    prob = eq.problem
    n = prob.n
    E, unpack = node_coordinate_energy(prob)
    p = eq.profile
    q_star = numpy.concatenate([numpy.asarray(p.r)[1:], numpy.asarray(p.z)[:-1]])
    g_star = autograd.grad(E)(q_star)
    Hq = numpy.asarray(autograd.hessian(E)(q_star))
    Hq = 0.5 * (Hq + Hq.T)
    ev_q = numpy.linalg.eigvalsh(Hq)
    ev_a, ev_a_pre, _ = hessian_spectrum(prob, eq.x)

    # L-BFGS in node coordinates from the flat start on the same node spacing.
    L = numpy.sqrt(prob.area / numpy.pi)
    q0 = numpy.concatenate([L * numpy.cumsum(prob.dt), numpy.zeros(n)])
    vg = autograd.value_and_grad(E)
    heights = []

    def f(q):
        r, _ = unpack(q)
        if numpy.any(numpy.asarray(r)[1:] <= 0.0):
            return 1e6, numpy.zeros_like(q)
        v, g = vg(q)
        return v / prob.kappa, g / prob.kappa

    res = scipy_minimize(
        f, q0, jac=True, method="L-BFGS-B", callback=lambda xk: heights.append(float(xk[n])),
        options={"maxiter": maxiter, "maxcor": 20, "ftol": 0.0, "gtol": 0.0, "maxls": 40, "maxfun": 10 * maxiter},
    )
    r_end, z_end = unpack(res.x)
    seg = numpy.hypot(numpy.diff(r_end), numpy.diff(z_end))
    m = minimize(prob, numpy.zeros(n), GTOL)
    it_diag, _, _, ok_diag = lbfgs(prob, numpy.zeros(n), "diagonal", GTOL)
    it_none, _, _, ok_none = lbfgs(prob, numpy.zeros(n), "none", GTOL)
    z_ref = eq.pole_height
    checkpoints = [k for k in (10, 100, 300, 1000, 3000, 10000) if k <= len(heights)]
    info = {
        "n": n,
        "node_unknowns": 2 * n,
        "max_tangential_gradient_at_angle_solution": float(numpy.max(numpy.abs(g_star))),
        "node_negative_eigenvalues": int(numpy.sum(ev_q < 0)),
        "node_abs_eig_min": float(numpy.min(numpy.abs(ev_q))),
        "node_abs_eig_max": float(numpy.max(numpy.abs(ev_q))),
        "node_cond": float(numpy.max(numpy.abs(ev_q)) / numpy.min(numpy.abs(ev_q))),
        "angle_cond_raw": float(ev_a[-1] / ev_a[0]),
        "angle_cond_pre": float(ev_a_pre[-1] / ev_a_pre[0]),
        "node_iterations": int(res.nit),
        "node_message": str(res.message),
        "node_z_error": abs(float(res.x[n]) / z_ref - 1.0),
        "node_energy_gap": (float(res.fun) * prob.kappa - float(prob.energy(eq.x))) / abs(float(prob.energy(eq.x))),
        "node_segment_ratio": float(seg.max() / seg.min()),
        "start_segment_ratio": float(prob.dt.max() / prob.dt.min()),
        "node_z_history": {k: abs(heights[k - 1] / z_ref - 1.0) for k in checkpoints},
        "angle_iterations": m.iterations,
        "angle_converged": m.converged,
        "angle_iterations_diagonal": it_diag,
        "angle_converged_diagonal": ok_diag,
        "angle_iterations_unpreconditioned": it_none,
        "angle_converged_unpreconditioned": ok_none,
        "angle_z_error": abs(float(prob.profile(m.x).z[0]) / z_ref - 1.0),
        "spectra": (ev_q, ev_a, ev_a_pre),
    }
    return info


# =========================================================================== 7. solver tolerance


def tolerance_study(bud_nodes=800, tether_nodes=800, gtols=(1e-5, 1e-6, 1e-7, 1e-8)):
    """Pole height of the bud and force of the tether against the solver tolerance."""
    rows = []
    for g in gtols:
        eq = solved(bud_scene, bud_nodes, "adaptive", g)
        rows.append({"scene": "bud", "nodes": bud_nodes, "gtol": g, "value": eq.pole_height,
                     "quantity": "z_pole (nm)", "iterations": eq.iterations, "converged": eq.converged,
                     "message": _short(eq.message)})
    for g in gtols:
        eq = solved(tether_scene, tether_nodes, "adaptive", g)
        rows.append({"scene": "tether", "nodes": tether_nodes, "gtol": g, "value": eq.pole_force,
                     "quantity": "force (pN)", "iterations": eq.iterations, "converged": eq.converged,
                     "message": _short(eq.message), "pole_iterations": eq.pole_iterations})
    return rows


def _short(msg):
    return "pole height not reached" if "pole height not reached" in msg else ("ok" if msg.startswith("converged") else msg[:40])


# =========================================================================== figures


def _fig(nrows=1, ncols=1, size=(6.4, 4.4)):
    """A figure in the house style (energymin.output.style: Agg, constrained layout)."""
    fig = style.new_figure(*size)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _legend(a, **kw):
    return a.legend(fontsize=style.NOTE_SIZE, **kw)


def _title(a, text):
    return a.set_title(text, fontsize=style.TITLE_SIZE)


def _nodes_axis(a, ns):
    """Log x axis labelled at the node counts used."""
    from matplotlib.ticker import NullFormatter, NullLocator

    a.set_xscale("log")
    a.xaxis.set_minor_locator(NullLocator())
    a.xaxis.set_minor_formatter(NullFormatter())
    a.set_xticks(list(ns))
    a.set_xticklabels([str(n) for n in ns])


def figure_geometry(sphere_rows, cat_rows, path):
    fig, ax = _fig(1, 2, (10, 4))
    for sp, mk in (("uniform", "o"), ("graded", "s"), ("smooth", "^")):
        sub = [r for r in sphere_rows if r["spacing"] == sp]
        if not sub:
            continue
        ns = [r["n"] for r in sub]
        ax[0, 0].loglog(ns, [r["energy_error"] for r in sub], mk + "-", label=f"sphere energy, {sp}")
        ax[0, 0].loglog(ns, [r["pole_H_error"] for r in sub], mk + ":", label=f"sphere pole $H$, {sp}")
    ns = [r["n"] for r in cat_rows]
    ax[0, 1].loglog(ns, [r["max_Hc"] for r in cat_rows], "o-", label=r"catenoid max $|H|\,c$")
    ax[0, 1].loglog(ns, [r["energy"] for r in cat_rows], "s-", label=r"catenoid energy / $4\pi\kappa$")
    for a in ax[0]:
        n = numpy.array([ns[0], ns[-1]], float)
        a.loglog(n, 0.5 * (n / n[0]) ** -2, "k--", lw=0.8, label="slope -2")
        _nodes_axis(a, ns)
        a.set_xlabel("segments $n$")
        _legend(a)
    ax[0, 0].set_ylabel("relative error")
    _title(ax[0, 0], "closed sphere")
    _title(ax[0, 1], "catenoid ($H$ = 0)")
    fig.savefig(path, dpi=110)


def figure_point_force(rows, info, path):
    fig, ax = _fig(1, 2, (10, 4))
    for dist, mk in (("uniform", "o"), ("adaptive", "s")):
        sub = [r for r in rows if r["distribution"] == dist]
        ns = [r["nodes"] for r in sub]
        ax[0, 0].loglog(ns, [r["z_error"] for r in sub], mk + "-", label=dist)
        ax[0, 1].semilogx(ns, [r["H_pole"] for r in sub], mk + "-", label=dist)
    for a in ax[0]:
        _nodes_axis(a, ns)
    ax[0, 0].set_xlabel("nodes")
    ax[0, 0].set_ylabel(r"$|z_\mathrm{pole} / z_\mathrm{ref} - 1|$" + f" (ref: adaptive, {info['ref_nodes']} nodes)")
    _title(ax[0, 0], r"$z_\mathrm{pole}$ under a point force $F$ = 0.1 pN")
    ax[0, 1].set_xlabel("nodes")
    ax[0, 1].set_ylabel(f"{style.label('H')} at the pole")
    _title(ax[0, 1], r"$H$ at the pole: grows like ln(nodes), no limit")
    for a in ax[0]:
        _legend(a)
    fig.savefig(path, dpi=110)


def figure_distribution(t_rows, b_rows, path):
    fig, ax = _fig(2, 2, (10, 7.5))
    panels = [
        (ax[0, 0], t_rows, "force_error", "tether: holding force"),
        (ax[0, 1], t_rows, "radius_error", "tether: tube radius"),
        (ax[1, 0], b_rows, "z_error", "bud: pole height"),
        (ax[1, 1], b_rows, "bending_error", "bud: bending energy"),
    ]
    for a, rows, key, title in panels:
        for dist, mk in (("uniform", "o"), ("adaptive", "s")):
            sub = [r for r in rows if r["distribution"] == dist]
            a.loglog([r["nodes"] for r in sub], [max(r[key], 1e-12) for r in sub], mk + "-", label=dist)
        _nodes_axis(a, [r["nodes"] for r in rows if r["distribution"] == "adaptive"])
        _title(a, title)
        a.set_xlabel("nodes")
        a.set_ylabel("relative error vs finest adaptive run")
        _legend(a)
    fig.savefig(path, dpi=110)


def figure_bud_nodes(nodes, path):
    fig, ax = _fig(1, 2, (10, 4.5))
    for a, dist in zip(ax[0], ("uniform", "adaptive")):
        eq = solved(bud_scene, nodes, dist, GTOL)
        p = eq.profile
        r, z = numpy.asarray(p.r), numpy.asarray(p.z)
        sel = r < 250.0
        a.plot(r[sel], z[sel], "-", color="0.6", lw=0.8)
        a.plot(r[sel], z[sel], ".", ms=3)
        edge = float(numpy.interp(eq.scene.curvature.area, numpy.asarray(p.a_node), numpy.arange(r.size)))
        i = int(round(edge))
        a.plot([r[i]], [z[i]], "r*", ms=10, label="coat edge")
        a.axhline(0.0, **style.CORTEX)
        a.set_aspect("equal", adjustable="box")
        a.set_xlim(0, 250)
        _title(a, f"bud, {nodes} nodes, {dist}:\n{int(sel.sum())} nodes within $r$ < 250 nm")
        a.set_xlabel(style.label("r"))
        a.set_ylabel(style.label("z"))
        _legend(a)
    fig.savefig(path, dpi=110)


def figure_coat(rows, path):
    widths = sorted({r["edge_width"] for r in rows}, reverse=True)
    fig, ax = _fig(1, len(widths), (5 * len(widths), 4))
    for a, w in zip(ax[0], widths):
        for v, mk in (("integrated", "o"), ("point", "s"), ("averaged", "^")):
            sub = [r for r in rows if r["edge_width"] == w and r["variant"] == v]
            if sub:
                a.loglog([r["nodes"] for r in sub], [max(r["total_error"], 1e-12) for r in sub], mk + "-", label=v)
        _nodes_axis(a, sorted({r["nodes"] for r in rows}))
        _title(a, f"bud total energy, edge width {w:g} nm$^2$")
        a.set_xlabel("nodes (adaptive)")
        a.set_ylabel("relative error")
        _legend(a)
    fig.savefig(path, dpi=110)


def figure_spectra(spectra, unknowns, path):
    fig, ax = _fig(1, 2, (10, 4))
    for (name, dist), (raw, pre, gn) in spectra.items():
        if dist != "adaptive":
            continue
        ax[0, 0].semilogy(numpy.sort(raw) / raw.max(), "-", label=f"{name}, raw")
        ax[0, 0].semilogy(numpy.sort(pre) / pre.max(), "--", label=f"{name}, diagonal")
        if gn is not None:
            ax[0, 0].semilogy(numpy.sort(gn) / gn.max(), ":", label=f"{name}, Gauss-Newton")
    _title(ax[0, 0], "Hessian in segment angles at the solution")
    ax[0, 0].set_xlabel("eigenvalue index")
    ax[0, 0].set_ylabel("eigenvalue / largest")
    _legend(ax[0, 0])
    if unknowns is not None:
        ev_q, ev_a, _ = unknowns["spectra"]
        ax[0, 1].semilogy(numpy.sort(numpy.abs(ev_q)) / numpy.abs(ev_q).max(), ".", ms=3,
                          label=f"node coordinates ({int(numpy.sum(ev_q < 0))} negative)")
        ax[0, 1].semilogy(numpy.sort(ev_a) / ev_a.max(), ".", ms=3, label="segment angles (raw)")
        _title(ax[0, 1], f"point force, {unknowns['n'] + 1} nodes: |eigenvalues|")
        ax[0, 1].set_xlabel("index")
        _legend(ax[0, 1])
    fig.savefig(path, dpi=110)


# =========================================================================== main


def _package_state():
    import subprocess

    try:
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "energymin"], capture_output=True, text=True).stdout.strip()
    except OSError:
        head, dirty = "?", ""
    pc = "gauss-newton (diagonal fallback)" if Preconditioner is not None else "diagonal"
    return f"commit {head}{' + uncommitted changes in energymin/' if dirty else ''}; minimiser preconditioner: {pc}"


def _fmt_orders(orders):
    return "; ".join(f"{k}: " + ", ".join(f"{q} {v:.3g}" for q, v in d.items()) for k, d in orders.items())


SIZES = {
    "full": dict(
        geo_ns=(16, 32, 64, 128, 256, 512),
        nodes=(50, 100, 200, 400, 800),
        force_ref=1600,
        tether_ref=1600,
        bud_ref=5000,
        coat_nodes=(100, 200, 400, 800),
        coat_ref=3200,
        cond_nodes=200,
        unknown_nodes=100,
        unknown_maxiter=3000,
        tol_nodes=800,
        edge_areas=(1.0e7, 4.0e7, 1.6e8),
        edge_nodes=400,
        edge_height=6000.0,
    ),
    "quick": dict(
        geo_ns=(16, 32, 64),
        nodes=(40, 80),
        force_ref=160,
        tether_ref=160,
        bud_ref=160,
        coat_nodes=(60, 120),
        coat_ref=160,
        cond_nodes=40,
        unknown_nodes=40,
        unknown_maxiter=200,
        tol_nodes=80,
        edge_areas=(1.0e7,),
        edge_nodes=80,
        edge_height=3000.0,
    ),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run)")
    ap.add_argument("--sections", default="1,2,3,4,5,6,7")
    ap.add_argument("--figures", default=str(FIGURES))
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args(argv)
    S = SIZES["quick" if args.quick else "full"]
    sections = {int(s) for s in args.sections.split(",") if s}
    figdir = None if args.no_figures else Path(args.figures)
    if figdir is not None:
        figdir.mkdir(parents=True, exist_ok=True)
    out = print
    out(f"<!-- energymin {_package_state()} -->")

    if 1 in sections or 2 in sections:
        progress("section 1: sampled geometry")
        s_rows, s_orders = sphere_study(S["geo_ns"])
        c_rows, c_orders = catenoid_study(S["geo_ns"])
        cyl = cylinder_study()
        out("\n## 1. Sampled geometry\n")
        out("Closed sphere, kappa sum H^2 A vs 4 pi kappa; H at the poles vs 1/R; max over nodes of |H R - 1|.\n")
        out(markdown(s_rows, ["spacing", "n", "energy_error", "pole_H_error", "max_H_error"],
                     {"energy_error": ".3e", "pole_H_error": ".3e", "max_H_error": ".3e"}))
        out("\nfitted orders: " + _fmt_orders(s_orders))
        out("\nCatenoid (H = 0 exactly): max |H| c over interior nodes and kappa sum H^2 A / (4 pi kappa).\n")
        out(markdown(c_rows, ["n", "max_Hc", "energy"], {"max_Hc": ".3e", "energy": ".3e"}))
        out("\nfitted orders: " + ", ".join(f"{k} {v:.2f}" for k, v in c_orders.items()))
        out(f"\nCylinder (tube nodes): energy relative error {cyl['energy_relative_error']:.2e}, "
            f"max |c1| R {cyl['max_c1_R']:.2e}, max |2 H R - 1| {cyl['H_error']:.2e}")
        if figdir is not None:
            figure_geometry(s_rows, c_rows, figdir / "geometry.png")

    if 2 in sections:
        progress("section 2: point force")
        pf_rows, pf_orders, pf_info = point_force_study(S["nodes"], S["force_ref"])
        out("\n## 2. The pole under a point force (0.1 pN)\n")
        out(markdown(pf_rows, ["distribution", "nodes", "z_pole", "z_error", "H_pole", "iterations", "converged"],
                     {"z_pole": ".6f", "z_error": ".2e", "H_pole": ".4e"}))
        out("\nfitted: " + _fmt_orders(pf_orders))
        out("\n" + ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in pf_info.items()))
        if figdir is not None:
            figure_point_force(pf_rows, pf_info, figdir / "point_force.png")

    if 3 in sections:
        progress("section 3: tether")
        t_rows, t_orders, t_info = tether_study(S["nodes"], S["tether_ref"])
        out("\n## 3a. Tether (pole height 3000 nm), uniform vs adaptive\n")
        out(markdown(t_rows, ["distribution", "nodes", "force", "force_error", "radius", "radius_error", "iterations", "converged"],
                     {"force": ".5f", "force_error": ".2e", "radius": ".4f", "radius_error": ".2e"}))
        out("\nfitted orders: " + _fmt_orders(t_orders))
        out("\n" + ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in t_info.items()))
        es_rows = edge_stress_study(S["edge_areas"], S["edge_nodes"], S["edge_height"])
        out("\n### Tether tension in a finite patch (pole height %g nm, %d nodes, adaptive)\n" % (S["edge_height"], S["edge_nodes"]))
        out(markdown(es_rows, ["area", "r_edge", "R_mid", "R_spread", "R_over_R0_m1", "F_over_f0_m1", "sigma_over_lambda0_m1", "edge_stress_over_lambda0", "converged"],
                     {"area": ".3g", "r_edge": ".1f", "R_mid": ".4f", "R_spread": ".1e", "R_over_R0_m1": ".3e", "F_over_f0_m1": ".3e",
                      "sigma_over_lambda0_m1": ".3e", "edge_stress_over_lambda0": ".3e"}))
        progress("section 3: bud")
        b_rows, b_orders, b_info = bud_study(S["nodes"], S["bud_ref"], S["coat_ref"])
        out("\n## 3b. Coat bud, uniform vs adaptive\n")
        out(markdown(b_rows, ["distribution", "nodes", "z_pole", "z_error", "bending", "bending_error", "total_error", "overhang", "iterations", "converged"],
                     {"z_pole": ".4f", "z_error": ".2e", "bending": ".4f", "bending_error": ".2e", "total_error": ".2e"}))
        out("\nfitted orders: " + _fmt_orders(b_orders))
        out("\n" + ", ".join(f"{k} = {v:.9g}" if isinstance(v, float) else f"{k} = {v}" for k, v in b_info.items()))
        if figdir is not None:
            figure_distribution(t_rows, b_rows, figdir / "distribution.png")
            figure_bud_nodes(200 if not args.quick else 80, figdir / "bud_nodes.png")

    if 4 in sections:
        progress("section 4: coat edge")
        widths = (None, 50265.0 / 200.0)
        co_rows, co_orders, co_refs = coat_study(S["coat_nodes"], S["coat_ref"], widths)
        out("\n## 4. Coat edge: cell-averaged C (package) vs point-sampled C vs exactly integrated (H - C)^2\n")
        out(markdown(co_rows, ["edge_width", "variant", "nodes", "z_pole", "z_error", "bending", "total", "total_error", "edge_cell_area", "variance_penalty", "iterations", "converged"],
                     {"edge_width": ".4g", "z_pole": ".4f", "z_error": ".2e", "bending": ".4f", "total": ".5f", "total_error": ".2e",
                      "edge_cell_area": ".0f", "variance_penalty": ".4f"}))
        out("\nfitted orders: " + "; ".join(f"width {w:g} {v}: " + ", ".join(f"{q} {o:.2f}" for q, o in d.items()) for (w, v), d in co_orders.items()))
        for w, ref in co_refs.items():
            out(f"\nreference, width {w:g} ({ref['nodes']} nodes, {ref['variant']}; edge cell {ref['edge_cell_area']:.0f} nm^2): "
                + "; ".join(f"{v}: z {d['z_pole']:.4f}, bending {d['bending']:.5f}, total {d['total']:.5f}" for v, d in ref["values"].items()))
        if figdir is not None:
            figure_coat(co_rows, figdir / "coat_edge.png")

    spectra, unknowns = None, None
    if 5 in sections:
        progress("section 5: conditioning")
        cd_rows, spectra = conditioning_study(S["cond_nodes"])
        out("\n## 5. Conditioning of the Hessian at the solution, L-BFGS iterations\n")
        out(markdown(cd_rows, ["scene", "distribution", "n", "lambda_min", "cond_raw", "cond_pre", "D_over_diag_min", "D_over_diag_max",
                               "cond_gn", "gtol", "iter_raw", "ok_raw", "sg_raw", "iter_pre", "ok_pre", "sg_pre", "iter_gn", "ok_gn", "sg_gn"],
                     {"lambda_min": ".3g", "cond_raw": ".3g", "cond_pre": ".3g", "D_over_diag_min": ".2f", "D_over_diag_max": ".2f",
                      "cond_gn": ".3g", "gtol": ".0e", "sg_pre": ".1e", "sg_raw": ".1e", "sg_gn": ".1e"}))
        pc_rows = preconditioner_study(S["cond_nodes"])
        out("\n### minimize(problem, x0, gtol, precondition=...) from the package's start (adaptive)\n")
        out(markdown(pc_rows, ["scene", "n", "gtol", "iter_diag", "restarts_diag", "ok_diag", "sg_diag", "dE_diag",
                               "kind_gn", "iter_gn", "restarts_gn", "ok_gn", "sg_gn", "dE_gn"],
                     {"gtol": ".0e", "sg_diag": ".1e", "sg_gn": ".1e", "dE_diag": ".1e", "dE_gn": ".1e"}))

    if 6 in sections:
        progress("section 6: unknowns")
        unknowns = unknowns_study(S["unknown_nodes"], S["unknown_maxiter"])
        out("\n## 6. Segment angles vs node coordinates (point force, adaptive)\n")
        for k, v in unknowns.items():
            if k != "spectra":
                out(f"- {k}: {v:.4g}" if isinstance(v, float) else f"- {k}: {v}")
    if figdir is not None and (spectra is not None or unknowns is not None):
        figure_spectra(spectra or {}, unknowns, figdir / "conditioning.png")

    if 7 in sections:
        progress("section 7: solver tolerance")
        tol_rows = tolerance_study(S["tol_nodes"], S["tol_nodes"])
        out("\n## 7. Solver tolerance (adaptive)\n")
        out(markdown(tol_rows, ["scene", "nodes", "gtol", "quantity", "value", "iterations", "pole_iterations", "converged", "message"],
                     {"gtol": ".0e", "value": ".6f"}))
    progress("done")


if __name__ == "__main__":
    main()
