"""Cold start: wall time of ``import energymin`` and of ``energymin check``, medians of runs.

    python benchmarks/cold_start.py [--repeats 5] [--scene examples/tether/tether.toml] [--tree PATH ...]

Each run is a new Python process (``sys.executable``) with ``PYTHONPATH`` set
to a source tree, so nothing is cached in the interpreter; the runs of the
trees alternate, so that a busy machine slows them alike.  ``--tree`` adds
another checkout to compare with, e.g. an earlier commit unpacked by
``git archive COMMIT energymin examples | tar -x -C /tmp/old``.  The
heavy packages each command loads are listed beside its time (the public
face and the command line are meant to start without scipy or matplotlib:
tests/test_api.py asserts it).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "scipy", "matplotlib", "autograd", "trimesh", "pandas")
#: Prints the heavy packages loaded after the command (stdout silenced up to then).
PROBE = """
import contextlib, io, json, runpy, sys
with contextlib.redirect_stdout(io.StringIO()):
    if len(sys.argv) > 1:
        sys.argv = ["energymin", "check", sys.argv[1]]
        try:
            runpy.run_module("energymin", run_name="__main__")
        except SystemExit:
            pass
    else:
        import energymin
print(json.dumps(sorted({m.split(".")[0] for m in sys.modules} & set(%r))))
""" % (HEAVY,)


def _commands(scene):
    return {"import energymin": ["-c", "import energymin"],
            "energymin check": ["-m", "energymin", "check", scene]}


def measure(trees, scene, repeats):
    """Wall times, (tree, command) -> list of s, and the heavy packages each command loads."""
    times = {(t, c): [] for t in trees for c in _commands(scene)}
    for _ in range(repeats):
        for tree in trees:
            env = dict(os.environ, PYTHONPATH=str(tree))
            for name, args in _commands(scene).items():
                start = time.perf_counter()
                subprocess.run([sys.executable, *args], cwd=tree, env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, check=True)
                times[tree, name].append(time.perf_counter() - start)
    loaded = {}
    for tree in trees:
        env = dict(os.environ, PYTHONPATH=str(tree))
        for name, extra in (("import energymin", []), ("energymin check", [scene])):
            out = subprocess.run([sys.executable, "-c", PROBE, *extra], cwd=tree, env=env, capture_output=True,
                                 text=True, check=True).stdout
            loaded[tree, name] = json.loads(out.strip().splitlines()[-1])
    return times, loaded


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scene", default="examples/tether/tether.toml", help="relative to each tree")
    ap.add_argument("--tree", action="append", default=[], help="another source tree to time (repeatable)")
    args = ap.parse_args(argv)
    trees = [ROOT] + [Path(t).resolve() for t in args.tree]
    times, loaded = measure(trees, args.scene, args.repeats)
    for (tree, name), values in times.items():
        runs = ", ".join(f"{v:.3f}" for v in values)
        print(f"{tree}  {name:17s} median {statistics.median(values):.3f} s ({runs}); "
              f"loads {', '.join(loaded[tree, name]) or 'none of ' + '/'.join(HEAVY)}")
    print(f"load average {', '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
