"""Cost against size: evaluations, solves and the pieces of a solve and a kinetics step, 100 to 5000 nodes.

    python benchmarks/size_scaling.py [--nodes 100,200,400,800,1600,3200,5000]
        [--problems tether,bud,bleb] [--repeats 5] [--solve-repeats 3]
        [--set solver.method=lbfgs ...] [--blas-threads 1] [--markdown FILE.md] [--figure FILE.png] [--quick]

For each problem of ``energymin bench`` named (the tether, the coat bud and
the linker bleb by default) and each node count N:

* a fresh solve (median wall time of ``--solve-repeats``, one above 1600
  nodes), its L-BFGS iterations and energy evaluations (all stages), and
  time per evaluation as the solve saw it (solve time / evaluations);
* at the solution: the median of ``--repeats`` calls of ``value_and_grad``
  of the energy (the evaluation the minimiser makes) and of the energy alone;
* the pieces that could grow faster than N log N, each timed alone at the
  solution: the preconditioner build
  (:class:`energymin.solvers.precondition.Preconditioner`: the Gauss-Newton
  estimate and its Cholesky factor, dense below ``STRUCTURED_FROM`` = 200
  unknowns and from the structure, O(n), from there; until 2026-12-22 dense
  up to ``MAX_DENSE`` and the diagonal estimate above), the node redistribution (``grid.adapted`` and
  ``grid.resample_angles``), the self-intersection test of every solve
  (``profile.self_intersections``) and the pinch-off test of every kinetics
  step (``profile.self_contact``), and the kinetics updates on N nodes
  (``kinetics.linkers.step``, ``kinetics.lipids.step`` with the WT rates of
  examples/wt_bud, ``kinetics.noise.perturb``).

Each quantity's exponent is the least-squares slope of log time against
log N, over all N and over N >= 800; N log N has slope 1.15 over 100-5000
(1.13 over 800-5000), so a piece whose slope exceeds that by more than 0.1
is reported as growing faster than N log N.

``--set`` passes solver settings to every solve (``solver.method``,
``solver.precondition``, ``solver.gtol`` ...), as ``energymin bench`` does
with its axes. ``--quick`` is a smoke test (100 and 200 nodes, the tether
and the bud, one repeat); its numbers mean nothing.
"""

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import measurement  # noqa: E402  (puts this source tree on sys.path)
from measurement import fit_exponent, fmt, markdown_table, median_time, nlogn_exponent  # noqa: E402

import numpy  # noqa: E402
from autograd import value_and_grad  # noqa: E402

from energymin.kinetics import linkers as linker_kinetics  # noqa: E402
from energymin.kinetics import lipids as ps_kinetics  # noqa: E402
from energymin.kinetics import noise as noise_model  # noqa: E402
from energymin.physics.profile import self_contact, self_intersections  # noqa: E402
from energymin.scene import load_scene, with_changes  # noqa: E402
from energymin.solvers import grid  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.solvers.precondition import MAX_DENSE, Preconditioner  # noqa: E402
from energymin.solvers.threads import single_threaded_blas  # noqa: E402
from energymin.verify.reference_problems import PROBLEMS  # noqa: E402

DEFAULT_NODES = (100, 200, 400, 800, 1600, 3200, 5000)
QUICK_NODES = (100, 200)
DEFAULT_PROBLEMS = ("tether", "bud", "bleb")
QUICK_PROBLEMS = ("small_force", "bud")
#: Above this many nodes a solve is timed once (a 5000-node solve takes tens of seconds).
ONE_SOLVE_ABOVE = 1600
#: Fits "at large N" use N >= this.
LARGE_N = 800
#: Margin over the N log N slope above which a piece is called faster than N log N.
MARGIN = 0.1
WT_SCENE = measurement.ROOT / "examples" / "wt_bud" / "wt_bud.toml"
#: The pinch-off gap of the kinetics (time.pinch_radius default), nm.
GAP = 3.0

#: (key, column title) of the timed quantities, in table order.
TIMED = (
    ("solve_s", "solve (s)"),
    ("per_eval_in_solve_s", "solve / evaluations (ms)"),
    ("value_and_grad_s", "value_and_grad (ms)"),
    ("energy_s", "energy alone (ms)"),
    ("precondition_s", "preconditioner build (ms)"),
    ("redistribute_s", "node redistribution (ms)"),
    ("self_intersections_s", "self-intersection test (ms)"),
    ("self_contact_s", "self-contact test (ms)"),
    ("linkers_s", "linker update (ms)"),
    ("lipids_s", "lipid update (ms)"),
    ("noise_s", "noise (ms)"),
)
#: The pieces whose growth is judged against N log N.
PIECES = ("value_and_grad_s", "precondition_s", "redistribute_s", "self_intersections_s", "self_contact_s",
          "linkers_s", "lipids_s", "noise_s")


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


def kinetics_inputs():
    """The WT lipid rates and the linker table of examples/wt_bud (the Fig. 4 scene)."""
    scene = load_scene(WT_SCENE)
    return ps_kinetics.params(scene.lipids), scene.linkers


def measure_one(problem, n, repeats, solve_repeats, overrides, rates, linkers, rng):
    """One row: the solve and every piece at ``n`` nodes of ``problem``."""
    scene = with_changes(PROBLEMS[problem].scene(n), dict(overrides))
    solve_s, eq = median_time(lambda: solve(scene), solve_repeats if n <= ONE_SOLVE_ABOVE else 1)
    prob, x = eq.problem, eq.x
    vg = value_and_grad(prob.energy)
    p = eq.profile
    r, z = numpy.asarray(p.r, float), numpy.asarray(p.z, float)
    s, c1, H = numpy.asarray(p.s, float), numpy.asarray(p.c1, float), numpy.asarray(p.H, float)
    kind = scene.solver.precondition
    phi = numpy.full(r.size, 0.5)
    ps = numpy.full(r.size, 1.0)

    def redistribute():
        dt_new = grid.adapted(s, c1, x.size)
        return grid.resample_angles(prob.dt, x, dt_new)

    row = {
        "problem": problem,
        "nodes": n,
        "unknowns": int(x.size),
        "converged": bool(eq.converged),
        "iterations": int(eq.iterations),
        "evaluations": int(eq.evaluations),
        "solve_s": solve_s,
        "per_eval_in_solve_s": solve_s / max(int(eq.evaluations), 1),
        "value_and_grad_s": median_time(lambda: vg(x), repeats)[0],
        "energy_s": median_time(lambda: prob.energy(x), repeats)[0],
        "self_intersections_s": median_time(lambda: self_intersections(r, z), repeats)[0],
        "self_contact_s": median_time(lambda: self_contact(r, z, GAP), repeats)[0],
        "redistribute_s": median_time(redistribute, repeats)[0],
        "linkers_s": median_time(lambda: linker_kinetics.step(
            phi, z, 20.0, linkers.stiffness, linkers.bond_length, linkers.k_on, linkers.zeta), repeats)[0],
        "lipids_s": median_time(lambda: ps_kinetics.step(ps, H, 20.0, rates), repeats)[0],
        "noise_s": median_time(lambda: noise_model.perturb(phi, 0.01, 20.0, rng), repeats)[0],
    }
    with single_threaded_blas():  # as the minimiser builds it (energymin.solvers.threads)
        t_pre, pre = median_time(lambda: Preconditioner(prob, x, kind), repeats)
    row["precondition_s"] = t_pre
    row["precondition_kind"] = pre.kind
    return row


def run(problems, nodes, repeats, solve_repeats, overrides, progress=_say):
    """The rows of every problem and node count (a list of dicts, keys of :data:`TIMED` and more)."""
    rates, linkers = kinetics_inputs()
    rng = numpy.random.default_rng(15)
    rows = []
    for problem in problems:
        solve(with_changes(PROBLEMS[problem].scene(min(nodes)), dict(overrides)))  # warm up imports and caches
        for n in nodes:
            t0 = time.perf_counter()
            row = measure_one(problem, n, repeats, solve_repeats, overrides, rates, linkers, rng)
            rows.append(row)
            progress(f"size_scaling {problem:8s} {n:5d} nodes: solve {row['solve_s']:.3f} s, "
                     f"{row['iterations']} iterations, {row['evaluations']} evaluations, "
                     f"value_and_grad {1e3 * row['value_and_grad_s']:.2f} ms ({time.perf_counter() - t0:.1f} s)")
    return rows


def exponents(rows):
    """Per problem and timed quantity: the fitted exponents over all N and over N >= LARGE_N.

    Returns
    -------
    dict
        problem -> key -> {"all": a, "large": a_large}; also "iterations" and
        "evaluations".
    """
    out = {}
    for problem in dict.fromkeys(r["problem"] for r in rows):
        rs = [r for r in rows if r["problem"] == problem]
        n = numpy.array([r["nodes"] for r in rs], float)
        big = n >= LARGE_N
        fits = {}
        for key in [k for k, _ in TIMED] + ["iterations", "evaluations"]:
            y = numpy.array([r[key] for r in rs], float)
            fits[key] = {"all": fit_exponent(n, y), "large": fit_exponent(n[big], y[big]) if big.sum() >= 2 else float("nan")}
        out[problem] = fits
    return out


def verdicts(rows, fits):
    """Per timed piece, across problems: the largest large-N exponent and whether it beats N log N.

    Returns
    -------
    dict
        key -> {"exponent": largest fitted exponent (large N where there are two
        such node counts, else all N), "nlogn": the N log N slope over the
        same N, "faster": bool}.
    """
    n_all = sorted({r["nodes"] for r in rows})
    n_big = [n for n in n_all if n >= LARGE_N]
    use_big = len(n_big) >= 2
    ref = nlogn_exponent(n_big if use_big else n_all)
    out = {}
    for key in PIECES:
        vals = [f[key]["large" if use_big else "all"] for f in fits.values()]
        vals = [v for v in vals if math.isfinite(v)]
        worst = max(vals) if vals else float("nan")
        out[key] = {"exponent": worst, "nlogn": ref, "faster": bool(math.isfinite(worst) and worst > ref + MARGIN)}
    return out


def _ms(key, v):
    return f"{v:.3f}" if key == "solve_s" else f"{1e3 * v:.3g}"


def format_report(rows, fits, judged, head):
    """The markdown report: header, one table per problem, the exponents, the verdicts."""
    out = [head, ""]
    for problem, f in fits.items():
        rs = [r for r in rows if r["problem"] == problem]
        cols = ["nodes", "converged", "iterations", "evaluations"] + [t for _, t in TIMED] + ["preconditioner kind"]
        cells = [[r["nodes"], "yes" if r["converged"] else "**NO**", r["iterations"], r["evaluations"]]
                 + [_ms(k, r[k]) for k, _ in TIMED] + [r["precondition_kind"]] for r in rs]
        out += [f"### {problem}", "", markdown_table(cols, cells)]
        fit_rows = [[t, fmt(f[k]["all"], ".2f"), fmt(f[k]["large"], ".2f")] for k, t in
                    [("iterations", "iterations"), ("evaluations", "evaluations")] + list(TIMED)]
        out += [f"Fitted exponents (least squares of log against log), {problem}:", "",
                markdown_table(["quantity", f"exponent, {rs[0]['nodes']}-{rs[-1]['nodes']} nodes",
                                f"exponent, N >= {LARGE_N}"], fit_rows)]
    names = dict(TIMED)
    vrows = [[names[k], fmt(v["exponent"], ".2f"), fmt(v["nlogn"], ".2f"), "**yes**" if v["faster"] else "no"]
             for k, v in judged.items()]
    out += ["### Faster than N log N?", "",
            f"The largest exponent over the problems (N >= {LARGE_N} where run, else all N) against the slope of "
            f"N log N over the same node counts; \"yes\" when it exceeds that slope by more than {MARGIN}.", "",
            markdown_table(["piece", "largest fitted exponent", "N log N slope", "faster than N log N"], vrows)]
    return "\n".join(out)


def plot(rows, fits, path):
    """Log-log figure: (a) time per evaluation, (b) iterations and evaluations, (c) solve time,
    (d) the pieces (the bud's, or the first problem's), with N log N and N^2 guides."""
    from energymin.output import style  # lazy: matplotlib only when a figure is drawn

    fig = style.new_figure(2 * style.PANEL_WIDTH + 1.5, 2 * style.PANEL_HEIGHT)
    (ax_e, ax_i), (ax_s, ax_p) = fig.subplots(2, 2)
    problems = list(fits)
    markers = "osD^v"
    for i, problem in enumerate(problems):
        rs = [r for r in rows if r["problem"] == problem]
        n = [r["nodes"] for r in rs]
        look = dict(color=f"C{i}", marker=markers[i % len(markers)])
        ax_e.loglog(n, [1e3 * r["value_and_grad_s"] for r in rs], ls="-", label=f"{problem}: value_and_grad "
                    f"(N^{fits[problem]['value_and_grad_s']['all']:.2f})", **look)
        ax_e.loglog(n, [1e3 * r["per_eval_in_solve_s"] for r in rs], ls="--", mfc="none",
                    label=f"{problem}: solve / evaluations", **look)
        ax_i.loglog(n, [r["iterations"] for r in rs], ls="-", label=f"{problem}: iterations "
                    f"(N^{fits[problem]['iterations']['all']:.2f})", **look)
        ax_i.loglog(n, [r["evaluations"] for r in rs], ls="--", mfc="none", label=f"{problem}: evaluations", **look)
        ax_s.loglog(n, [r["solve_s"] for r in rs], ls="-", label=f"{problem} (N^{fits[problem]['solve_s']['all']:.2f})",
                    **look)
    main = "bud" if "bud" in fits else problems[0]
    rs = [r for r in rows if r["problem"] == main]
    n = numpy.array([r["nodes"] for r in rs], float)
    piece_markers = "osD^v<>p"
    for j, key in enumerate(PIECES):
        slope = f"N^{fits[main][key]['all']:.2f}"
        ax_p.loglog(n, [1e3 * r[key] for r in rs], marker=piece_markers[j], color=f"C{j}",
                    label=f"{dict(TIMED)[key].replace(' (ms)', '')} ({slope})")
    y0 = max(1e3 * rs[0]["self_contact_s"], 1e-3)
    ax_p.loglog(n, y0 * (n * numpy.log(n)) / (n[0] * numpy.log(n[0])), color="0.5", ls=":", label="N log N guide")
    ax_p.loglog(n, y0 * (n / n[0]) ** 2, color="0.5", ls="-.", label="N² guide")
    ax_p.axvline(MAX_DENSE, **style.MARK)
    for ax in (ax_e, ax_i, ax_s, ax_p):
        ax.set_xlabel("nodes $N$")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize="x-small")
    ax_e.set_ylabel("time per evaluation (ms)")
    ax_i.set_ylabel("count per solve (all stages)")
    ax_s.set_ylabel("solve wall time (s)")
    ax_p.set_ylabel("time per call (ms)")
    ax_e.set_title("(a) one energy and gradient evaluation", fontsize=style.TITLE_SIZE)
    ax_i.set_title("(b) L-BFGS iterations and evaluations", fontsize=style.TITLE_SIZE)
    ax_s.set_title("(c) a fresh solve", fontsize=style.TITLE_SIZE)
    ax_p.set_title(f"(d) pieces of a solve and a kinetics step ({main}; dashed: MAX_DENSE)", fontsize=style.TITLE_SIZE)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=style.DPI)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", help="comma-separated node counts (default 100,...,5000)")
    ap.add_argument("--problems", help="comma-separated bench problems (default tether,bud,bleb)")
    ap.add_argument("--repeats", type=int, default=5, help="calls per timed piece (median)")
    ap.add_argument("--solve-repeats", type=int, default=3, help=f"fresh solves per N up to {ONE_SOLVE_ABOVE} nodes")
    measurement.add_common_options(ap, "every solve")
    ap.add_argument("--figure", help="write the log-log figure here (PNG)")
    ap.add_argument("--quick", action="store_true", help="smoke test: 100 and 200 nodes, small_force and bud, one repeat")
    args = ap.parse_args(argv)
    try:
        overrides = measurement.parse_overrides(args.set)
    except ValueError as exc:
        print(f"size_scaling: {exc}", file=sys.stderr)
        return 2
    nodes = QUICK_NODES if args.quick else DEFAULT_NODES
    problems = QUICK_PROBLEMS if args.quick else DEFAULT_PROBLEMS
    repeats, solve_repeats = (1, 1) if args.quick else (args.repeats, args.solve_repeats)
    try:
        if args.nodes:
            nodes = tuple(int(v) for v in args.nodes.split(","))
        if args.problems:
            problems = tuple(p.strip() for p in args.problems.split(","))
    except ValueError:
        print(f"size_scaling: --nodes: comma-separated integers (got {args.nodes!r})", file=sys.stderr)
        return 2
    unknown = [p for p in problems if p not in PROBLEMS or not PROBLEMS[p].solves]
    if unknown or not all(20 <= n <= 20000 for n in nodes):
        print(f"size_scaling: --problems from {','.join(k for k, v in PROBLEMS.items() if v.solves)}, "
              f"--nodes in [20, 20000] (got {','.join(problems)} / {','.join(map(str, nodes))})", file=sys.stderr)
        return 2
    command = measurement.command_line("size_scaling", argv)
    head = measurement.header(command.strip(), overrides, args.blas_threads)
    with measurement.blas_threads(args.blas_threads):
        rows = run(problems, nodes, repeats, solve_repeats, overrides)
    fits = exponents(rows)
    text = format_report(rows, fits, verdicts(rows, fits), head + measurement.end_load())
    if args.figure:
        text += f"\nFigure: {plot(rows, fits, args.figure)}\n"
    return measurement.finish(text, args.markdown)


if __name__ == "__main__":
    sys.exit(main())
