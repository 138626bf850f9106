"""Helpers shared by the tests: loading a script by path, central differences.

- :func:`load_script` imports an example, paper or benchmark script that is
  not part of the package (examples/*/*.py, examples/paper/*.py,
  benchmarks/*.py) as a module, under a name of its own.
- :func:`central_difference` is the finite-difference reference for
  autograd: the gradient of a scalar function or the Jacobian of a vector
  one, column by column.
"""

import importlib.util
import sys
from pathlib import Path

import numpy

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PAPER = EXAMPLES / "paper"
BENCHMARKS = ROOT / "benchmarks"


def load_script(path, name=None, add_folder_to_path=False):
    """Import the Python file ``path`` as a module and return it.

    Parameters
    ----------
    path : path
        The script (``.py``).
    name : str, optional
        Module name; default ``"script_" + stem``.  Distinct names keep two
        scripts of the same stem apart.
    add_folder_to_path : bool
        Put the script's folder first on ``sys.path`` so that it can import
        its siblings (examples/paper/*.py import ``paperlib``).
    """
    path = Path(path)
    if add_folder_to_path and str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    spec = importlib.util.spec_from_file_location(name or f"script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def central_difference(fun, x, step=1e-6):
    """Central differences of ``fun`` at ``x``, one coordinate at a time.

    Parameters
    ----------
    fun : callable
        ``fun(x)`` returning a float (a gradient is computed) or an (m,)
        array (a Jacobian is computed).
    x : (n,) float
    step : float
        Step in each coordinate; truncation error O(step^2), rounding error
        O(eps |fun| / step).

    Returns
    -------
    (n,) float for a scalar ``fun``, (m, n) float for a vector one
        ``d fun / d x_j`` in column j.
    """
    x = numpy.asarray(x, float)
    cols = []
    for j in range(x.size):
        e = numpy.zeros_like(x)
        e[j] = step
        cols.append((numpy.asarray(fun(x + e), float) - numpy.asarray(fun(x - e), float)) / (2.0 * step))
    return numpy.stack(cols, axis=-1)


def random_distribution(n, seed=0):
    """A random node distribution: (n,) arclength fractions in a 1:3 range of sizes, summing to 1."""
    dt = numpy.random.default_rng(seed).uniform(0.5, 1.5, n)
    return dt / dt.sum()


def smooth_random_angles(n, seed=0, amp=0.5):
    """Smooth random segment angles, (n,) rad: five sine modes, clipped to |psi| <= 1.2."""
    rng = numpy.random.default_rng(seed)
    t = (numpy.arange(n) + 0.5) / n
    psi = sum(amp / k * rng.standard_normal() * numpy.sin(numpy.pi * k * t) for k in range(1, 6))
    return numpy.clip(psi, -1.2, 1.2)
