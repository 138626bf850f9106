"""The coarse-to-fine stages solved loosely or to gtol, at each ``--accuracy`` preset.

    python benchmarks/stage_tolerance.py [--repeats 3] [--presets 0.01,0.001,0.0001] [--stage-gtol PRESET|G] [--markdown F]

For each preset and each reference problem of ``energymin bench``: the solve
with every stage at the preset's ``solver.gtol`` ("all at gtol", the path
before ``solver.stage_gtol`` existed) and with the stages before the last at
``--stage-gtol`` (default: the preset's own ``solver.stage_gtol``, or
``sqrt(gtol)`` capped at 1e-2 where the preset has none, to show why it has
none).  Iterations and evaluations over all stages and loops, the worst
relative error against the problem's closed form or fine reference (the
bleb's and the bud's from 400/800/1600 nodes at gtol 1e-8, as
benchmarks/targets.py), and the median time of ``--repeats`` solves, the
two settings alternating.  ``--quick``: the 1% preset, the small force and
the bud, one repeat, references from 400 nodes (a smoke test).
"""

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import measurement  # noqa: E402  (puts this tree first on sys.path)
from targets import references  # noqa: E402
from energymin.scene.accuracy import PRESETS  # noqa: E402
from energymin.scene.changes import with_changes  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.verify.reference_problems import PROBLEMS  # noqa: E402

ALL = ("tether", "small_force", "confined_force", "bleb", "bud")


def loose_gtol(preset, given):
    """The stage tolerance tried at a preset: ``given``, the preset's own, or min(1e-2, sqrt(gtol))."""
    if given is not None:
        return given
    return PRESETS[preset].get("solver.stage_gtol", min(1e-2, math.sqrt(PRESETS[preset]["solver.gtol"])))


def measure(name, preset, stages, repeats, ref):
    """Per stage tolerance of ``stages``: iterations, evaluations, median time and errors of the
    problem at the preset, the settings alternating in each of ``repeats`` rounds."""
    prob = PROBLEMS[name]
    scenes = [with_changes(prob.scene(200), {**PRESETS[preset], "solver.stage_gtol": g}) for g in stages]
    times = [[] for _ in stages]
    last = [None for _ in stages]
    for _ in range(repeats):
        for k, scene in enumerate(scenes):
            t = time.perf_counter()
            last[k] = solve(scene)
            times[k].append(time.perf_counter() - t)
    out = []
    for scene, eq, ts in zip(scenes, last, times):
        values = prob.measure(eq)
        exact = prob.exact(scene, eq) if prob.exact is not None else ref
        out.append({"iterations": int(eq.iterations), "evaluations": int(eq.evaluations),
                    "time": statistics.median(ts), "errors": {q: v / exact[q] - 1.0 for q, v in values.items()},
                    "converged": bool(eq.converged), "tightened": any(s.get("tightened") for s in eq.stages)})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--presets", default="0.01,0.001,0.0001")
    ap.add_argument("--problems", default=",".join(ALL))
    ap.add_argument("--stage-gtol", type=float, help="the loose stages' tolerance (default: see above)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--markdown")
    args = ap.parse_args(argv)
    presets = [0.01] if args.quick else [float(p) for p in args.presets.split(",")]
    problems = ["small_force", "bud"] if args.quick else args.problems.split(",")
    repeats = 1 if args.quick else args.repeats
    if any(p not in PRESETS for p in presets) or any(p not in PROBLEMS for p in problems) or repeats < 1:
        print(f"stage_tolerance: presets among {sorted(PRESETS)}, problems among {sorted(PROBLEMS)}, repeats >= 1",
              file=sys.stderr)
        return 2
    head = measurement.header(measurement.command_line("stage_tolerance", argv).strip())
    refs = references([p for p in problems if PROBLEMS[p].exact is None], 400 if args.quick else 1600, {})
    lines = ["| preset | problem | stages at | iterations | evaluations | median time | worst error | converged |",
             "|---|---|---|---:|---:|---:|---|---|"]
    for preset in presets:
        gtol = PRESETS[preset]["solver.gtol"]
        stage = loose_gtol(preset, args.stage_gtol)
        for name in problems:
            ref = refs[name][0] if name in refs else None
            tight, loose = measure(name, preset, (gtol, stage), repeats, ref)
            for label, r in (("gtol %g" % gtol, tight), ("%g" % stage, loose)):
                worst = max(r["errors"], key=lambda q: abs(r["errors"][q]))
                lines.append(f"| {100 * preset:g}% | {name} | {label} | {r['iterations']} | {r['evaluations']} | "
                             f"{r['time']:.3f} s | {100 * r['errors'][worst]:+.4f}% ({worst}) | "
                             f"{'yes' if r['converged'] else 'no'}{' (tightened)' if r['tightened'] else ''} |")
            print(lines[-2] + "\n" + lines[-1], file=sys.stderr, flush=True)
    text = head + measurement.end_load() + "\n" + "\n".join(lines) + "\n"
    return measurement.finish(text, args.markdown)


if __name__ == "__main__":
    sys.exit(main())
