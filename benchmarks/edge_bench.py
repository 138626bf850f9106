"""`energymin bench`'s tether and bleb under both edge conditions (docs/cross-validation.md).

    python benchmarks/edge_bench.py [--nodes 100,400]

For each problem and node count: the bench's measures (tube radius and
holding force for the tether, pole height and energy for the bleb) under
membrane.edge = "frame" and "paper", their relative change, and for the
tether the distance from the closed forms R0 = sqrt(kappa/(4 lambda0)),
f0 = 2 pi sqrt(kappa lambda0).  The bleb's sparse linker layer holds no
bleb under "paper": that solve stops, and says why.
"""

import argparse
import time

from energymin.verify.reference_problems import PROBLEMS
from energymin.solvers.equilibrium import solve
from energymin.scene import with_changes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", default="100,400", help="comma-separated node counts")
    args = ap.parse_args(argv)
    for name in ("tether", "bleb"):
        pb = PROBLEMS[name]
        for n in (int(k) for k in args.nodes.split(",")):
            vals = {}
            for edge in ("frame", "paper"):
                sc = with_changes(pb.scene(n), {"membrane.edge": edge})
                t0 = time.perf_counter()
                eq = solve(sc)
                wall = time.perf_counter() - t0
                vals[edge] = pb.measure(eq)
                print(f"{name} {n} {edge}: converged {eq.converged}, "
                      + ", ".join(f"{k} {v:.8g}" for k, v in vals[edge].items()) + f", {wall:.1f} s"
                      + ("" if eq.converged else f" ({eq.message})"), flush=True)
            print("  paper / frame - 1: " + ", ".join(f"{k} {vals['paper'][k] / vals['frame'][k] - 1:.2e}"
                                                    for k in vals["frame"]))
            if pb.exact is not None:
                exact = pb.exact(pb.scene(n), eq)
                for edge in vals:
                    print(f"  {edge} / closed form - 1: "
                          + ", ".join(f"{k} {vals[edge][k] / exact[k] - 1:.2e}" for k in exact))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
