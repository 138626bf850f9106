"""How often a solve stalls just above its tolerance: the 0.1% preset's tether at perturbed areas.

    python benchmarks/stalls.py [--count 20] [--problem tether] [--accuracy 0.001]

Solves the bench problem at the preset ``--count`` times, with the patch area
changed by k x 1e-12 relative (k = 0, 1, ...): the same physics, another
rounding of every path.  Prints one row per solve (converged, iterations,
the scaled gradient reached, the minimiser's last words) and the count of
converged solves.  Where L-BFGS's line searches fail just above gtol the
minimiser goes on with Newton (energymin.solvers.minimizer._polished); the
rows show how often that happened (a solve that took a Hessian: the
default preconditioner takes none otherwise) and whether it converged.
"""

import argparse

from energymin.scene import accuracy, with_changes
from energymin.solvers.equilibrium import solve
from energymin.verify.reference_problems import PROBLEMS


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().split("\n\n")[0])
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--problem", default="tether", choices=sorted(PROBLEMS))
    ap.add_argument("--accuracy", type=float, default=0.001)
    args = ap.parse_args(argv)
    base = accuracy.apply(PROBLEMS[args.problem].scene(200), args.accuracy)
    print("| k | converged | iterations | scaled gradient | Hessians (Newton after L-BFGS stalled) |")
    print("|---|---|---|---|---|")
    converged = 0
    for k in range(args.count):
        eq = solve(with_changes(base, {"membrane.area": base.membrane.area * (1 + k * 1e-12)}))
        converged += bool(eq.converged)
        print(f"| {k} | {eq.converged} | {eq.iterations} | {eq.scaled_gradient:.3g} | "
              f"{eq.hessians} |", flush=True)
    print(f"\n{converged} of {args.count} converged")


if __name__ == "__main__":
    main()
