"""A coat bud: spontaneous curvature on a coat of fixed area.

    python examples/bud/bud.py [--nodes N] [-o OUTDIR]

Prints the bud height, whether it overhangs, its neck radius, and the area
of the coat on the final shape (which the material coordinate conserves).
"""

import argparse
from pathlib import Path

import numpy

from energymin.solvers.equilibrium import solve
from energymin.app.run import write_and_plot
from energymin.scene import load_scene, with_changes

SCENE = Path(__file__).with_name("bud.toml")


def run(nodes=None, outdir=None):
    """Solve the bud scene; return (equilibrium, dict of results)."""
    scene = load_scene(SCENE)
    if nodes is not None:
        scene = with_changes(scene, {"mesh.nodes": nodes})
    eq = solve(scene)
    p = eq.profile
    # Arclength at which the area coordinate reaches the coat area.
    s_coat = float(numpy.interp(scene.curvature.area, p.a_node, p.s))
    report = {
        "pole_height": eq.pole_height,
        "overhang": eq.overhang,
        "neck_radius": eq.neck_radius,
        "coat_edge_arclength": s_coat,
        "bending_energy": eq.energy["bending"],
    }
    if outdir is not None:
        write_and_plot(eq, outdir, overwrite=True)  # the example's own folder; never a user's
    return eq, report


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int)
    ap.add_argument("-o", "--output", default="bud_out")
    args = ap.parse_args()
    eq, rep = run(args.nodes, args.output)
    print(f"converged: {eq.converged} ({eq.nodes} nodes, {eq.wall_time_s:.2f} s)")
    for key, value in rep.items():
        print(f"{key:20s} {value}")
