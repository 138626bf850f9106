"""L-BFGS history at the two --accuracy presets (docs/accuracy.md).

    python benchmarks/history_study.py

The tether, bleb and bud at 100 nodes / gtol 1e-4 (the 1% preset) and 400
nodes / gtol 1e-6 (the 0.1% preset), with ``solver.history`` 20, 40 and 80:
median wall time of 5 fresh solves, iterations and evaluations.
"""

import statistics
import time

from energymin.verify.reference_problems import PROBLEMS
from energymin.solvers.equilibrium import solve
from energymin.scene import with_changes


def main():
    print("| problem | history | nodes | gtol | median (s) | iterations | evaluations |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name in ("tether", "bleb", "bud"):
        for history in (20, 40, 80):
            for nodes, gtol in ((100, 1e-4), (400, 1e-6)):
                scene = with_changes(PROBLEMS[name].scene(nodes),
                                     {"solver.gtol": gtol, "solver.history": history})
                times = []
                for _ in range(5):
                    t0 = time.perf_counter()
                    eq = solve(scene)
                    times.append(time.perf_counter() - t0)
                print(f"| {name} | {history} | {nodes} | {gtol:g} | {statistics.median(times):.3f} | "
                      f"{eq.iterations} | {eq.evaluations} |", flush=True)


if __name__ == "__main__":
    main()
