"""What the measuring scripts of issue 15 share: solver overrides, the report header, fits, tables.

Used by benchmarks/size_scaling.py, bvp_ratio.py and targets.py (each a single
command that writes a markdown report).  Importing this module puts the
source tree that holds it first on ``sys.path``, so that
``python benchmarks/size_scaling.py`` measures this tree's energymin (not an
installed one).

* :func:`parse_overrides` - ``--set solver.method=lbfgs`` options as dotted
  scene changes, checked against the scene schema (the message names the key);
  it lives in :mod:`energymin.verify.overrides`, shared with the extremes suite;
* :func:`header` - the command, the machine facts, the load and the git
  commit (:func:`energymin.verify.timing.machine_facts`), as markdown;
* :func:`fit_exponent` - least-squares slope of log y against log x;
* :func:`nlogn_exponent` - the same slope for y = N log N over the same N, the
  yardstick for "grows faster than N log N";
* :func:`markdown_table` - rows of cells as a markdown table;
* :func:`median_time` - median wall time of repeated calls;
* :func:`blas_threads` - optionally limit BLAS threads for a whole run
  (``--blas-threads``): the minimiser runs its BLAS single-threaded
  (:mod:`energymin.solvers.threads`), but other code (the BVP solver, the
  node distribution) does not, and on busy cores multithreaded OpenBLAS can
  cost more than the rest of a solve.
"""

import math
import os
import shlex
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy  # noqa: E402

from energymin.verify.overrides import check_overrides, parse_overrides  # noqa: E402,F401 (re-exported)
from energymin.verify.timing import format_header, machine_facts, time_calls  # noqa: E402

__all__ = [
    "ROOT",
    "parse_overrides",
    "check_overrides",
    "header",
    "end_load",
    "fit_exponent",
    "nlogn_exponent",
    "markdown_table",
    "median_time",
    "write_text",
    "fmt",
    "blas_threads",
]


def add_common_options(ap, what="every solve"):
    """The options every measuring script takes: ``--set``, ``--blas-threads``, ``--markdown``.

    Parameters
    ----------
    ap : argparse.ArgumentParser
    what : str
        Which solves ``--set`` applies to, for its help text.
    """
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help=f"a solver setting for {what}, e.g. solver.method=lbfgs (repeatable)")
    ap.add_argument("--blas-threads", type=int, help="limit BLAS threads for the whole run (default: as energymin runs)")
    ap.add_argument("--markdown", help="write the report here (default: stdout only)")


def command_line(script, argv):
    """The command that reproduces a run: ``python benchmarks/SCRIPT.py ARGS`` (quoted)."""
    args = argv if argv is not None else sys.argv[1:]
    return f"python benchmarks/{script}.py " + " ".join(shlex.quote(a) for a in args)


def finish(text, markdown):
    """Write the report to ``markdown`` (if given, whole or not at all) and print it; exit status 0."""
    if markdown:
        write_text(markdown, text)
    print(text)
    return 0


def header(command, overrides=None, blas=None):
    """Markdown: the command, the machine facts (load, git commit), the solver overrides, the BLAS limit."""
    facts = machine_facts()
    facts["solver overrides (--set)"] = ", ".join(f"{k}={v}" for k, v in (overrides or {}).items()) or "none"
    facts["BLAS threads (--blas-threads)"] = "not limited (as energymin runs)" if blas is None else f"limited to {blas}"
    facts["benchmarks/ against git HEAD"] = _scripts_state()
    return format_header(facts, command)


def _scripts_state():
    """The benchmark scripts that differ from git HEAD (machine_facts covers the package only)."""
    import subprocess

    try:
        out = subprocess.run(["git", "status", "--porcelain", "--", "."], cwd=Path(__file__).parent,
                             capture_output=True, text=True, timeout=10, check=True).stdout
    except Exception:
        return "unknown (no git)"
    changed = [line[3:] for line in out.splitlines() if line.strip()]
    return ("uncommitted: " + ", ".join(changed)) if changed else "clean"


def end_load():
    """A markdown line with the load average at the end of a run."""
    try:
        return "- load average (1, 5, 15 min) at end: %.2f, %.2f, %.2f\n" % os.getloadavg()
    except OSError:  # pragma: no cover
        return ""


def fit_exponent(x, y):
    """Least-squares slope a of log y = a log x + b over the positive pairs (NaN with fewer than 2)."""
    x, y = numpy.asarray(x, float), numpy.asarray(y, float)
    ok = (x > 0) & (y > 0) & numpy.isfinite(y)
    if ok.sum() < 2:
        return float("nan")
    return float(numpy.polyfit(numpy.log(x[ok]), numpy.log(y[ok]), 1)[0])


def nlogn_exponent(n):
    """The slope :func:`fit_exponent` gives for y = N log N over the node counts ``n``.

    N log N has no single exponent: its local slope is 1 + 1/ln N (1.22 at
    100 nodes, 1.12 at 5000), so a piece "grows faster than N log N" when
    its fitted exponent exceeds this one over the same N.
    """
    n = numpy.asarray(n, float)
    return fit_exponent(n, n * numpy.log(n))


def markdown_table(head, rows):
    """A markdown table: ``head`` a list of column titles, ``rows`` lists of cells (str)."""
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def median_time(run, repeats):
    """Median wall time (s) of ``repeats`` calls of ``run()`` and the last result."""
    times, _, results = time_calls(run, max(1, int(repeats)))
    return float(statistics.median(times)), results[-1]


def write_text(path, text):
    """Write ``text`` to ``path`` (its folder made) through a temporary file: a whole file or none."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def fmt(x, spec=".3g"):
    """A number for a table cell; '-' for None or NaN."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


def blas_threads(limit):
    """A context manager limiting BLAS to ``limit`` threads (None: no limit, as energymin runs)."""
    import contextlib

    if limit is None:
        return contextlib.nullcontext()
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=int(limit), user_api="blas")
