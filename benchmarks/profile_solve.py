"""Where the time of a solve goes: autograd, numpy, scipy, energymin.

    python benchmarks/profile_solve.py [--nodes 100] [--problems tether,bleb,bud,small_force]
    python benchmarks/profile_solve.py --hessian 100,200,400,800 [--problems tether,bud]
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

With ``--hessian N,..``: the cost of one finite-difference Hessian
(:func:`energymin.solvers.hessian.hessian`, one batched trace of 2n
gradients) at the solution of each problem at each node count, against one
value_and_grad there (medians of repeated calls), and of autograd's exact
Hessian (reverse over reverse) up to 200 nodes.  With ``--steps N``: the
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


def hessian_cost(name, nodes, repeats=7):
    """ms per value_and_grad, per batched finite-difference Hessian and (n <= 200) per exact autograd Hessian."""
    import autograd  # lazy: only this mode uses them
    from energymin.solvers.hessian import hessian

    eq = solve(PROBLEMS[name].scene(nodes))
    prob, x = eq.problem, eq.x
    vg = value_and_grad(prob.energy)
    t_vg = _median_time(lambda: vg(x), 50)
    t_h = _median_time(lambda: hessian(prob, x), repeats)
    t_f = _median_time(lambda: hessian(prob, x, scheme="forward"), repeats)
    t_exact = None
    if x.size <= 200:
        exact = autograd.hessian(prob.energy)
        t_exact = _median_time(lambda: exact(x), 3)
    return {"problem": name, "nodes": nodes, "vg_ms": 1e3 * t_vg, "hessian_ms": 1e3 * t_h, "forward_ms": 1e3 * t_f,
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
        print("| problem | nodes | value_and_grad (ms) | batched FD Hessian (ms) | Hessian / value_and_grad | "
              "forward-difference Hessian (ms) | exact autograd Hessian (ms) |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for p in args.problems.split(","):
            for n in (int(v) for v in args.hessian.split(",")):
                r = hessian_cost(p, n)
                exact = "" if r["exact_ms"] is None else f"{r['exact_ms']:.0f}"
                print(f"| {p} | {n} | {r['vg_ms']:.2f} | {r['hessian_ms']:.1f} | {r['hessian_ms'] / r['vg_ms']:.1f} | "
                      f"{r['forward_ms']:.1f} | {exact} |", flush=True)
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
