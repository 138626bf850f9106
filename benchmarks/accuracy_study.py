"""The speed-accuracy study behind docs/accuracy.md.

    python benchmarks/accuracy_study.py [--quick] [-o DIR]

Two runs of :func:`energymin.verify.bench.run_bench`:

1. *resolution*: every reference problem at 50-800 nodes with the default
   solver and with ``solver.gtol = 1e-4`` (5 repeats): error against nodes
   (orders of convergence) and against time (the Pareto front);
2. *settings*: the solving problems at 100 and 400 nodes with L-BFGS
   history 5/10/20/40, uniform instead of adaptive nodes, the diagonal
   preconditioner, and the trust-region Newton-Krylov method (3 repeats).

Writes DIR/resolution.md, DIR/settings.md (the bench tables), DIR/summary.md
(orders, Pareto fronts, the cheapest setting for 1% and 0.1% per problem),
DIR/resolution.png, DIR/settings.png and DIR/rows.json.
"""

import argparse
import json
import math
import os
from pathlib import Path

import numpy

from energymin.verify import bench
from energymin.verify.reference_problems import DEFAULT_PROBLEMS
from energymin.verify.timing import format_header, machine_facts

RESOLUTION_NODES = (50, 100, 200, 400, 800)
SETTINGS_NODES = (100, 400)
SETTINGS = (
    {},
    {"solver.history": 5},
    {"solver.history": 10},
    {"solver.history": 40},
    {"mesh.distribution": "uniform"},
    {"solver.precondition": "diagonal"},
    {"solver.method": "trust-krylov"},
)
SOLVING = ("tether", "small_force", "confined_force", "bleb", "bud")


def worst_error(row):
    return max(abs(e) for e in row["errors"].values())


def order(rows):
    """Least-squares order of |error| against nodes, per quantity."""
    out = {}
    for q in rows[0]["errors"]:
        n = numpy.array([r["nodes"] for r in rows], float)
        e = numpy.array([abs(r["errors"][q]) for r in rows])
        ok = e > 0
        out[q] = float(-numpy.polyfit(numpy.log(n[ok]), numpy.log(e[ok]), 1)[0]) if ok.sum() >= 2 else math.nan
    return out


def pareto(rows):
    """Rows not beaten on both median time and worst error, fastest first."""
    rows = sorted(rows, key=lambda r: r["median_s"])
    front, best = [], math.inf
    for r in rows:
        if worst_error(r) < best:
            front.append(r)
            best = worst_error(r)
    return front


def cheapest(rows, target):
    ok = [r for r in rows if r["converged"] and worst_error(r) < target]
    return min(ok, key=lambda r: r["median_s"]) if ok else None


def summary(res_rows, set_rows):
    out = ["## Orders of convergence (default solver, least squares over the node counts)", ""]
    out.append("| problem | quantity | order | errors at " + ", ".join(map(str, RESOLUTION_NODES)) + " nodes |")
    out.append("|---|---|---:|---|")
    for (name, label), rs in bench._groups(res_rows).items():
        if label != "default":
            continue
        for q, p in order(rs).items():
            errs = ", ".join(f"{100 * r['errors'][q]:+.3f}%" for r in rs)
            out.append(f"| {name} | {q} | {p:.2f} | {errs} |")
    out += ["", "## Pareto front of worst error against median time (all runs of both studies)", ""]
    out.append("| problem | nodes | settings | median (s) | worst error |")
    out.append("|---|---:|---|---:|---:|")
    allrows = res_rows + set_rows
    for name in dict.fromkeys(r["problem"] for r in allrows):
        for r in pareto([r for r in allrows if r["problem"] == name and r["converged"]]):
            out.append(f"| {name} | {r['nodes']} | {r['label']} | {r['median_s']:.3f} | {100 * worst_error(r):.3f}% |")
    out += ["", "## Cheapest run within 1% and 0.1% (all runs)", ""]
    out.append("| problem | target | nodes | settings | median (s) | worst error |")
    out.append("|---|---|---:|---|---:|---:|")
    for name in dict.fromkeys(r["problem"] for r in allrows):
        for target in (0.01, 0.001):
            r = cheapest([r for r in allrows if r["problem"] == name], target)
            if r is None:
                out.append(f"| {name} | {100 * target:g}% | - | not reached | - | - |")
            else:
                out.append(f"| {name} | {100 * target:g}% | {r['nodes']} | {r['label']} | {r['median_s']:.3f} | "
                           f"{100 * worst_error(r):.3f}% |")
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="two node counts, one repeat (a smoke run)")
    ap.add_argument("-o", "--output", default="accuracy_study", help="output folder")
    args = ap.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    res_nodes = (50, 100) if args.quick else RESOLUTION_NODES
    set_nodes = (60,) if args.quick else SETTINGS_NODES
    repeats = 1 if args.quick else 5
    ref_nodes = 200 if args.quick else bench.DEFAULT_REFERENCE_NODES
    facts = machine_facts()
    res = bench.run_bench(DEFAULT_PROBLEMS, res_nodes, repeats, ref_nodes,
                          settings=({}, {"solver.gtol": 1e-4}))
    settings = SETTINGS[:2] + SETTINGS[-1:] if args.quick else SETTINGS
    sets = bench.run_bench(SOLVING, set_nodes, max(1, repeats - 2), ref_nodes, settings=settings)
    try:
        facts["load average (1, 5, 15 min) at end"] = "%.2f, %.2f, %.2f" % os.getloadavg()
    except OSError:  # pragma: no cover
        pass
    command = "python benchmarks/accuracy_study.py" + (" --quick" if args.quick else "") + f" -o {args.output}"
    (out / "resolution.md").write_text(format_header(facts, command) + "\n" + bench.format_table(res))
    (out / "settings.md").write_text(format_header(facts, command) + "\n" + bench.format_table(sets))
    (out / "summary.md").write_text(summary(res, sets))
    bench.plot_bench(res, out / "resolution.png")
    bench.plot_bench(sets, out / "settings.png")
    (out / "rows.json").write_text(json.dumps({"resolution": res, "settings": sets}, indent=1, default=str))
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
