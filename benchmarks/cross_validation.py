"""Cross-validation of energymin against the shape equations (energymin.verify.bvp).

For each static scene: solve it with energymin (the scene's own mesh.nodes,
or --nodes), solve the shape equations with scipy's solve_bvp from that
shape, and print a markdown table of the agreement: pole height, largest
normal distance between the profiles relative to z_max, energy (energymin's
discrete energy against the BVP's by quadrature), pole force, wall times,
the BVP's mesh size and residual.

    nice -n 10 python benchmarks/cross_validation.py [--nodes 200,800] [--tol 1e-6] [--edge paper|frame] [--markdown FILE]
    nice -n 10 python benchmarks/cross_validation.py --order [--nodes 100,200,400,800,1600] [--tol 1e-8]

The table in docs/cross-validation.md comes from this script; it prints the
command, the date and the commit on its first lines.
"""

import argparse
import datetime
import subprocess
import sys
import time
from pathlib import Path

import numpy

from energymin.physics import closed_forms
from energymin.verify.bvp import solve_scene
from energymin.solvers.equilibrium import solve
from energymin.scene import load_scene, scene_from_dict, with_changes

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
KAPPA = 370.26
F0 = closed_forms.tether_force(KAPPA, 0.01)


def _bud(c):
    return {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
            "curvature": {"value": c, "area": 50265.0}}


#: name -> (description, scene dict or example path)
SCENES = {
    "tether_3um": ("examples/tether: pole held at 3000 nm, lambda0 0.01, A 4e7", EXAMPLES / "tether" / "tether.toml"),
    "tether_1um": ("pole held at 1000 nm, lambda0 0.01, A 1e7",
                   {"membrane": {"kappa": KAPPA, "tension": 0.01, "area": 1.0e7}, "pole": {"height": 1000.0}}),
    "force_0.8f0": ("point force 0.8 f0 = 9.67 pN, lambda0 0.01, A 1e7",
                    {"membrane": {"kappa": KAPPA, "tension": 0.01, "area": 1.0e7}, "force": {"value": 0.8 * F0}}),
    "small_force": ("point force 0.05 pN, lambda0 0.001, A 4e6",
                    {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6}, "force": {"value": 0.05}}),
    "pressure": ("pressure 1e-6 pN/nm^2, lambda0 0.001, A 4e6",
                 {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6}, "pressure": {"value": 1.0e-6}}),
    "bleb_linkers": ("examples/bleb: pressure 5e-5 against linkers (steady state)", EXAMPLES / "bleb" / "bleb.toml"),
    "force_linkers": ("point force 5 pN against linkers (rho 4e-4, k_lin 0.1, steady state), lambda0 0.001, A 4e6",
                      {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6}, "force": {"value": 5.0},
                       "linkers": {"stiffness": 0.1}}),
    "bud_0.005": ("coat 50265 nm^2, C 0.005 1/nm, lambda0 0.001, A 4e7", _bud(0.005)),
    "bud_0.010": ("coat 50265 nm^2, C 0.010 1/nm", _bud(0.010)),
    "bud_0.013": ("examples/bud: coat 50265 nm^2, C 0.013 1/nm", EXAMPLES / "bud" / "bud.toml"),
    "bud_0.015": ("coat 50265 nm^2, C 0.015 1/nm (neck about 13 nm)", _bud(0.015)),
    "bud_0.016": ("coat 50265 nm^2, C 0.016 1/nm (neck about 1.4 nm)", _bud(0.016)),
}


#: The edge-condition study (--order): scenes whose patch edge stays bent, so
#: that "paper" and "frame" differ.  The example bleb's sparse layer (rho 1e-6)
#: holds a bleb under "frame" only; at rho 2e-6 both conditions have one.
ORDER_SCENES = {
    "bleb_2e-6": ("pressure 5e-5 against linkers rho 2e-6 (steady state), lambda0 0.001, A 4e6",
                  {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6}, "pressure": {"value": 5.0e-5},
                   "linkers": {"stiffness": 0.1, "density": 2.0e-6, "bond_length": 0.5, "zeta": 0.01}}),
    "bud_small": ("coat 50265 nm^2, C 0.013 1/nm, lambda0 0.001, on a patch of A 3e5 (flat radius 309 nm)",
                  {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 3.0e5},
                   "curvature": {"value": 0.013, "area": 50265.0}}),
    "tether_1um": SCENES["tether_1um"],
}


def scene_of(name):
    """The scene called ``name`` in :data:`SCENES` or :data:`ORDER_SCENES`."""
    src = (SCENES.get(name) or ORDER_SCENES[name])[1]
    if isinstance(src, Path):
        return load_scene(src)
    return scene_from_dict(dict(src, name=name))


def _max_normal_distance(ra, za, rb, zb):
    from energymin.verify.distance import max_normal_distance

    return max_normal_distance(ra, za, rb, zb)


def _rel(a, b):
    return abs(a / b - 1.0) if b else float("nan")


def compare_one(scene, tol):
    """energymin and the BVP on one scene (the scene's edge condition); a dict of the table's numbers."""
    t0 = time.perf_counter()
    eq = solve(scene)
    t_em = time.perf_counter() - t0
    res = solve_scene(scene, eq=eq, tol=tol, edge=scene.membrane.edge)
    zmax = max(eq.z_max, res.z_max)
    return {
        "nodes": eq.nodes,
        "gtol": scene.solver.gtol,
        "em_converged": eq.converged,
        "bvp_converged": res.converged,
        "z_em": eq.pole_height,
        "z_bvp": res.pole_height,
        "z_rel": _rel(eq.pole_height, res.pole_height),
        "dist_rel": _max_normal_distance(res.r, res.z, eq.profile.r, eq.profile.z) / zmax,
        "e_em": eq.energy["total"],
        "e_bvp": res.energy["total"],
        "e_rel": _rel(eq.energy["total"], res.energy["total"]),
        "f_em": eq.pole_force,
        "f_bvp": res.pole_force,
        "neck_em": eq.neck_radius,
        "neck_bvp": res.neck_radius,
        "t_em": t_em,
        "t_bvp": res.wall_time_s,
        "mesh": res.mesh_nodes,
        "residual": res.residual,
        "edge_tension": res.edge_tension,
        "hamiltonian": res.hamiltonian,
        "lambda0": scene.membrane.tension,
    }


def _g(x, fmt=".7g"):
    return "" if x is None else format(x, fmt)


def table(rows):
    """The markdown agreement table."""
    head = ("| scene | nodes (gtol) | pole height energymin (nm) | pole height BVP (nm) | rel. diff | max normal dist / z_max "
            "| energy energymin (pN nm) | energy BVP (pN nm) | rel. diff | pole force energymin / BVP (pN) "
            "| wall energymin (s) | wall BVP (s) | BVP mesh | BVP residual | converged (em, BVP) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for name, r in rows:
        force = "" if r["f_em"] is None else f"{r['f_em']:.6g} / {r['f_bvp']:.6g}"
        lines.append(
            f"| {name} | {r['nodes']} ({r['gtol']:g}) | {_g(r['z_em'])} | {_g(r['z_bvp'])} | {r['z_rel']:.1e} | {r['dist_rel']:.1e} "
            f"| {_g(r['e_em'])} | {_g(r['e_bvp'])} | {r['e_rel']:.1e} | {force} | {r['t_em']:.2f} | {r['t_bvp']:.2f} "
            f"| {r['mesh']} | {r['residual']:.1e} | {'yes' if r['em_converged'] else 'NO'}, "
            f"{'yes' if r['bvp_converged'] else 'NO'} |"
        )
    return "\n".join(lines)


def self_check(scene, variants=((1e-6, 1e-3), (1e-8, 1e-3), (1e-8, 3e-4))):
    """The BVP against itself: tolerance and pole offset varied, from one energymin guess.

    Returns
    -------
    list of dict
        Per (tol, pole offset / ell): pole height, energy, pole force, mesh
        size, converged, and the relative differences from the first variant.
    """
    eq = solve(scene)
    out = []
    for tol, offset in variants:
        res = solve_scene(scene, eq=eq, tol=tol, pole_offset=offset)
        out.append({"tol": tol, "offset": offset, "z": res.pole_height, "e": res.energy["total"],
                    "f": res.pole_force, "mesh": res.mesh_nodes, "converged": res.converged,
                    "offset_nm": offset * res.model.ell})
    for r in out:
        r["z_rel"] = _rel(r["z"], out[0]["z"])
        r["e_rel"] = _rel(r["e"], out[0]["e"])
    return out


def self_table(rows):
    """Markdown table of :func:`self_check` results."""
    lines = ["| scene | BVP tol | pole offset (nm) | pole height (nm) | rel. diff | energy (pN nm) | rel. diff "
             "| BVP mesh | converged |", "|---|---|---|---|---|---|---|---|---|"]
    for name, variants in rows:
        for r in variants:
            lines.append(f"| {name} | {r['tol']:g} | {r['offset_nm']:.3g} | {r['z']:.10g} | {r['z_rel']:.1e} "
                         f"| {r['e']:.10g} | {r['e_rel']:.1e} | {r['mesh']} | {'yes' if r['converged'] else 'NO'} |")
    return "\n".join(lines)


def order_study(scene, node_counts, gtol, tol):
    """energymin at each node count against one BVP reference, for the scene's edge condition.

    The reference is solve_bvp (tolerance ``tol``) from the finest energymin
    solution (with linkers, its phi(a) is the bound fraction the BVP uses).

    Returns
    -------
    rows : list of dict
        Per node count: pole height and its relative difference, the
        symmetric normal distance over z_max, the energy difference, edge
        iterations, wall time, converged; and the observed orders
        log(e_prev / e) / log(n / n_prev) of both differences.
    reference : BvpResult
    """
    eqs = []
    for n in node_counts:
        sc = with_changes(scene, {"mesh.nodes": n, "solver.gtol": gtol})
        t0 = time.perf_counter()
        eqs.append((n, solve(sc), time.perf_counter() - t0))
    ref = solve_scene(with_changes(scene, {"mesh.nodes": node_counts[-1], "solver.gtol": gtol}), eq=eqs[-1][1],
                      tol=tol, edge=scene.membrane.edge)
    rows = []
    for n, eq, wall in eqs:
        zmax = max(eq.z_max, ref.z_max)
        rows.append({
            "nodes": n, "pole_height": eq.pole_height, "z_rel": _rel(eq.pole_height, ref.pole_height),
            "dist_rel": _max_normal_distance(ref.r, ref.z, eq.profile.r, eq.profile.z) / zmax,
            "e_rel": _rel(eq.energy["total"], ref.energy["total"]), "pole_force": eq.pole_force,
            "edge_iterations": eq.edge_iterations, "wall": wall, "converged": eq.converged,
        })
    for prev, r in zip(rows[:-1], rows[1:]):
        for key in ("z_rel", "dist_rel"):
            ratio = numpy.log(r["nodes"] / prev["nodes"])
            r[key + "_order"] = float(numpy.log(prev[key] / r[key]) / ratio) if r[key] > 0 and prev[key] > 0 else None
    return rows, ref


def order_table(results):
    """Markdown table of :func:`order_study` results: (scene, edge, rows, reference) tuples."""
    lines = ["| scene | edge | nodes | pole height (nm) | rel. diff | order | max normal dist / z_max | order "
             "| energy rel. diff | edge iterations | wall (s) | converged |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, edge, rows, ref in results:
        for r in rows:
            zo = r.get("z_rel_order")
            do = r.get("dist_rel_order")
            lines.append(
                f"| {name} | {edge} | {r['nodes']} | {r['pole_height']:.8g} | {r['z_rel']:.1e} "
                f"| {'' if zo is None else format(zo, '.2f')} | {r['dist_rel']:.1e} "
                f"| {'' if do is None else format(do, '.2f')} | {r['e_rel']:.1e} "
                f"| {'' if r['edge_iterations'] is None else r['edge_iterations']} | {r['wall']:.2f} "
                f"| {'yes' if r['converged'] else 'NO'} |")
        lines.append(
            f"| {name} | {edge} | BVP | {ref.pole_height:.8g} | | | | | | | {ref.wall_time_s:.2f} "
            f"| {'yes' if ref.converged else 'NO'} (mesh {ref.mesh_nodes}, lambda(S)/lambda0 "
            f"{ref.edge_tension / ref.scene.membrane.tension:.6g}) |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", help="energymin node counts (comma-separated; default: each scene's mesh.nodes)")
    ap.add_argument("--tol", type=float, default=1e-6, help="solve_bvp tolerance (default 1e-6)")
    ap.add_argument("--gtol", type=float, help="override solver.gtol of the energymin solves (default: the scene's)")
    ap.add_argument("--scenes", help=f"comma-separated subset of {','.join(SCENES)}")
    ap.add_argument("--self-check", action="store_true",
                    help="instead: the BVP against itself (tol 1e-6 / 1e-8, pole offset 1e-3 / 3e-4 ell)")
    ap.add_argument("--edge", help="edge condition(s) of the scenes and the BVP, comma-separated: paper, frame "
                    "(default: each scene's own; --order: paper,frame)")
    ap.add_argument("--order", action="store_true",
                    help="instead: the edge-condition study, energymin at --nodes (default 100,200,400,800,1600) "
                    f"against one BVP reference per scene and edge condition, on {','.join(ORDER_SCENES)}")
    ap.add_argument("--markdown", help="also write the output to this file")
    args = ap.parse_args(argv)
    edges = [e.strip() for e in args.edge.split(",")] if args.edge else [None]
    if args.order:
        names = [s.strip() for s in args.scenes.split(",")] if args.scenes else list(ORDER_SCENES)
    else:
        names = [s.strip() for s in args.scenes.split(",")] if args.scenes else list(SCENES)
    node_counts = [int(n) for n in args.nodes.split(",")] if args.nodes else [None]
    try:
        commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain"], capture_output=True, text=True,
                               check=True).stdout.strip()
        commit += " (with uncommitted changes)" if dirty else ""
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    out = [
        f"command: python benchmarks/cross_validation.py {' '.join(argv if argv is not None else sys.argv[1:])}".rstrip(),
        f"date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; commit {commit}",
        "",
    ]
    print("\n".join(out), flush=True)
    if args.order:
        counts = [int(n) for n in args.nodes.split(",")] if args.nodes else [100, 200, 400, 800, 1600]
        gtol = args.gtol if args.gtol is not None else 1e-9
        results = []
        for name in names:
            for edge in (edges if edges != [None] else ["paper", "frame"]):
                scene = with_changes(scene_of(name), {"membrane.edge": edge})
                rows, ref = order_study(scene, counts, gtol, args.tol)
                results.append((name, edge, rows, ref))
                print(f"  {name} {edge}: " + ", ".join(f"{r['nodes']}: {r['z_rel']:.1e}/{r['dist_rel']:.1e}"
                                                      for r in rows), file=sys.stderr, flush=True)
        text = order_table(results)
        print(text)
        if args.markdown:
            Path(args.markdown).write_text("\n".join(out) + "\n" + text + "\n")
        return 0 if all(r["converged"] for _, _, rows, ref in results for r in rows) and all(
            ref.converged for *_, ref in results) else 1
    if args.self_check:
        rows = []
        for name in names:
            scene = scene_of(name)
            if node_counts[0] is not None:
                scene = with_changes(scene, {"mesh.nodes": node_counts[0]})
            rows.append((name, self_check(scene)))
            print(f"  {name} done", file=sys.stderr, flush=True)
        text = self_table(rows)
        print(text)
        if args.markdown:
            Path(args.markdown).write_text("\n".join(out) + "\n" + text + "\n")
        return 0 if all(r["converged"] for _, v in rows for r in v) else 1
    rows = []
    for n in node_counts:
        for name in names:
            scene = scene_of(name)
            if n is not None:
                scene = with_changes(scene, {"mesh.nodes": n})
            if edges != [None]:
                scene = with_changes(scene, {"membrane.edge": edges[0]})
            if args.gtol is not None:
                scene = with_changes(scene, {"solver.gtol": args.gtol})
            r = compare_one(scene, args.tol)
            rows.append((name, r))
            print(f"  {name} {r['nodes']}: z {r['z_rel']:.1e}, dist {r['dist_rel']:.1e}, E {r['e_rel']:.1e}, "
                  f"lambda(S)/lambda0 {r['edge_tension'] / r['lambda0']:.6g}, neck {r['neck_em']} / {r['neck_bvp']}",
                  file=sys.stderr, flush=True)
    text = table(rows)
    edge = "\n".join(
        f"- {name} ({r['nodes']} nodes): lambda(S) = {r['edge_tension']:.8g} pN/nm, "
        f"lambda(S)/lambda0 - 1 = {r['edge_tension'] / r['lambda0'] - 1:.3e}; max |Ham| {r['hamiltonian']:.1e} kappa/ell"
        + (f"; neck radius energymin {r['neck_em']:.4g} nm, BVP {r['neck_bvp']:.4g} nm" if r["neck_bvp"] else "")
        for name, r in rows
    )
    print(text)
    print()
    print(edge)
    if args.markdown:
        Path(args.markdown).write_text("\n".join(out) + "\n" + text + "\n\n" + edge + "\n")
    ok = all(r["bvp_converged"] and r["em_converged"] for _, r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
