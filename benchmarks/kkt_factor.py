"""The sparse KKT factorisation of Newton beyond MAX_DENSE: its fill and time by size.

    python benchmarks/kkt_factor.py [--problems bud,small_force] [--nodes 2000,5000] [--repeats 3] [--colamd]

For each bench problem: its 200-node equilibrium's angles carried to a
graded distribution of each ``--nodes`` segments (as a refinement stage
would start), the KKT matrix of :mod:`energymin.solvers.kkt_newton` at that
point (unshifted, tau = 0), and the LU that ``kkt_newton`` takes (node-by-node
order, no pivoting): its factor entries and the median time of the
factorisation, beside the median time of a whole ``kkt_direction`` (the
coloured trace, the multipliers, W, the factorisation and the refinement).
``--colamd`` adds scipy's default column order with partial pivoting, for
comparison (slow: seconds at 2000 nodes).
"""

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import measurement  # noqa: E402,F401  (puts this source tree on sys.path)
from measurement import markdown_table  # noqa: E402

from scipy.sparse import bmat  # noqa: E402
from scipy.sparse.linalg import splu  # noqa: E402

from energymin.solvers import grid  # noqa: E402
from energymin.solvers import kkt_newton as kkt  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.verify import reference_problems  # noqa: E402


def kkt_matrix(problem, x):
    """The unshifted KKT matrix in kkt_newton's node-by-node order (CSC)."""
    _, _, A, augmented, order = kkt.kkt_blocks(problem, x)
    return bmat([[augmented, A.T], [A, None]], format="csr")[order][:, order].tocsc()


def timed(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="bud,small_force")
    ap.add_argument("--nodes", default="2000,5000")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--colamd", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for name in args.problems.split(","):
        eq = solve(getattr(reference_problems, name)(200))
        for n in (int(v) for v in args.nodes.split(",")):
            dt = grid.graded(n, 0.2)
            x = grid.resample_angles(eq.problem.dt, eq.x, dt)
            problem = replace(eq.problem, dt=dt)
            K = kkt_matrix(problem, x)
            t_lu, lu = timed(lambda: splu(K, permc_spec="NATURAL", diag_pivot_thresh=0.0), args.repeats)
            t_dir, _ = timed(lambda: kkt.kkt_direction(problem, x, problem.hessian_diagonal(x)), args.repeats)
            row = [name, str(n), str(K.shape[0]), str(K.nnz), str(lu.L.nnz + lu.U.nnz), f"{1e3 * t_lu:.1f}",
                   f"{t_dir:.3f}"]
            if args.colamd:
                t_c, lu_c = timed(lambda: splu(K), 1)
                row += [str(lu_c.L.nnz + lu_c.U.nnz), f"{t_c:.2f}"]
            rows.append(row)
            print(" ".join(row), file=sys.stderr, flush=True)
    header = ["problem", "segments", "KKT size", "KKT entries", "LU entries", "LU (ms)", "kkt_direction (s)"]
    if args.colamd:
        header += ["COLAMD LU entries", "COLAMD LU (s)"]
    print(markdown_table(header, rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
