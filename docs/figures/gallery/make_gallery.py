"""Draw the before/after gallery of docs/figures/gallery.md.

    # after (this checkout's energymin), from the repository root:
    python docs/figures/gallery/make_gallery.py --label after
    # before (the figures as main drew them at b3d5f65):
    mkdir -p /tmp/before_src && git archive b3d5f65 energymin | tar -x -C /tmp/before_src
    python docs/figures/gallery/make_gallery.py --label before --source /tmp/before_src

The runs (examples/bud, tether and bleb at 100 nodes, examples/wt_bud at 60, the two
small sweeps beside this script) are made once into --work with this checkout's
``energymin run`` / ``energymin sweep`` and reused; only the drawing comes from
--source.  PNGs at 100 dpi into docs/figures/gallery/<label>/; prints, per run, the bud's
width, the zoom's half-width (as --source chooses it), H at the pole and phi's range.
"""

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
RUNS = {"bud": ("examples/bud/bud.toml", 100), "tether": ("examples/tether/tether.toml", 100),
        "bleb": ("examples/bleb/bleb.toml", 100), "wt_bud": ("examples/wt_bud/wt_bud.toml", 60)}
SWEEPS = {"sweep_bud": HERE / "sweep_bud.toml", "sweep_kinetics": HERE / "sweep_kinetics.toml"}

DRAW = """
import sys
from pathlib import Path
import numpy as np
from energymin.output import plot
for folder in sys.argv[2:]:
    folder = Path(folder)
    if (folder / "sweep.csv").is_file():
        plot.plot_sweep(folder, dpi=100)
    else:
        plot.plot_run(folder, dpi=100)
        prof = plot.read_run_checked(folder).profile
        r, z, phi = prof["r"], prof["z"], prof["phi"][np.isfinite(prof["phi"])]
        half = plot.zoom_radius(prof)
        print(f"{folder.name}: bud width (largest r above z_max/2) {r[z > 0.5 * z.max()].max():.1f} nm,"
              f" z_max {z.max():.1f} nm, zoom half-width {'none' if half is None else format(half, '.1f')} nm,"
              f" H at the pole {prof['H'][0]:.4g} 1/nm"
              + (f", phi {phi.min():.3f}-{phi.max():.3f}" if phi.size else ""))
"""


def energymin(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-m", "energymin", *args], check=True, cwd=ROOT, env=env)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", required=True, help="before or after: the gallery folder written")
    ap.add_argument("--source", default=str(ROOT), help="folder holding the energymin package that draws")
    ap.add_argument("--work", default="/tmp/energymin_gallery", help="folder of the runs (made once)")
    args = ap.parse_args()
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    for name, (scene, nodes) in RUNS.items():
        if not (work / name / "summary.json").is_file():
            energymin("run", scene, "-o", str(work / name), "--nodes", str(nodes), "--quiet")
    for name, sweep in SWEEPS.items():
        if not (work / name / "sweep.csv").is_file():
            energymin("sweep", str(sweep), "-o", str(work / name), "--workers", "1", "--quiet")
    draw = work / args.label
    shutil.rmtree(draw, ignore_errors=True)
    for name in [*RUNS, *SWEEPS]:
        shutil.copytree(work / name, draw / name, ignore=shutil.ignore_patterns("*.png", "mesh*", "*.ply",
                                                                              "*.glb", "*.vtk"))
    folders = [str(draw / name) for name in [*RUNS, *SWEEPS]]
    env = dict(os.environ, PYTHONPATH=args.source)
    subprocess.run([sys.executable, "-c", DRAW, "-", *folders], check=True, env=env, cwd="/")
    out = HERE / args.label
    out.mkdir(exist_ok=True)
    for png in sorted(draw.glob("*/*.png")):
        shutil.copy(png, out / f"{png.parent.name}_{png.name}")



if __name__ == "__main__":
    main()
