"""Benchmark the quasi-static kinetics on the seed's Fig. 4 WT scene.

    python benchmarks/kinetics_bench.py [--repeats 3] [--cold-every 4] [--method M[,M2...]] [--precondition P] [--trend-steps K]

For examples/wt_bud/wt_bud.toml (WT PS kinetics, zeta = 0.1, k_lin = 0.05
pN/nm, 16 min in 20 s steps, 100 nodes) and the same scene at the default
linker density, prints a markdown table per solver setting: median wall
time of the whole run over repeats, the median time spent in its solves
(:func:`energymin.solvers.equilibrium.solve`, what issue 15's 0.5 s target
counts), total and per-step iterations, evaluations, and warm versus cold
starts.  Several methods (``--method lbfgs,newton``) are timed interleaved:
each repeat runs every method once, so that a change of the machine's load
falls on all of them alike.  A cold
start re-solves the fields of every ``cold-every``-th step from a flat
patch (the full coarse-to-fine solve); a warm start is what the time loop
does (the previous shape and node distribution).  ``--method`` and
``--precondition`` set ``solver.method`` and ``solver.precondition`` of
both scenes (default: the scene's own).
"""

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy

from energymin.solvers.equilibrium import solve
from energymin.scene import load_scene, with_changes
from energymin.app import simulate as simulate_module
from energymin.app.simulate import _coat, _phi_field, simulate

SCENE = Path(__file__).resolve().parents[1] / "examples" / "wt_bud" / "wt_bud.toml"


def timed_run(scene, trend_steps=1):
    """One whole run: (Run, wall time s, time in its solves s, evaluations in its solves);
    ``trend_steps`` as :func:`energymin.app.simulate.simulate` takes it."""
    spent = [0.0, 0]
    inner = simulate_module.solve

    def timed_solve(*a, **k):
        t0 = time.perf_counter()
        try:
            eq = inner(*a, **k)
            spent[1] += eq.evaluations
            return eq
        finally:
            spent[0] += time.perf_counter() - t0

    simulate_module.solve = timed_solve
    try:
        with tempfile.TemporaryDirectory() as work:
            t0 = time.perf_counter()
            run = simulate(scene, work, progress=False, trend_steps=trend_steps)
            wall = time.perf_counter() - t0
    finally:
        simulate_module.solve = inner
    return run, wall, spent[0], spent[1]


def timings(scenes, repeats, trend_steps=1):
    """Interleaved whole runs of each scene: per scene, a dict of the last Run and
    the wall times, solve times and evaluations of every repeat."""
    out = [{"run": None, "walls": [], "solves": [], "evaluations": [], "trend_steps": trend_steps} for _ in scenes]
    for _ in range(repeats):
        for i, scene in enumerate(scenes):
            run, wall, solve_s, evaluations = timed_run(scene, trend_steps)
            out[i]["run"] = run
            out[i]["walls"].append(wall)
            out[i]["solves"].append(solve_s)
            out[i]["evaluations"].append(evaluations)
    return out


def bench(scene, timed, cold_every):
    run, walls = timed["run"], timed["walls"]
    rows = run.state.rows
    per_step = [r["iterations"] for r in rows[1:]]
    # Cold starts: re-solve sampled steps from flat with the same fields.
    # The fields are replayed by a second run that records them.
    fields = {}

    def grab(state, row):
        if state.step % cold_every == 0:
            fields[state.step] = (state.phi.copy() if state.phi is not None else None,
                                  state.ps.copy() if state.ps is not None else None, row["iterations"])

    with tempfile.TemporaryDirectory() as work:
        replay = simulate(scene, work, progress=False, on_step=grab, trend_steps=timed["trend_steps"])
    a_mat = replay.state.a_material
    warm, cold = [], []
    for step, (phi, ps, it_warm) in sorted(fields.items()):
        eq = solve(scene, phi=_phi_field(a_mat, phi), coat=_coat(scene, a_mat, ps))
        warm.append(it_warm)
        cold.append(eq.iterations)
    return {
        "steps": len(rows) - 1,
        "t_end": rows[-1]["t"],
        "stop": run.stop_reason,
        "overhang_t": run.state.events.get("first_overhang_t"),
        "median_s": statistics.median(walls),
        "walls": walls,
        "solve_median_s": statistics.median(timed["solves"]),
        "iterations": sum(per_step),
        "evaluations": timed["evaluations"][-1],
        "per_step_median": statistics.median(per_step),
        "warm_mean": float(numpy.mean(warm)),
        "cold_mean": float(numpy.mean(cold)),
        "warm_median": float(numpy.median(warm)),
        "cold_median": float(numpy.median(cold)),
        "sampled": len(warm),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cold-every", type=int, default=4)
    ap.add_argument("--method", help="solver.method of the runs (lbfgs, newton, lbfgs-newton, trust-krylov); "
                                     "several, comma-separated, are timed interleaved")
    ap.add_argument("--precondition", help="solver.precondition of the runs (gauss-newton, hessian, diagonal)")
    ap.add_argument("--trend-steps", type=int, default=1, choices=(1, 2, 3),
                    help="start each step from the extrapolation through this many steps (simulate's trend_steps)")
    args = ap.parse_args(argv)
    base = load_scene(SCENE)
    if args.precondition:
        base = with_changes(base, {"solver.precondition": args.precondition})
    methods = args.method.split(",") if args.method else [base.solver.method]
    settings = [with_changes(base, {"solver.method": m}) for m in methods]
    cases = [(m, label, scene)
             for m, setting in zip(methods, settings)
             for label, scene in (("density 1e-5 /nm^2 (the example)", setting),
                                  ("default density 4e-4 /nm^2", with_changes(setting, {"linkers.density": 4e-4})))]
    print(f"solver settings: method {', '.join(methods)}; precondition {base.solver.precondition}", file=sys.stderr)
    print(f"load average before: {os.getloadavg()}", file=sys.stderr)
    print(f"trend_steps {args.trend_steps}", file=sys.stderr)
    timed = timings([scene for _, _, scene in cases], args.repeats, args.trend_steps)
    print("| method | scene | steps | t_end (s) | stop | first overhang (s) | median wall (s) | wall times (s) |"
          " median solve time (s) | iterations | evaluations | per step (median) | warm / cold iterations, mean |"
          " warm / cold, median |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (method, label, scene), t in zip(cases, timed):
        b = bench(scene, t, args.cold_every)
        print(f"| {method} | {label} | {b['steps']} | {b['t_end']:g} | {b['stop']} | {b['overhang_t']} | "
              f"{b['median_s']:.2f} | {', '.join(f'{w:.2f}' for w in b['walls'])} | {b['solve_median_s']:.2f} | "
              f"{b['iterations']} | {b['evaluations']} | "
              f"{b['per_step_median']:g} | {b['warm_mean']:.1f} / {b['cold_mean']:.1f} "
              f"({b['cold_mean'] / max(b['warm_mean'], 1e-9):.1f}x, {b['sampled']} steps) | "
              f"{b['warm_median']:g} / {b['cold_median']:g} "
              f"({b['cold_median'] / max(b['warm_median'], 1e-9):.1f}x) |", flush=True)
    print(f"load average after: {os.getloadavg()}", file=sys.stderr)


if __name__ == "__main__":
    main()
