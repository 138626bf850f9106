"""Cold start: wall time of new processes (``import energymin``, ``energymin check``, ``energymin run``), medians.

    python benchmarks/cold_start.py [--repeats 7] [--scene examples/tether/tether.toml] [--tree PATH ...]

Each run is a new Python process (``sys.executable``) with ``PYTHONPATH`` set
to a source tree, so nothing is cached in the interpreter; the commands and
the trees alternate, so that a busy machine slows them alike.  ``--tree``
adds another checkout to compare with, e.g. an earlier commit unpacked by
``git archive COMMIT energymin examples | tar -x -C /tmp/old``.  Commands:

* ``imports``: ``python -c`` :data:`IMPORTS`, the yardstick of the cold-start
  target of issue 15 (benchmarks/targets.py, its cold row);
* ``import energymin`` and ``energymin check SCENE``;
* ``energymin run SCENE --accuracy 0.01 --quiet`` (the targets' cold row):
  the process, its solve (summary.json's ``wall_time_s``) and the rest,
  start-up and writing, which the row compares with ``imports``;
* ``README``: the README's first command, ``energymin run SCENE -o OUT &&
  energymin plot OUT`` (the scene's own nodes), the two processes together.

Each time is given as wall time and as the CPU time (user and system) of
the process, which a busy machine inflates less.

The heavy packages that ``import energymin`` and ``energymin check`` load
are listed beside their times (the public face and the command line are
meant to start without scipy or matplotlib: tests/test_api.py asserts it).
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The libraries a cold ``energymin run`` is measured against (issue 15: within 0.3 s of importing them).
IMPORTS = "import numpy, scipy.optimize, scipy.linalg, autograd, matplotlib"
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


def tree_env(tree, blas=None):
    """The environment of a process that runs ``tree``'s energymin (BLAS threads limited when ``blas``)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    if blas is not None:
        env["OPENBLAS_NUM_THREADS"] = str(blas)
    return env


def process_cost(args, tree, env):
    """Wall and CPU (user + system) time (s) of ``python ARGS`` run in ``tree``, output discarded."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], cwd=tree, env=env, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def process_time(args, tree, env):
    """Wall time (s) of ``python ARGS`` run in ``tree``, output discarded."""
    return process_cost(args, tree, env)[0]


def cold_run(tree, env, scene):
    """One cold ``energymin run SCENE --accuracy 0.01 --quiet``: (process wall s, process CPU s, its solve s)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        wall, cpu = process_cost(["-m", "energymin", "run", str(scene), "-o", str(out), "--quiet", "--accuracy",
                                  "0.01"], tree, env)
        return wall, cpu, json.loads((out / "summary.json").read_text())["wall_time_s"]


def readme_run(tree, env, scene):
    """The README's first command, ``energymin run SCENE -o OUT && energymin plot OUT``: (wall s, CPU s)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "out")
        run = process_cost(["-m", "energymin", "run", str(scene), "-o", out], tree, env)
        plot = process_cost(["-m", "energymin", "plot", out], tree, env)
        return run[0] + plot[0], run[1] + plot[1]


def measure(trees, scene, repeats):
    """(wall, CPU) times per (tree, command), the run's solves per tree, and the heavy packages loaded."""
    commands = {"imports": lambda tree, env: process_cost(["-c", IMPORTS], tree, env),
                "import energymin": lambda tree, env: process_cost(["-c", "import energymin"], tree, env),
                "energymin check": lambda tree, env: process_cost(["-m", "energymin", "check", scene], tree, env),
                "energymin run": lambda tree, env: cold_run(tree, env, scene),
                "README": lambda tree, env: readme_run(tree, env, scene)}
    times = {(t, c): [] for t in trees for c in commands}
    solves = {t: [] for t in trees}
    for _ in range(repeats):
        for tree in trees:
            env = tree_env(tree)
            for name, command in commands.items():
                value = command(tree, env)
                if name == "energymin run":
                    *value, solve = value
                    solves[tree].append(solve)
                times[tree, name].append(value)
    loaded = {}
    for tree in trees:
        for name, extra in (("import energymin", []), ("energymin check", [scene])):
            out = subprocess.run([sys.executable, "-c", PROBE, *extra], cwd=tree, env=tree_env(tree),
                                 capture_output=True, text=True, check=True).stdout
            loaded[tree, name] = json.loads(out.strip().splitlines()[-1])
    return times, solves, loaded


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--scene", default="examples/tether/tether.toml", help="relative to each tree")
    ap.add_argument("--tree", action="append", default=[], help="another source tree to time (repeatable)")
    args = ap.parse_args(argv)
    trees = [ROOT] + [Path(t).resolve() for t in args.tree]
    print(f"load average at the start {', '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    times, solves, loaded = measure(trees, args.scene, args.repeats)
    for (tree, name), costs in times.items():
        values = [wall for wall, _ in costs]
        runs = ", ".join(f"{v:.3f}" for v in values)
        line = (f"{tree}  {name:17s} median {statistics.median(values):.3f} s ({runs}), "
                f"CPU {statistics.median(cpu for _, cpu in costs):.3f} s")
        if (tree, name) in loaded:
            line += f"; loads {', '.join(loaded[tree, name]) or 'none of ' + '/'.join(HEAVY)}"
        if name == "energymin run":
            startup = [t - s for t, s in zip(values, solves[tree])]
            excess = statistics.median(startup) - statistics.median(wall for wall, _ in times[tree, "imports"])
            line += (f"; its solve {statistics.median(solves[tree]):.3f} s, start-up and writing "
                     f"{statistics.median(startup):.3f} s: {excess:+.3f} s over the imports")
        print(line)
    print(f"load average at the end {', '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
