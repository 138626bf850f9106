"""Why the 3 um tether's mean tube radius sits 1.1e-3 above R0: the end modes.

    nice -n 10 python benchmarks/tether_tube.py [--nodes 200,400,800,1600]

For the tether of tests/test_closed_forms.py (kappa 370.26 pN nm, lambda0
0.01 pN/nm, patch 4e7 nm^2, pole held at h; the tether start's graded node
family, ``mesh.distribution = "uniform"``, solver.gtol 1e-7) at h = 3000 and
6000 nm, under both edge conditions, for each node count: the holding force
against f0 = 2 pi sqrt(kappa lambda0), and the mean, min and max of r over
the window 0.4 h < z < 0.6 h against R0 = sqrt(kappa / (4 lambda0)).  Then,
for the paper condition, one BVP (``energymin bvp``, tol 1e-7) from the
largest minimiser solution: the same numbers from an independent method, and
the extrema of r along the tube against the closed-form end mode
(docs/model.md, "The tube and its end modes"): spacing pi sqrt(2) R0,
amplitude ratio e^-pi between successive extrema.  Finally the 3 um paper
solve at the largest node count with the edge root find's tolerance
tightened from 1e-9 to 1e-13 (its effect on the window mean).

docs/model.md quotes its output.
"""

import argparse
import sys
from pathlib import Path

import numpy

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from energymin.physics import closed_forms  # noqa: E402
from energymin.verify import bvp  # noqa: E402
from energymin.solvers import edge as edge_module  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.scene import scene_from_dict  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_closed_forms import KAPPA, LAM, tube_extrema, tube_window  # noqa: E402

R0 = closed_forms.tether_radius(KAPPA, LAM)
F0 = closed_forms.tether_force(KAPPA, LAM)


def tether_scene(height, nodes, edge):
    return scene_from_dict({"membrane": {"kappa": KAPPA, "tension": LAM, "edge": edge},
                            "pole": {"height": height}, "solver": {"gtol": 1e-7},
                            "mesh": {"nodes": nodes, "distribution": "uniform"}})


def window(r, z, height):
    d = r[tube_window(z, height)] / R0 - 1.0
    return f"mean {d.mean():+.3e}, min {d.min():+.3e}, max {d.max():+.3e}"


def extrema(s, r, z):
    z_ext, d = tube_extrema(s, r, z)
    lines = [f"    z {zz:7.1f} nm  r/R0 - 1 {dd:+.3e}" for zz, dd in zip(z_ext, d)]
    spacing = numpy.abs(numpy.diff(z_ext)) / (numpy.pi * numpy.sqrt(2.0) * R0)
    ratio = -d[1:] / d[:-1] / numpy.exp(-numpy.pi)
    lines.append("    spacing / (pi sqrt2 R0): " + " ".join(f"{v:.4f}" for v in spacing))
    lines.append("    delta[k+1] / delta[k] / (-e^-pi), pole first (e^(2 pi) = 535 on the foot's side, where the mode grows toward the pole): "
                 + " ".join(f"{v:.4g}" for v in ratio))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", default="200,400,800,1600")
    args = ap.parse_args(argv)
    nodes = [int(n) for n in args.nodes.split(",")]
    print(f"R0 = {R0:.6f} nm, f0 = {F0:.6f} pN, end-mode decay length sqrt(2) R0 = {numpy.sqrt(2) * R0:.2f} nm")
    for height in (3000.0, 6000.0):
        for edge in ("paper", "frame"):
            for n in nodes:
                eq = solve(tether_scene(height, n, edge))
                p = eq.profile
                print(f"h {height:g} {edge} {n}: converged {eq.converged}, f/f0 - 1 {eq.pole_force / F0 - 1:+.3e},"
                      f" window {window(p.r, p.z, height)}", flush=True)
            if edge == "paper":
                res = bvp.solve_scene(eq.scene, tol=1e-7, eq=eq)
                s, r, z, _ = res.dense(200001)
                print(f"h {height:g} paper BVP (mesh {res.mesh_nodes}, converged {res.converged}):"
                      f" f/f0 - 1 {res.pole_force / F0 - 1:+.3e}, lambda(S)/lambda0 - 1"
                      f" {res.edge_tension / LAM - 1:+.1e}, window {window(r, z, height)}")
                print("  extrema of r, BVP:\n" + extrema(s, r, z))
                print(f"  extrema of r, minimiser at {nodes[-1]} nodes:\n" + extrema(p.s, p.r, p.z), flush=True)
    tol = edge_module.EDGE_TOL
    edge_module.EDGE_TOL = 1e-13
    try:
        eq = solve(tether_scene(3000.0, nodes[-1], "paper"))
    finally:
        edge_module.EDGE_TOL = tol
    print(f"h 3000 paper {nodes[-1]}, EDGE_TOL 1e-13: f/f0 - 1 {eq.pole_force / F0 - 1:+.3e},"
          f" window {window(eq.profile.r, eq.profile.z, 3000.0)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
