"""Newton with the structured Hessian against Newton with forward differences, in one run.

    python benchmarks/newton_hessian.py [--problems tether,bleb,bud,small_force] [--nodes 100,400,1200]
        [--repeats 3] [--methods newton] [--schemes forward,structured]

For each bench problem and node count: fresh solves of the problem's scene
with ``solver.method`` = each of ``--methods``, the Hessian taken by each
scheme of :func:`energymin.solvers.hessian.hessian` in turn (one solve of
each setting per round, so that all see the same load; beyond MAX_DENSE
unknowns Newton takes the sparse KKT step whatever the scheme), and per setting the
median wall time, the iterations, the Hessians taken, whether it converged
and the energy.  The scheme is chosen by replacing the
``minimiser_hessian`` that :mod:`energymin.solvers.newton` and
:mod:`energymin.solvers.precondition` call with one that forces it (a
measurement device, not an option of the package).  The load average is printed with each row.
"""

import argparse
import os
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import measurement  # noqa: E402,F401  (puts this source tree on sys.path)
from measurement import markdown_table  # noqa: E402

from energymin.scene import with_changes  # noqa: E402
from energymin.solvers import hessian as hessian_module  # noqa: E402
from energymin.solvers import newton as newton_module  # noqa: E402
from energymin.solvers import precondition as precondition_module  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.verify.reference_problems import PROBLEMS  # noqa: E402
from energymin.verify.timing import time_calls  # noqa: E402


def use_scheme(scheme):
    """Make the minimisers take their Hessians by ``scheme``."""

    def forced(problem, x):
        return hessian_module.hessian(problem, x, scheme=scheme)

    newton_module.minimiser_hessian = forced
    precondition_module.minimiser_hessian = forced


def run(problem, nodes, methods, schemes, repeats):
    """Rows of the table for one problem and node count: one per method and scheme."""
    settings = [(m, s) for m in methods for s in schemes]
    scenes = {m: with_changes(PROBLEMS[problem].scene(nodes), {"solver.method": m}) for m in methods}
    found = {k: {"times": []} for k in settings}
    for m, s in settings:  # warm up: imports, caches
        use_scheme(s)
        solve(scenes[m])
    for _ in range(repeats):
        for m, s in settings:
            use_scheme(s)
            times, _, (eq,) = time_calls(lambda: solve(scenes[m]), 1)
            found[m, s]["times"] += times
            found[m, s]["eq"] = eq
    rows = []
    load = os.getloadavg()[0]
    for m, s in settings:
        eq = found[m, s]["eq"]
        rows.append([problem, str(nodes), m, s, f"{statistics.median(found[m, s]['times']):.3f}", str(eq.iterations),
                     str(getattr(eq, "hessians", 0)), "yes" if eq.converged else "**no**",
                     f"{float(eq.energy['total']):.10g}", f"{load:.2f}"])
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", default="tether,bleb,bud,small_force")
    ap.add_argument("--nodes", default="100,400,1200")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--methods", default="newton", help="solver.method values, comma-separated")
    ap.add_argument("--schemes", default="forward,structured")
    args = ap.parse_args(argv)
    head = ["problem", "nodes", "method", "Hessian", "median (s)", "iterations", "Hessians", "converged",
            "energy (pN nm)", "load"]
    print("| " + " | ".join(head) + " |")
    print("|---|---:|---|---|---:|---:|---:|---|---:|---:|", flush=True)
    rows = []
    for p in args.problems.split(","):
        for n in (int(v) for v in args.nodes.split(",")):
            for row in run(p, n, args.methods.split(","), args.schemes.split(","), args.repeats):
                rows.append(row)
                print("| " + " | ".join(row) + " |", flush=True)
    return markdown_table(head, rows)


if __name__ == "__main__":
    main()
