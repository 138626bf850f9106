"""A pressure bleb held by linkers, at the linker steady state.

    python examples/bleb/bleb.py [--nodes N] [-o OUTDIR]

Prints the bleb height, phi at the pole and far away, the fixed-point
iteration count, and checks phi = phi_eq(z) on the final shape.
"""

import argparse
from pathlib import Path

import numpy

from energymin.physics import closed_forms
from energymin.solvers.equilibrium import solve
from energymin.app.run import write_and_plot
from energymin.scene import load_scene, with_changes
from energymin.physics.units import KBT

SCENE = Path(__file__).with_name("bleb.toml")


def run(nodes=None, outdir=None):
    """Solve the bleb scene; return (equilibrium, dict of results)."""
    scene = load_scene(SCENE)
    if nodes is not None:
        scene = with_changes(scene, {"mesh.nodes": nodes})
    eq = solve(scene)
    lk = scene.linkers
    steady = closed_forms.phi_eq(eq.profile.z, lk.stiffness, lk.bond_length, lk.zeta, KBT)
    report = {
        "pole_height": eq.pole_height,
        "phi_pole": float(eq.phi[0]),
        "phi_far": float(eq.phi[-1]),
        "phi_unbound_value": 1.0 / (1.0 + lk.zeta),
        "fixed_point_error": float(numpy.max(numpy.abs(eq.phi - steady))),
        "linker_iterations": eq.linker_iterations,
    }
    if outdir is not None:
        write_and_plot(eq, outdir, overwrite=True)  # the example's own folder; never a user's
    return eq, report


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int)
    ap.add_argument("-o", "--output", default="bleb_out")
    args = ap.parse_args()
    eq, rep = run(args.nodes, args.output)
    print(f"converged: {eq.converged} ({eq.nodes} nodes, {eq.wall_time_s:.2f} s)")
    for key, value in rep.items():
        print(f"{key:20s} {value:.6g}")
