"""Timing solves and recording what the timings depend on.

:func:`time_calls` times repeated calls (wall clock with
``time.perf_counter`` and process CPU time with ``time.process_time``);
:func:`machine_facts` records the machine, the load, the library versions,
the thread settings and the state of the code; :func:`format_header` writes
them as a markdown list.
"""

import hashlib
import os
import platform
import subprocess
import time
from importlib.metadata import version
from pathlib import Path

import autograd
import numpy
import scipy

from energymin import __version__

__all__ = ["time_calls", "load_1min", "machine_facts", "format_header"]

#: The energymin package folder: its sources are hashed, and its files that differ
#: from git HEAD listed, in the machine facts.
PACKAGE_DIR = Path(__file__).resolve().parents[1]


def time_calls(run, repeats):
    """Call ``run()`` ``repeats`` times and time each call.

    Parameters
    ----------
    run : callable
        Called with no arguments; a fresh solve each time (no warm start).
    repeats : int

    Returns
    -------
    times : list of float
        Wall time of each call, s (``time.perf_counter``).
    cpu : list of float
        Process CPU time of each call, s (``time.process_time``: less
        sensitive to other load on the machine).
    results : list
        What each call returned.
    """
    times, cpu, results = [], [], []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        results.append(result)
    return times, cpu, results


def load_1min():
    """The 1-minute load average (NaN where the system does not say)."""
    try:
        return float(os.getloadavg()[0])
    except OSError:  # pragma: no cover
        return float("nan")


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _blas():
    try:
        cfg = numpy.show_config(mode="dicts")
        deps = cfg.get("Build Dependencies", {})
        out = []
        for key in ("blas", "lapack"):
            d = deps.get(key, {})
            if d:
                out.append(f"{key}: {d.get('name', '?')} {d.get('version', '')}".strip())
        return "; ".join(out) or "unknown"
    except Exception:
        return "unknown"


def _threadpools():
    try:
        import threadpoolctl  # lazy: an optional speed-up; bench runs without it
    except ImportError:
        return "threadpoolctl not installed"
    info = threadpoolctl.threadpool_info()
    return "; ".join(
        f"{d.get('internal_api', '?')} {d.get('version', '')} ({d.get('num_threads', '?')} threads)" for d in info
    ) or "no thread pools"


def _code_state():
    """git HEAD, the package files that differ from it, and a hash of the package sources."""
    pkg = PACKAGE_DIR
    digest = hashlib.sha256()
    for f in sorted(pkg.rglob("*.py")):
        digest.update(f.relative_to(pkg).as_posix().encode())
        digest.update(f.read_bytes())
    text = f"sources sha256 {digest.hexdigest()[:12]}"
    try:
        def git(*a):
            return subprocess.run(
                ["git", *a], cwd=pkg, capture_output=True, text=True, timeout=10, check=True
            ).stdout

        head = git("rev-parse", "--short", "HEAD").strip()
        dirty = [line[3:] for line in git("status", "--porcelain", "--", ".").splitlines() if line.strip()]
        text = f"git {head}" + (f", uncommitted: {', '.join(dirty)}" if dirty else ", clean") + "; " + text
    except Exception:
        pass
    return text


def machine_facts():
    """What the timings depend on: CPUs, load, library versions, thread settings.

    Returns
    -------
    dict of str -> str
    """

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        affinity = os.cpu_count()
    try:
        autograd_version = version("autograd")
    except Exception:  # pragma: no cover
        autograd_version = getattr(autograd, "__version__", "?")
    try:
        load = "%.2f, %.2f, %.2f" % os.getloadavg()
    except OSError:  # pragma: no cover
        load = "?"
    env = ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

    return {
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "energymin": f"{__version__} ({_code_state()})",
        "cpu": _cpu_model(),
        "cpus (nproc)": f"{affinity} usable of {os.cpu_count()}",
        "load average (1, 5, 15 min) at start": load,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "autograd": autograd_version,
        "BLAS": _blas(),
        "thread pools": _threadpools(),
        "environment": ", ".join(f"{k}={os.environ[k]}" for k in env if k in os.environ) or "none of " + ", ".join(env),
    }


def format_header(facts, command=None):
    """Markdown bullet list of the machine facts (and the command)."""
    lines = []
    if command:
        lines += ["Command:", "", f"    {command}", ""]
    lines += [f"- {k}: {v}" for k, v in facts.items()]
    return "\n".join(lines) + "\n"
