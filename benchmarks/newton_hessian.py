"""Newton with the structured Hessian against Newton with forward differences, in one run.

    python benchmarks/newton_hessian.py [--problems tether,bleb,bud,small_force] [--nodes 100,400,1200]
        [--repeats 3] [--method newton] [--schemes forward,structured]

For each bench problem and node count: fresh solves of the problem's scene
with ``solver.method`` = ``--method``, the Hessian taken by each scheme of
:func:`energymin.solvers.hessian.hessian` in turn (one solve of each
scheme per round, so that both see the same load), and per scheme the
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


def run(problem, nodes, method, schemes, repeats):
    scene = with_changes(PROBLEMS[problem].scene(nodes), {"solver.method": method})
    found = {s: {"times": []} for s in schemes}
    for s in schemes:  # warm up: imports, caches
        use_scheme(s)
        solve(scene)
    for _ in range(repeats):
        for s in schemes:
            use_scheme(s)
            times, _, (eq,) = time_calls(lambda: solve(scene), 1)
            found[s]["times"] += times
            found[s]["eq"] = eq
    rows = []
    load = os.getloadavg()[0]
    for s in schemes:
        eq = found[s]["eq"]
        rows.append([problem, str(nodes), s, f"{statistics.median(found[s]['times']):.3f}", str(eq.iterations),
                     str(getattr(eq, "hessians", 0)), "yes" if eq.converged else "**no**",
                     f"{float(eq.energy['total']):.10g}", f"{load:.2f}"])
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", default="tether,bleb,bud,small_force")
    ap.add_argument("--nodes", default="100,400,1200")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--method", default="newton")
    ap.add_argument("--schemes", default="forward,structured")
    args = ap.parse_args(argv)
    head = ["problem", "nodes", "Hessian", "median (s)", "iterations", "Hessians", "converged", "energy (pN nm)",
            "load"]
    print("| " + " | ".join(head) + " |")
    print("|---|---:|---|---:|---:|---:|---|---:|---:|", flush=True)
    rows = []
    for p in args.problems.split(","):
        for n in (int(v) for v in args.nodes.split(",")):
            for row in run(p, n, args.method, args.schemes.split(","), args.repeats):
                rows.append(row)
                print("| " + " | ".join(row) + " |", flush=True)
    return markdown_table(head, rows)


if __name__ == "__main__":
    main()
