"""A tether pulled to a prescribed height: radius and force against the closed forms.

    python examples/tether/tether.py [--nodes N] [-o OUTDIR]

Prints the tube radius and the holding force beside sqrt(kappa/(4 lambda))
and 2 pi sqrt(kappa lambda), writes the output folder and its figures.
"""

import argparse
from pathlib import Path

from energymin.physics import closed_forms
from energymin.verify.reference_problems import tube_radius
from energymin.solvers.equilibrium import solve
from energymin.app.run import write_and_plot
from energymin.scene import load_scene, with_changes

SCENE = Path(__file__).with_name("tether.toml")


def run(nodes=None, outdir=None):
    """Solve the tether scene; return (equilibrium, dict of comparisons)."""
    scene = load_scene(SCENE)
    if nodes is not None:
        scene = with_changes(scene, {"mesh.nodes": nodes})
    eq = solve(scene)
    m = scene.membrane
    report = {
        "tube_radius": tube_radius(eq),
        "tube_radius_exact": float(closed_forms.tether_radius(m.kappa, m.tension)),
        "pole_force": eq.pole_force,
        "pole_force_exact": float(closed_forms.tether_force(m.kappa, m.tension)),
    }
    if outdir is not None:
        write_and_plot(eq, outdir, overwrite=True)  # the example's own folder; never a user's
    return eq, report


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int)
    ap.add_argument("-o", "--output", default="tether_out")
    args = ap.parse_args()
    eq, rep = run(args.nodes, args.output)
    print(f"converged: {eq.converged} ({eq.nodes} nodes, {eq.wall_time_s:.2f} s)")
    print(f"tube radius {rep['tube_radius']:.3f} nm, closed form {rep['tube_radius_exact']:.3f} nm")
    print(f"pole force  {rep['pole_force']:.4f} pN, closed form {rep['pole_force_exact']:.4f} pN")
