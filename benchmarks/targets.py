"""The targets of issue 15, each row measured: target, measured median, met or not.

    python benchmarks/targets.py [--repeats 5] [--reference-nodes 1600] [--set solver.method=lbfgs ...]
        [--blas-threads 1] [--markdown FILE.md] [--quick]

Rows:

* every solving reference problem of ``energymin bench`` (tether,
  small_force, confined_force, bleb, bud) at the 1% preset (``--accuracy
  0.01``; target 0.05 s) and at the 0.1% preset (target 0.1 s), and the bud
  and the tether at the 0.01% preset (target 0.3 s): the median wall time of
  ``--repeats`` fresh solves (:func:`energymin.solvers.equilibrium.solve`)
  and the worst relative error against the bench's reference (the closed
  form, or for the bleb and the bud the fine reference of
  :func:`energymin.verify.bench.reference_values` at ``--reference-nodes``
  and gtol 1e-8).  Met when the error is within the preset's accuracy and
  the median within the target;
* the Fig. 4 WT kinetics run (examples/wt_bud: 16 min of PS kinetics, 100
  nodes; target 0.5 s of solve time): the time spent in the solves of the
  time loop (summed around :func:`energymin.app.simulate.solve`), the whole
  time loop, and the whole ``energymin run`` process;
* a cold ``energymin run`` (a new process; examples/tether at ``--accuracy
  0.01``) against the import of numpy, scipy (optimize, linalg), autograd
  and matplotlib in a new process (target: within 0.3 s).  The run's own
  solve time (its summary.json ``wall_time_s``) is subtracted, so the row
  compares start-up with start-up; the raw process time is shown too;
* the paper gallery (make_all.py): not measured (about an hour).

The sphere and the cylinder of the bench evaluate a given shape and do not
solve: they have no time target.  ``--set`` passes solver settings to every
solve in this process (not to the subprocess rows, which run the scenes
as written); ``--quick`` is a smoke test (the 1% rows only, one repeat, references
from 100/200/400 nodes, a 60 s kinetics run, one cold start); its numbers
mean nothing.
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import measurement  # noqa: E402  (puts this source tree on sys.path)
from measurement import ROOT, markdown_table  # noqa: E402
from cold_start import IMPORTS, cold_run, process_time, tree_env  # noqa: E402

from energymin.app import simulate as simulate_module  # noqa: E402
from energymin.scene import load_scene, with_changes  # noqa: E402
from energymin.scene.accuracy import PRESETS  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.verify.bench import reference_values  # noqa: E402
from energymin.verify.reference_problems import PROBLEMS  # noqa: E402
from energymin.verify.timing import time_calls  # noqa: E402

#: (preset accuracy, problems, time target s) of the issue.
STATIC_TARGETS = (
    (0.01, ("tether", "small_force", "confined_force", "bleb", "bud"), 0.05),
    (0.001, ("tether", "small_force", "confined_force", "bleb", "bud"), 0.1),
    (0.0001, ("bud", "tether"), 0.3),
)
WT_SCENE = ROOT / "examples" / "wt_bud" / "wt_bud.toml"
WT_TARGET = 0.5
COLD_SCENE = ROOT / "examples" / "tether" / "tether.toml"
COLD_TARGET = 0.3
REFERENCE_GTOL = 1e-8


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


def references(problems, reference_nodes, overrides, progress=_say):
    """Fine references of the problems without a closed form: name -> (values, kinds)."""
    out = {}
    for name in problems:
        prob = PROBLEMS[name]
        if prob.exact is not None:
            continue
        values = {}
        for n in (reference_nodes // 4, reference_nodes // 2, reference_nodes):
            scene = with_changes(prob.scene(n), {**overrides, "solver.gtol": REFERENCE_GTOL})
            eq = solve(scene)
            values[n] = prob.measure(eq)
            progress(f"targets {name}: reference at {n} nodes, converged {eq.converged}")
        out[name] = reference_values(values, reference_nodes)
    return out


def static_rows(repeats, refs, overrides, targets=STATIC_TARGETS, progress=_say):
    """One row per (preset, problem) of ``targets`` (:data:`STATIC_TARGETS`)."""
    rows = []
    for acc, problems, target in targets:
        for name in problems:
            prob = PROBLEMS[name]
            if acc not in PRESETS:
                rows.append({"what": f"{name} at {100 * acc:g}%", "target": f"<= {target:g} s", "preset": None,
                             "measured": "no such preset", "met": "no"})
                continue
            scene = with_changes(prob.scene(200), {**overrides, **PRESETS[acc]})
            times, cpu, eqs = time_calls(lambda: solve(scene), repeats)
            eq = eqs[-1]
            values = prob.measure(eq)
            ref = prob.exact(scene, eq) if prob.exact is not None else refs[name][0]
            errors = {q: v / ref[q] - 1.0 for q, v in values.items()}
            worst = max(errors, key=lambda q: abs(errors[q]))
            median = statistics.median(times)
            ok_error = all(e.converged for e in eqs) and abs(errors[worst]) <= acc
            row = {
                "what": f"{name} at {100 * acc:g}%",
                "target": f"<= {target:g} s",
                "preset": f"{PRESETS[acc]['mesh.nodes']} nodes, gtol {PRESETS[acc]['solver.gtol']:g}",
                "median_s": median,
                "cpu_median_s": statistics.median(cpu),
                "iterations": int(eq.iterations),
                "evaluations": int(eq.evaluations),
                "error": errors[worst],
                "quantity": worst,
                "measured": f"{median:.3f} s (CPU {statistics.median(cpu):.3f} s; {eq.iterations} iterations, "
                            f"{eq.evaluations} evaluations); worst error {100 * errors[worst]:+.4f}% ({worst})",
                "met": "yes" if ok_error and median <= target else
                       ("no (time)" if ok_error else "no (error)" + ("" if median <= target else " and time")),
            }
            rows.append(row)
            progress(f"targets {row['what']}: {row['measured']}: {row['met']}")
    return rows


def wt_row(repeats, overrides, quick, progress=_say):
    """The Fig. 4 WT kinetics run: solve time summed over the time loop, loop time, process time."""
    scene = with_changes(load_scene(WT_SCENE), dict(overrides))
    if quick:
        scene = with_changes(scene, {"time.duration": 60.0})
    spent = []
    inner = simulate_module.solve

    def timed_solve(*a, **k):
        t0 = time.perf_counter()
        try:
            return inner(*a, **k)
        finally:
            spent[-1] += time.perf_counter() - t0

    solve_s, loop_s, steps, stop = [], [], None, None
    simulate_module.solve = timed_solve
    try:
        for _ in range(repeats):
            spent.append(0.0)
            with tempfile.TemporaryDirectory() as work:
                run = simulate_module.simulate(scene, work, progress=False)
            solve_s.append(spent[-1])
            loop_s.append(run.wall_time_s)
            steps, stop = len(run.state.rows) - 1, run.stop_reason
    finally:
        simulate_module.solve = inner
    process = []
    if not overrides and not quick:  # the process runs the scene as written, the whole 16 min
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as tmp:
                args = ["-m", "energymin", "run", str(WT_SCENE), "-o", str(Path(tmp) / "out"), "--quiet"]
                process.append(process_time(args, ROOT, tree_env(ROOT)))
    med = statistics.median(solve_s)
    measured = (f"solves {med:.3f} s (runs {', '.join(f'{t:.2f}' for t in solve_s)}); time loop "
                f"{statistics.median(loop_s):.3f} s; {steps} steps, {stop}")
    if process:
        measured += f"; whole `energymin run` process {statistics.median(process):.3f} s"
    progress(f"targets WT kinetics: {measured}")
    return {"what": "Fig. 4 WT kinetics run (examples/wt_bud" + (", 60 s only" if quick else "") + "), solve time",
            "target": f"<= {WT_TARGET:g} s", "preset": "the example's (100 nodes)", "median_s": med,
            "measured": measured, "met": "yes" if med <= WT_TARGET else "no"}


def cold_row(repeats, blas, progress=_say):
    """A cold `energymin run` (minus its own solve) against the import of the four libraries, alternating."""
    env = tree_env(ROOT, blas)
    runs, solves, imports = [], [], []
    for _ in range(repeats):
        imports.append(process_time(["-c", IMPORTS], ROOT, env))
        run, _, solve_s = cold_run(ROOT, env, COLD_SCENE)
        runs.append(run)
        solves.append(solve_s)
    run_m, imp_m = statistics.median(runs), statistics.median(imports)
    startup = statistics.median([r - s for r, s in zip(runs, solves)])
    excess = startup - imp_m
    measured = (f"`energymin run` {run_m:.3f} s, of which its solve {statistics.median(solves):.3f} s: start-up and "
                f"writing {startup:.3f} s against `{IMPORTS}` {imp_m:.3f} s: {excess:+.3f} s")
    progress(f"targets cold start: {measured}")
    return {"what": "cold `energymin run examples/tether/tether.toml --accuracy 0.01` against the imports",
            "target": f"within {COLD_TARGET:g} s of the imports", "preset": "1%", "median_s": excess,
            "measured": measured, "met": "yes" if excess <= COLD_TARGET else "no"}


def gallery_row():
    return {"what": "the paper gallery (examples/paper/make_all.py)", "target": "< 60 s", "preset": "-",
            "measured": "not measured: it takes about an hour on this machine (the lead's brief: do not run it)",
            "met": "not measured"}


def format_report(rows, head, reference_nodes):
    cells = [[r["what"], r["target"], r.get("preset") or "-", r["measured"], r["met"]] for r in rows]
    met = sum(r["met"] == "yes" for r in rows)
    return "\n".join([
        head, "",
        f"Static rows: median of fresh solves at the preset; the bleb's and the bud's reference from "
        f"{reference_nodes // 4}/{reference_nodes // 2}/{reference_nodes} nodes at gtol {REFERENCE_GTOL:g} "
        "(energymin.verify.bench.reference_values). Met: error within the preset's accuracy and time within the target.",
        "",
        markdown_table(["target", "goal", "settings", "measured (median)", "met"], cells),
        f"{met} of {len(rows)} rows met.",
    ])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="fresh solves / runs / processes per row (median)")
    ap.add_argument("--reference-nodes", type=int, default=1600, help="fine reference of the bleb and the bud")
    measurement.add_common_options(ap, "every in-process solve")
    ap.add_argument("--quick", action="store_true", help="smoke test: the 1%% rows, one repeat, coarse references, 60 s of kinetics")
    args = ap.parse_args(argv)
    try:
        overrides = measurement.parse_overrides(args.set)
    except ValueError as exc:
        print(f"targets: {exc}", file=sys.stderr)
        return 2
    if args.repeats < 1 or not (80 <= args.reference_nodes <= 6400):
        print("targets: --repeats >= 1 and --reference-nodes in [80, 6400]", file=sys.stderr)
        return 2
    repeats = 1 if args.quick else args.repeats
    reference_nodes = 400 if args.quick else args.reference_nodes
    command = measurement.command_line("targets", argv)
    head = measurement.header(command.strip(), overrides, args.blas_threads)
    with measurement.blas_threads(args.blas_threads):
        targets = STATIC_TARGETS[:1] if args.quick else STATIC_TARGETS
        refs = references(sorted({p for _, ps, _ in targets for p in ps}), reference_nodes, overrides)
        rows = static_rows(repeats, refs, overrides, targets)
        rows.append(wt_row(repeats, overrides, args.quick))
    rows.append(cold_row(repeats, args.blas_threads))
    rows.append(gallery_row())
    text = format_report(rows, head + measurement.end_load(), reference_nodes)
    return measurement.finish(text, args.markdown)


if __name__ == "__main__":
    sys.exit(main())
