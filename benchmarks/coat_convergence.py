"""Convergence with nodes on coat buds, against an independent solve_bvp.

For each coat bud (the cross-validation buds of benchmarks/cross_validation.py
and the bench's bud, examples/bud), solve with energymin at each node count
with a tight gtol, and compare energy, pole height and neck radius with the
BVP (energymin.verify.bvp, tight tol, started from the finest energymin
shape).  Prints, per scene, the signed relative errors, the observed orders
log2(e_n / e_2n) and the arclength of the segment that holds the coat edge
(relative to the patch's arclength S), and whether the errors fall
monotonically.

    nice -n 10 python benchmarks/coat_convergence.py [--scenes bud_0.013,bud_0.015] [--nodes 100,200,400,800,1600] [--gtol 1e-9] [--tol 1e-8]
    nice -n 10 python benchmarks/coat_convergence.py --presets [--tol 1e-8]

``--presets`` instead solves the bench's bud at each ``--accuracy`` preset
(energymin.scene.accuracy) and prints its errors against the BVP.
"""

import argparse
import datetime
import subprocess
import sys
import time
from pathlib import Path

import numpy

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cross_validation import scene_of  # noqa: E402
from energymin.scene import accuracy, scene_from_dict, with_changes  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.verify.bvp import solve_scene  # noqa: E402

DEFAULT_SCENES = "bud_0.005,bud_0.010,bud_0.013,bud_0.015,bud_0.016,bud_sharp"

#: Buds beyond benchmarks/cross_validation.py: the bench's bud with the lab's
#: solve_bvp coat edge (2 pi R^2 / g, R = 20 nm, g = 20: 125.7 nm^2, a 20th of
#: the default area/20), docs/physics.md.
EXTRA = {
    "bud_sharp": {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
                  "curvature": {"value": 0.013, "area": 50265.0, "edge_width": 125.66}},
}


def scene_named(name):
    """A scene of :data:`EXTRA` or of benchmarks/cross_validation.py."""
    if name in EXTRA:
        return scene_from_dict(EXTRA[name], source=f"benchmarks/coat_convergence.py:{name}")
    return scene_of(name)


def edge_cell(eq, scene):
    """Arclength of the segment holding the coat edge a = a_coat, over S."""
    p = eq.profile
    a, s = numpy.asarray(p.a_node), numpy.asarray(p.s)
    i = int(numpy.clip(numpy.searchsorted(a, scene.curvature.area) - 1, 0, s.size - 2))
    return (s[i + 1] - s[i]) / s[-1]


def measure(scene, nodes, gtol):
    sc = with_changes(scene, {"mesh.nodes": int(nodes), "solver.gtol": gtol})
    t0 = time.perf_counter()
    eq = solve(sc)
    return {"nodes": nodes, "energy": float(eq.energy["total"]), "pole": float(eq.pole_height), "neck": eq.neck_radius,
            "edge_cell": edge_cell(eq, sc), "converged": eq.converged, "wall": time.perf_counter() - t0, "eq": eq}


def orders(errors):
    e = numpy.abs(numpy.asarray(errors, float))
    with numpy.errstate(divide="ignore", invalid="ignore"):
        return numpy.log2(e[:-1] / e[1:])


def monotone(errors):
    e = numpy.abs(numpy.asarray(errors, float))
    return bool(numpy.all(e[1:] < e[:-1]))


def study(name, nodes, gtol, tol):
    scene = scene_named(name)
    rows = [measure(scene, n, gtol) for n in nodes]
    t0 = time.perf_counter()
    ref = solve_scene(with_changes(scene, {"mesh.nodes": nodes[-1]}), tol=tol, eq=rows[-1]["eq"])
    ref_vals = {"energy": float(ref.energy["total"]),
                "pole": float(ref.pole_height), "neck": ref.neck_radius}
    print(f"\n### {name}: BVP (tol {tol:g}, mesh {ref.mesh_nodes}, {time.perf_counter() - t0:.1f} s): "
          f"energy {ref_vals['energy']:.8g} pN nm, pole height {ref_vals['pole']:.8g} nm, "
          f"neck {ref_vals['neck']} nm\n")
    keys = [k for k in ("energy", "pole", "neck") if ref_vals[k] is not None]
    err = {k: [r[k] / ref_vals[k] - 1.0 if r[k] is not None else numpy.nan for r in rows] for k in keys}
    cells = [r["edge_cell"] for r in rows]
    print("| nodes | " + " | ".join(f"{k} error | order" for k in keys) + " | coat-edge cell / S | order | converged | wall (s) |")
    print("|---" * (2 * len(keys) + 5) + "|")
    for i, r in enumerate(rows):
        cols = []
        for k in keys:
            o = orders(err[k])[i - 1] if i else numpy.nan
            cols += [f"{err[k][i]:+.2e}", "" if i == 0 else f"{o:.2f}"]
        oc = orders(cells)[i - 1] if i else numpy.nan
        cols += [f"{cells[i]:.2e}", "" if i == 0 else f"{oc:.2f}", "yes" if r["converged"] else "NO", f"{r['wall']:.1f}"]
        print(f"| {r['nodes']} | " + " | ".join(cols) + " |")
    print("\nmonotone: " + ", ".join(f"{k} {'yes' if monotone(err[k]) else 'NO'}" for k in keys))
    return err


def presets(tol):
    """The bench's bud (examples/bud) at each --accuracy preset against the BVP."""
    scene = scene_named("bud_0.013")
    fine = with_changes(scene, {"mesh.nodes": 1600, "solver.gtol": 1e-9})
    ref = solve_scene(fine, tol=tol, eq=solve(fine))
    print(f"\nBVP (tol {tol:g}): energy {ref.energy['total']:.8g} pN nm, pole height {ref.pole_height:.8g} nm\n")
    print("| preset | nodes | gtol | energy error | pole error | iterations | converged |")
    print("|---|---|---|---|---|---|---|")
    for target in sorted(accuracy.PRESETS, reverse=True):
        sc = accuracy.apply(scene, target)
        eq = solve(sc)
        print(f"| {target:g} | {sc.mesh.nodes} | {sc.solver.gtol:g} | {eq.energy['total'] / ref.energy['total'] - 1:+.3e} "
              f"| {eq.pole_height / ref.pole_height - 1:+.3e} | {eq.iterations} | {'yes' if eq.converged else 'NO'} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default=DEFAULT_SCENES)
    ap.add_argument("--nodes", default="100,200,400,800,1600")
    ap.add_argument("--gtol", type=float, default=1e-9)
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--presets", action="store_true", help="the bud at the --accuracy presets")
    args = ap.parse_args(argv)
    nodes = [int(v) for v in args.nodes.split(",")]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).parent).stdout.strip()
    print(f"# {' '.join(['python benchmarks/coat_convergence.py'] + (argv if argv is not None else sys.argv[1:]))}")
    print(f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, commit {commit}")
    if args.presets:
        presets(args.tol)
        return
    for name in args.scenes.split(","):
        study(name, nodes, args.gtol, args.tol)


if __name__ == "__main__":
    main()
