"""Where the time of a solve goes: autograd, numpy, scipy, energymin.

    python benchmarks/profile_solve.py [--nodes 100] [--problems tether,bleb,bud,small_force]
    python benchmarks/profile_solve.py --hessian 100,400,800,1200 [--problems tether,bud] [--schemes forward,structured]
    python benchmarks/profile_solve.py --steps 40 [--problems tether,bleb,bud,small_force] [--scheme forward]

For each bench problem: the wall time of a fresh solve (median of 5), its
energy-and-gradient evaluations, the time of one evaluation (value_and_grad)
against one plain energy evaluation at the solution (median of 200 each),
the number of autograd primitives one evaluation traces, and a cProfile of
one solve with the internal time summed by where the code lives: autograd's
tracer and backward pass, numpy's Python layer, C builtins (numpy's kernels,
called from any of them), scipy (L-BFGS-B and linear algebra), energymin.
The profiler slows Python calls down, so its shares are indicative; the
per-evaluation times are measured without it.

With ``--hessian N,..``: the cost of one Hessian of each ``--schemes``
(:func:`energymin.solvers.hessian.hessian`: central or forward finite
differences, one batched trace of 2n or n + 1 gradients, or the structured
exact one) at the solution of each problem at each node count, against one
value_and_grad there (medians; the schemes' calls interleaved round by
round), and of autograd's exact Hessian (reverse over reverse) up to 200
nodes, with each scheme's error against it.  With ``--steps N``: the
largest error of the finite-difference Hessian, relative to the largest
entry of autograd's exact one, against its step, at each problem's N-node
solution (the choice of :data:`energymin.solvers.hessian.STEP`).
"""

import argparse
import collections
import cProfile
import pstats
import statistics

import autograd.core as core
from autograd import value_and_grad

from energymin.verify.reference_problems import PROBLEMS
from energymin.solvers.equilibrium import solve
from energymin.verify.timing import time_calls


def _where(filename):
    if filename.startswith("~") or filename == "{built-in}" or filename.startswith("<"):
        return "C builtins"
    for key in ("autograd", "scipy", "numpy", "energymin", "threadpoolctl"):
        if f"/{key}/" in filename:
            return key
    return "other Python"


def count_primitives(fun, x):
    """Autograd primitives traced by one value_and_grad of fun at x."""
    counts = collections.Counter()
    init = core.VJPNode.__init__

    def counting(self, value, f, args, kwargs, argnums, parents):
        counts[getattr(f, "__name__", str(f))] += 1
        init(self, value, f, args, kwargs, argnums, parents)

    core.VJPNode.__init__ = counting
    try:
        value_and_grad(fun)(x)
    finally:
        core.VJPNode.__init__ = init
    return sum(counts.values())


def _median_time(f, repeats):
    """Median wall time of ``repeats`` calls of ``f()``, s (verify.timing.time_calls)."""
    return statistics.median(time_calls(f, repeats)[0])


def profile_problem(name, nodes):
    scene = PROBLEMS[name].scene(nodes)
    solve(scene)  # warm up imports and caches
    wall = _median_time(lambda: solve(scene), 5)
    eq = solve(scene)
    prob, x = eq.problem, eq.x
    vg = value_and_grad(prob.energy)
    t_vg = _median_time(lambda: vg(x), 200)
    t_e = _median_time(lambda: prob.energy(x), 200)
    ops = count_primitives(prob.energy, x)
    pr = cProfile.Profile()
    pr.enable()
    solve(scene)
    pr.disable()
    st = pstats.Stats(pr)
    shares = collections.Counter()
    for (filename, _, _), (_, _, tottime, _, _) in st.stats.items():
        shares[_where(filename)] += tottime
    total = sum(shares.values())
    return {
        "problem": name,
        "nodes": nodes,
        "wall_s": wall,
        "evaluations": eq.evaluations,
        "vg_ms": 1e3 * t_vg,
        "energy_ms": 1e3 * t_e,
        "primitives": ops,
        "shares": {k: v / total for k, v in shares.most_common()},
    }


def hessian_cost(name, nodes, repeats=7, schemes=("central", "forward", "structured")):
    """ms per value_and_grad, per Hessian of each scheme (calls interleaved, medians) and (n <= 200) per exact
    autograd Hessian, with each scheme's largest error against it relative to its largest entry."""
    import autograd  # lazy: only this mode uses them
    import numpy
    from energymin.solvers.hessian import hessian

    eq = solve(PROBLEMS[name].scene(nodes))
    prob, x = eq.problem, eq.x
    vg = value_and_grad(prob.energy)
    t_vg = _median_time(lambda: vg(x), 50)
    times = {s: [] for s in schemes}
    for _ in range(repeats):  # one call of each scheme per round: the load is shared
        for s in schemes:
            times[s].append(time_calls(lambda: hessian(prob, x, scheme=s), 1)[0][0])
    t_exact, errors = None, {}
    if x.size <= 200:
        exact_of = autograd.hessian(prob.energy)
        t_exact = _median_time(lambda: exact_of(x), 3)
        exact = numpy.asarray(exact_of(x))
        errors = {s: float(numpy.max(numpy.abs(hessian(prob, x, scheme=s) - exact)) / numpy.max(numpy.abs(exact)))
                  for s in schemes}
    return {"problem": name, "nodes": nodes, "vg_ms": 1e3 * t_vg,
            "ms": {s: 1e3 * statistics.median(t) for s, t in times.items()}, "errors": errors,
            "exact_ms": None if t_exact is None else 1e3 * t_exact}


def step_errors(name, nodes, scheme="central"):
    """max |H_fd(step) - H_exact| / max |H_exact| at the problem's solution, per step."""
    import autograd  # lazy: only this mode uses them
    import numpy
    from energymin.solvers.hessian import hessian

    steps = (1e-3, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 1e-7) if scheme == "central" else (1e-5, 1e-6, 1e-7, 3e-8, 1e-8, 1e-9)
    eq = solve(PROBLEMS[name].scene(nodes))
    exact = numpy.asarray(autograd.hessian(eq.problem.energy)(eq.x))
    scale = numpy.max(numpy.abs(exact))
    return {h: float(numpy.max(numpy.abs(hessian(eq.problem, eq.x, h, scheme=scheme) - exact)) / scale)
            for h in steps}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int, default=100)
    ap.add_argument("--problems", default="tether,bleb,bud,small_force")
    ap.add_argument("--hessian", default="", help="node counts: time the finite-difference Hessian instead")
    ap.add_argument("--steps", type=int, default=0, help="nodes: error of the finite-difference Hessian by step")
    ap.add_argument("--scheme", default="central", choices=("central", "forward"), help="differences of --steps")
    ap.add_argument("--schemes", default="central,forward,structured", help="Hessian schemes of --hessian")
    ap.add_argument("--repeats", type=int, default=7, help="rounds of --hessian (one call of each scheme a round)")
    args = ap.parse_args(argv)
    if args.steps:
        for i, p in enumerate(args.problems.split(",")):
            errors = step_errors(p, args.steps, args.scheme)
            if i == 0:
                print("| problem | nodes | " + " | ".join(f"step {h:g}" for h in errors) + " |")
                print("|---|---:|" + "---:|" * len(errors))
            print(f"| {p} | {args.steps} | " + " | ".join(f"{e:.1e}" for e in errors.values()) + " |", flush=True)
        return
    if args.hessian:
        schemes = args.schemes.split(",")
        print("| problem | nodes | value_and_grad (ms) | " + " | ".join(f"{s} Hessian (ms, gradients)" for s in schemes)
              + " | exact autograd Hessian (ms) | " + " | ".join(f"{s} error" for s in schemes) + " |")
        print("|---|---:|---:|" + "---:|" * (2 * len(schemes) + 1))
        for p in args.problems.split(","):
            for n in (int(v) for v in args.hessian.split(",")):
                r = hessian_cost(p, n, args.repeats, schemes)
                exact = "" if r["exact_ms"] is None else f"{r['exact_ms']:.0f}"
                cost = " | ".join(f"{r['ms'][s]:.1f} ({r['ms'][s] / r['vg_ms']:.1f})" for s in schemes)
                errors = " | ".join(f"{r['errors'][s]:.1e}" if s in r["errors"] else "" for s in schemes)
                print(f"| {p} | {n} | {r['vg_ms']:.2f} | {cost} | {exact} | {errors} |", flush=True)
        return
    rows = [profile_problem(p, args.nodes) for p in args.problems.split(",")]
    cats = ["autograd", "C builtins", "numpy", "scipy", "energymin", "other Python"]
    print("| problem | nodes | solve median (s) | evaluations | value_and_grad (ms) | energy alone (ms) | "
          "autograd primitives | " + " | ".join(f"{c} share" for c in cats) + " |")
    print("|---|---:|---:|---:|---:|---:|---:|" + "---:|" * len(cats))
    for r in rows:
        print(f"| {r['problem']} | {r['nodes']} | {r['wall_s']:.3f} | {r['evaluations']} | {r['vg_ms']:.2f} | "
              f"{r['energy_ms']:.3f} | {r['primitives']} | "
              + " | ".join(f"{100 * r['shares'].get(c, 0.0):.0f}%" for c in cats) + " |")


if __name__ == "__main__":
    main()
