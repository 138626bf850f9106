"""PS kinetics drive a bud against linkers: the seed's Fig. 4 scene (WT, zeta = 0.1).

    python examples/wt_bud/wt_bud.py [--nodes N] [--step DT] [-o OUTDIR]

Runs 16 minutes of quasi-static kinetics (PS flipping raises C on the coat;
Bell's law lets the linkers go where the bud rises), prints when the first
overhang and the pinch-off happen, writes the output folder and its figures.
"""

import argparse
from pathlib import Path

from energymin.scene import load_scene, with_changes
from energymin.app.simulate import run_kinetics

SCENE = Path(__file__).with_name("wt_bud.toml")


def run(nodes=None, outdir="wt_bud_out", step=None):
    """Run the scene; return (Run, summary dict)."""
    scene = load_scene(SCENE)
    changes = {}
    if nodes is not None:
        changes["mesh.nodes"] = nodes
    if step is not None:
        changes["time.step"] = step
    if changes:
        scene = with_changes(scene, changes)
    run_, summary = run_kinetics(scene, outdir, progress=False, overwrite=True)  # its own folder only
    from energymin.output.plot import plot_run

    plot_run(outdir)
    return run_, summary


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int)
    ap.add_argument("--step", type=float)
    ap.add_argument("-o", "--output", default="wt_bud_out")
    args = ap.parse_args()
    run_, summary = run(args.nodes, args.output, args.step)
    ev, k = summary["events"], summary["kinetics"]
    print(f"{k['steps']} steps, {k['wall_time_s']:.1f} s, {k['iterations_total']} iterations")
    print(f"first overhang at t = {ev['first_overhang_t']} s; {ev['stop_reason']}")
