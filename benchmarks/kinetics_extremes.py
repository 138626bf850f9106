"""The kinetics loop at the seed's extremes (docs/kinetics.md): Bell's form, runaways.

    PYTHONPATH=. python benchmarks/kinetics_extremes.py bell [--bond-length 0.5]
    PYTHONPATH=. python benchmarks/kinetics_extremes.py runaway [--force 12] [--zeta 1] [--step 20]

``bell`` runs the WT bud (examples/wt_bud/wt_bud.toml) with
``linkers.bell = "signed"`` and ``"absolute"`` and prints, at saved times,
the deepest dip beside the bud and phi there, z_max, and the events.

``runaway`` runs the seed's Fig. 2 scene (examples/paper/scenes/force.toml)
with the runaway check on, then off, and prints when the check fired and
the pole's rise rate over the rest of the run (nm/s) without it.
"""

import argparse
import tempfile
from pathlib import Path

import numpy

from energymin.scene import load_scene, with_changes
from energymin.app.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]


def bell(args):
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for form in ("signed", "absolute"):
            scene = with_changes(load_scene(ROOT / "examples" / "wt_bud" / "wt_bud.toml"),
                                 {"linkers.bell": form, "linkers.bond_length": args.bond_length})
            runs[form] = simulate(scene, Path(tmp) / form, progress=False)
    rest = 1.0 / (1.0 + scene.linkers.zeta)
    print(f"bond length {args.bond_length:g} nm; phi at rest {rest:.4f}")
    for form, run in runs.items():
        print(f"{form}: first overhang {run.state.events.get('first_overhang_t')} s; {run.stop_reason}")
    print(f"{'t (s)':>6} {'dip signed':>10} {'phi':>6} {'dip abs':>8} {'phi':>6} {'z_max signed':>12} {'z_max abs':>10}")
    for a, b in zip(runs["signed"].state.shapes, runs["absolute"].state.shapes):
        if a["t"] % 120 and a["t"] < 500:
            continue
        i, j = numpy.argmin(a["z"]), numpy.argmin(b["z"])
        print(f"{a['t']:6g} {a['z'][i]:10.2f} {a['phi'][i]:6.4f} {b['z'][j]:8.2f} {b['phi'][j]:6.4f}"
              f" {a['z'].max():12.3f} {b['z'].max():10.3f}")


def runaway(args):
    scene = with_changes(load_scene(ROOT / "examples" / "paper" / "scenes" / "force.toml"),
                         {"force.value": args.force, "linkers.zeta": args.zeta, "time.step": args.step})
    with tempfile.TemporaryDirectory() as tmp:
        on = simulate(scene, Path(tmp) / "on", progress=False)
        off = simulate(with_changes(scene, {"time.runaway_steps": 0}), Path(tmp) / "off", progress=False)
    t_run = on.state.events.get("runaway_t")
    print(f"{args.force:g} pN, zeta {args.zeta:g}, {scene.time.step:g} s steps, {scene.mesh.nodes} nodes: "
          f"{on.stop_reason}")
    if t_run is None:
        return
    rows = [r for r in off.state.rows if r["t"] >= t_run]
    last = on.state.rows[-1]
    t, z = numpy.array([r["t"] for r in rows]), numpy.array([r["pole_height"] for r in rows])
    rate = numpy.polyfit(t, z, 1)[0]
    print(f"  check on: stopped at t = {t_run:g} s, pole {last['pole_height']:.1f} nm, phi_pole {last['phi_pole']:.3g}")
    print(f"  check off: the pole rose from {z[0]:.1f} nm to {z[-1]:.1f} nm by t = {t[-1]:g} s, "
          f"{rate:.3g} nm/s (least squares); {off.stop_reason}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    b = sub.add_parser("bell")
    b.add_argument("--bond-length", type=float, default=0.5)
    r = sub.add_parser("runaway")
    r.add_argument("--force", type=float, default=12.0)
    r.add_argument("--zeta", type=float, default=1.0)
    r.add_argument("--step", type=float, default=20.0)
    args = ap.parse_args()
    {"bell": bell, "runaway": runaway}[args.what](args)


if __name__ == "__main__":
    main()
