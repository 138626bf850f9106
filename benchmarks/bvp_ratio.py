"""energymin against `energymin bvp` at equal accuracy, per static scene of docs/cross-validation.md.

    python benchmarks/bvp_ratio.py [--scenes bud_0.013,...] [--accuracy 1e-4] [--repeats 3]
        [--tol 1e-6] [--guess-accuracy 0.01] [--set solver.method=lbfgs ...] [--blas-threads 1] [--markdown FILE.md] [--quick]

For every scene of benchmarks/cross_validation.py (``SCENES``: the tethers,
point forces, pressure, the bleb and the force on linkers, the coat buds):

1. **Reference**: solve_bvp at tol 1e-8 (``energymin.verify.bvp.solve_scene``;
   1e-7 where 1e-8 needs more than 20000 mesh nodes, the table's first
   column says which) from energymin's solution at 800 nodes and
   ``solver.gtol`` 1e-8.
2. **The BVP route** (what `energymin bvp --tol TOL` does): energymin's
   answer at the ``--guess-accuracy`` preset (1%: 100 nodes, gtol 1e-4),
   then solve_bvp at ``--tol`` from it.  solve_bvp is started from the
   minimiser's answer, not from the minimiser's own start (a flat patch and
   coarse-to-fine stages): from a flat start solve_bvp needs a continuation
   in the load (20-60 s on coat buds, issue 15), which no user of
   `energymin bvp` runs; its time is the guess plus solve_bvp, and
   solve_bvp's own time is shown too.  If solve_bvp does not converge from
   the 1% guess, the 0.1% preset's answer is used (the row says so).
3. **The minimiser route**: energymin alone on a ladder of settings
   (:data:`LADDER`, cheapest first); the row reports the cheapest rung whose
   worst error against the reference is within ``--accuracy`` (default 1e-4,
   the finest preset), and, separately, the cheapest rung that is as
   accurate as the BVP route (often none: solve_bvp at tol 1e-6 is
   1e-6-accurate).

Errors are relative, against the reference, worst over the pole height
(the holding force under pole-height control) and the total energy.  The
two routes' repeats alternate, in one run, side by side; times are medians.
The ratio is minimiser time / BVP-route time (below 1: energymin faster).
``--set`` passes solver settings to every energymin solve.  ``--quick`` is a
smoke test (two scenes, one repeat, a two-rung ladder, accuracy 1e-3, the
reference from 400 nodes); its numbers mean nothing.
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import measurement  # noqa: E402  (puts this source tree on sys.path)
from measurement import fmt, markdown_table  # noqa: E402

from energymin.scene import with_changes  # noqa: E402
from energymin.scene.accuracy import settings_for  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.verify.bvp import solve_scene  # noqa: E402

import cross_validation  # noqa: E402  (benchmarks/cross_validation.py: the scenes)

#: (nodes, solver.gtol) of the minimiser route, cheapest first.
LADDER = ((100, 1e-4), (200, 1e-6), (400, 1e-6), (800, 1e-6), (800, 1e-7), (1200, 1e-7), (1200, 1e-8))
QUICK_LADDER = ((100, 1e-4), (200, 1e-6))
QUICK_SCENES = ("small_force", "bud_0.005")
REFERENCE_NODES, REFERENCE_GTOL = 800, 1e-8
#: (tol, max_nodes) of the reference solve_bvp, tried in turn until one converges: on the
#: tethers tol 1e-8 exceeds 20000 mesh nodes, while tol 1e-7 converges on 3632 nodes to the
#: same force and energy within 1e-12 (measured on tether_3um).
REFERENCE_TOLS = ((1e-8, 20000), (1e-7, 100000), (1e-6, 100000))
QUICK_REFERENCE_NODES = 400


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


def quantities(scene, values):
    """The compared quantities of a solution (``values``: an Equilibrium or a BvpResult)."""
    out = {"energy": values.energy["total"]}
    if scene.pole is not None:
        out["pole_force"] = values.pole_force
    else:
        out["pole_height"] = values.pole_height
    return out


def worst_error(q, ref):
    """Largest |q / ref - 1| over the quantities, and the quantity."""
    errs = {k: abs(q[k] / ref[k] - 1.0) for k in ref}
    key = max(errs, key=errs.get)
    return errs[key], key


def _timed(f):
    t0 = time.perf_counter()
    out = f()
    return time.perf_counter() - t0, out


def measure_scene(name, accuracy, tol, repeats, guess_accuracy, ladder, overrides, reference_nodes=REFERENCE_NODES,
                  progress=_say):
    """One scene: the reference, the BVP route, the minimiser ladder. A dict of the table's numbers."""
    base = cross_validation.scene_of(name)
    edge = base.membrane.edge
    over = dict(overrides)

    def em(nodes, gtol):
        return with_changes(base, {**over, "mesh.nodes": nodes, "solver.gtol": gtol})

    t_ref, ref_eq = _timed(lambda: solve(em(reference_nodes, REFERENCE_GTOL)))
    for ref_tol, max_nodes in REFERENCE_TOLS:
        ref_res = solve_scene(base, eq=ref_eq, tol=ref_tol, max_nodes=max_nodes, edge=edge)
        if ref_res.converged:
            break
    ref = quantities(base, ref_res)
    progress(f"bvp_ratio {name}: reference at tol {ref_tol:g} {'converged' if ref_res.converged else 'NOT converged'} "
             f"(energymin {t_ref:.2f} s, solve_bvp {ref_res.wall_time_s:.2f} s, mesh {ref_res.mesh_nodes})")

    def bvp_route(acc):
        guess_scene = with_changes(base, {**over, **settings_for(acc)})
        t_guess, eq = _timed(lambda: solve(guess_scene))
        t_bvp, res = _timed(lambda: solve_scene(base, eq=eq, tol=tol, edge=edge))
        return t_guess, t_bvp, res

    guess_used = guess_accuracy
    t_guess, t_bvp, res = bvp_route(guess_used)
    if not res.converged and guess_used > 0.001:
        guess_used = 0.001
        t_guess, t_bvp, res = bvp_route(guess_used)
    bvp_err, bvp_q = worst_error(quantities(base, res), ref)

    # The ladder: one solve per rung until both accuracies are reached.
    rungs, at_target, at_bvp = [], None, None
    for nodes, gtol in ladder:
        t, eq = _timed(lambda: solve(em(nodes, gtol)))
        err, q = worst_error(quantities(base, eq), ref)
        rung = {"nodes": nodes, "gtol": gtol, "time": t, "error": err, "quantity": q, "converged": eq.converged}
        rungs.append(rung)
        if at_target is None and eq.converged and err <= accuracy:
            at_target = rung
        if at_bvp is None and eq.converged and err <= bvp_err:
            at_bvp = rung
        if at_target is not None and at_bvp is not None:
            break
    chosen = at_target or rungs[-1]

    # Side by side: the chosen rung and the BVP route, alternating.
    em_times, route_times, bvp_times = [], [], []
    for _ in range(repeats):
        em_times.append(_timed(lambda: solve(em(chosen["nodes"], chosen["gtol"])))[0])
        tg, tb, _ = bvp_route(guess_used)
        route_times.append(tg + tb)
        bvp_times.append(tb)
    row = {
        "scene": name,
        "edge": edge,
        "reference_converged": bool(ref_res.converged),
        "reference_tol": ref_tol,
        "reference": ref,
        "bvp_converged": bool(res.converged),
        "bvp_error": bvp_err,
        "bvp_quantity": bvp_q,
        "guess_accuracy": guess_used,
        "bvp_route_s": statistics.median(route_times),
        "solve_bvp_s": statistics.median(bvp_times),
        "bvp_mesh": int(res.mesh_nodes),
        "em_at_target": at_target,
        "em_at_bvp": at_bvp,
        "em_chosen": chosen,
        "em_s": statistics.median(em_times),
        "rungs": rungs,
        "reference_nodes": reference_nodes,
    }
    row["ratio"] = row["em_s"] / row["bvp_route_s"]
    progress(f"bvp_ratio {name}: BVP route {row['bvp_route_s']:.3f} s (error {bvp_err:.1e}); energymin "
             f"{chosen['nodes']} nodes gtol {chosen['gtol']:g} {row['em_s']:.3f} s (error {chosen['error']:.1e}); "
             f"ratio {row['ratio']:.2f}")
    return row


def format_report(rows, accuracy, tol, head, ladder_settings=LADDER):
    """The markdown report: header, the ratio table, the ladder of every scene."""
    ref_tols = " or ".join(f"{t:g}" for t in sorted({r["reference_tol"] for r in rows}, reverse=True))
    cells = []
    for r in rows:
        c = r["em_chosen"]
        reached = r["em_at_target"] is not None
        b = r["em_at_bvp"]
        cells.append([
            r["scene"] + ("" if r["reference_tol"] == REFERENCE_TOLS[0][0] else f" (reference tol {r['reference_tol']:g})"),
            r["edge"],
            f"{r['bvp_route_s']:.3f} ({r['solve_bvp_s']:.3f})",
            f"{r['bvp_error']:.1e} ({r['bvp_quantity']})" + ("" if r["bvp_converged"] else " **not converged**"),
            f"{r['guess_accuracy']:g}",
            f"{c['nodes']}, {c['gtol']:g}" + ("" if reached else f" (**{accuracy:g} not reached**)"),
            f"{r['em_s']:.3f}",
            f"{c['error']:.1e} ({c['quantity']})",
            f"{r['ratio']:.2f}",
            "none in the ladder" if b is None else f"{b['nodes']}, {b['gtol']:g}: {b['time']:.3f} s",
        ])
    out = [head, "",
           f"Reference: solve_bvp at tol {ref_tols} from energymin at {rows[0]['reference_nodes']} nodes, gtol "
           f"{REFERENCE_GTOL:g}. BVP route: energymin at the guess preset, then solve_bvp at tol {tol:g}. "
           f"energymin: the cheapest rung of the ladder within {accuracy:g} of the reference. "
           "Times are medians of the side-by-side repeats, s; ratio = energymin / BVP route.", "",
           markdown_table(["scene", "edge", "BVP route (solve_bvp alone) (s)", "BVP error (worst)", "guess preset",
                           f"energymin at {accuracy:g}: nodes, gtol", "energymin (s)", "energymin error (worst)",
                           "ratio", "energymin as accurate as the BVP route (one solve)"], cells)]
    if not all(r["reference_converged"] for r in rows):
        out.append("**Some references did not converge**: " + ", ".join(r["scene"] for r in rows
                                                                         if not r["reference_converged"]) + "\n")
    ladder = [[r["scene"]] + [f"{g['error']:.1e} / {g['time']:.2f}" + ("" if g["converged"] else " NC")
                              for g in r["rungs"]] for r in rows]
    names = [f"{n}, {g:g}" for n, g in ladder_settings]
    ladder = [row + [""] * (len(names) + 1 - len(row)) for row in ladder]
    out += ["The ladder (one solve per rung, in order, until both accuracies were reached): worst error / "
            "wall time (s); NC = not converged.", "",
            markdown_table(["scene"] + names, ladder)]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", help=f"comma-separated, from {','.join(cross_validation.SCENES)} (default all)")
    ap.add_argument("--accuracy", type=float, help="relative accuracy energymin must reach (default 1e-4; 1e-3 with --quick)")
    ap.add_argument("--tol", type=float, default=1e-6, help="solve_bvp tolerance of the BVP route (default 1e-6)")
    ap.add_argument("--guess-accuracy", type=float, default=0.01, help="the --accuracy preset of the BVP's guess")
    ap.add_argument("--repeats", type=int, default=3)
    measurement.add_common_options(ap, "every energymin solve")
    ap.add_argument("--quick", action="store_true", help="smoke test: two scenes, one repeat, a short ladder")
    args = ap.parse_args(argv)
    try:
        overrides = measurement.parse_overrides(args.set)
        settings_for(args.guess_accuracy)
    except ValueError as exc:
        print(f"bvp_ratio: {exc}", file=sys.stderr)
        return 2
    scenes = QUICK_SCENES if args.quick else tuple(cross_validation.SCENES)
    if args.scenes:
        scenes = tuple(s.strip() for s in args.scenes.split(","))
    accuracy = args.accuracy if args.accuracy is not None else (1e-3 if args.quick else 1e-4)
    unknown = [s for s in scenes if s not in cross_validation.SCENES]
    if unknown or not (0 < accuracy < 1) or not (0 < args.tol < 1) or args.repeats < 1:
        print(f"bvp_ratio: --scenes from {','.join(cross_validation.SCENES)} (unknown: {','.join(unknown) or 'none'}); "
              "--accuracy and --tol in (0, 1); --repeats >= 1", file=sys.stderr)
        return 2
    repeats = 1 if args.quick else args.repeats
    ladder = QUICK_LADDER if args.quick else LADDER
    command = measurement.command_line("bvp_ratio", argv)
    head = measurement.header(command.strip(), overrides, args.blas_threads)
    with measurement.blas_threads(args.blas_threads):
        rows = [measure_scene(s, accuracy, args.tol, repeats, args.guess_accuracy, ladder, overrides,
                              QUICK_REFERENCE_NODES if args.quick else REFERENCE_NODES) for s in scenes]
    text = format_report(rows, accuracy, args.tol, head + measurement.end_load(), ladder)
    return measurement.finish(text, args.markdown)


if __name__ == "__main__":
    sys.exit(main())
