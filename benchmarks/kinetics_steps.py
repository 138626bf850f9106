"""Step convergence of the kinetics loop on the WT bud (docs/kinetics.md).

    PYTHONPATH=. python benchmarks/kinetics_steps.py [--nodes 100] [--steps 80,40,20,10,5]
        [--reference 1.25 | --reference-json steps.json] [--gtol 1e-6] [--relative-gtol 0.01]
        [--couplings split,heun] [-o steps.json]

Runs examples/wt_bud/wt_bud.toml for 640 s (past the first overhang, about
600 s) at each step size, with both couplings (``time.coupling = "split"``
and ``"heun"``), on one node distribution (no regridding, so that only the
time discretisation differs), and against a reference: the Heun run at the
smallest ``--reference`` step (or the reference of an earlier ``-o`` file).
``--relative-gtol 1`` gives each step the fixed ``solver.gtol`` alone (the
behaviour before ``time.relative_gtol``).  Reports, per coupling and step, the errors
of z_max and phi_pole at t = 560 s (a time every step size reaches), the
error of the first-overhang time (the onset, interpolated linearly in the
largest |psi| between the two rows around pi/2), the observed orders
between successive step sizes, the solves, iterations and wall time.
"""

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import numpy

from energymin.scene import load_scene, with_changes
from energymin.app.simulate import simulate

SCENE = Path(__file__).resolve().parents[1] / "examples" / "wt_bud" / "wt_bud.toml"
DURATION = 640.0
PROBE_T = 560.0


def overhang_onset(rows):
    """Time at which max |psi| first reaches pi/2, interpolated between rows; None if never."""
    for before, after in zip(rows, rows[1:]):
        if after["max_abs_psi"] >= 0.5 * math.pi > before["max_abs_psi"]:
            w = (0.5 * math.pi - before["max_abs_psi"]) / (after["max_abs_psi"] - before["max_abs_psi"])
            return before["t"] + w * (after["t"] - before["t"])
    return None


def one_run(nodes, step, coupling, gtol, work, relative_gtol=0.01):
    scene = with_changes(load_scene(SCENE), {
        "mesh.nodes": nodes, "time.duration": DURATION, "time.step": step, "time.regrid_every": 100000,
        "time.coupling": coupling, "solver.gtol": gtol, "time.relative_gtol": relative_gtol,
    })
    t0 = time.perf_counter()
    run = simulate(scene, work, progress=False)
    wall = time.perf_counter() - t0
    rows = run.state.rows
    probe = next(r for r in rows if abs(r["t"] - PROBE_T) < 1e-9)
    return {
        "coupling": coupling, "step": scene.time.step, "steps": len(rows) - 1,
        "solves": (len(rows) - 1) * (2 if coupling == "heun" else 1),
        "iterations": int(sum(r["iterations"] for r in rows[1:])),
        "wall_time_s": wall, "stop_reason": run.stop_reason,
        "z_max": probe["z_max"], "phi_pole": probe["phi_pole"],
        "first_overhang_t": run.state.events.get("first_overhang_t"),
        "overhang_onset_t": overhang_onset(rows),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int, default=100)
    ap.add_argument("--steps", default="80,40,20,10,5")
    ap.add_argument("--reference", type=float, default=1.25)
    ap.add_argument("--reference-json", default=None)
    ap.add_argument("--gtol", type=float, default=1e-6)
    ap.add_argument("--relative-gtol", type=float, default=0.01)
    ap.add_argument("--couplings", default="split,heun")
    ap.add_argument("-o", "--output", default=None)
    args = ap.parse_args()
    steps = [float(s) for s in args.steps.split(",")]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        if args.reference_json:
            ref = json.loads(Path(args.reference_json).read_text())["reference"]
        else:
            ref = one_run(args.nodes, args.reference, "heun", args.gtol, Path(tmp) / "ref")
        print(f"reference (heun, {ref['step']:g} s): z_max({PROBE_T:g} s) = {ref['z_max']:.6f} nm, "
              f"phi_pole = {ref['phi_pole']:.8f}, overhang onset {ref['overhang_onset_t']} s, "
              f"{ref['wall_time_s']:.1f} s")
        for coupling in args.couplings.split(","):
            for k, dt in enumerate(steps):
                r = one_run(args.nodes, dt, coupling, args.gtol, Path(tmp) / f"{coupling}{k}", args.relative_gtol)
                for key in ("z_max", "phi_pole", "overhang_onset_t"):
                    r[f"err_{key}"] = abs(r[key] - ref[key]) if r[key] is not None else None
                results.append(r)
    print(f"{'coupling':8} {'step':>6} {'solves':>6} {'iters':>6} {'wall s':>7} {'err z_max':>10} {'order':>5}"
          f" {'err phi':>10} {'order':>5} {'err t_oh':>10} {'order':>5}  first_overhang_t")
    for coupling in args.couplings.split(","):
        rs = [r for r in results if r["coupling"] == coupling]
        prev = None
        for r in rs:
            cells = []
            for key in ("z_max", "phi_pole", "overhang_onset_t"):
                e = r[f"err_{key}"]
                order = ""
                if prev is not None and e and prev[f"err_{key}"]:
                    order = f"{math.log(prev[f'err_{key}'] / e) / math.log(prev['step'] / r['step']):.2f}"
                cells.append((e, order))
            text = " ".join(f"{'n/a' if e is None else f'{e:.2e}':>10} {o:>5}" for e, o in cells)
            print(f"{coupling:8} {r['step']:6g} {r['solves']:6d} {r['iterations']:6d} {r['wall_time_s']:7.1f}"
                  f" {text}  {r['first_overhang_t']}")
            prev = r
    if args.output:
        Path(args.output).write_text(json.dumps({"reference": ref, "runs": results, "args": vars(args)}, indent=1))


if __name__ == "__main__":
    main()
