"""The energy and gradient of the bench problems in two copies of the package.

    python benchmarks/same_energy.py OTHER_TREE [--nodes 100,400]

For a rewrite of the energy that must keep the discrete model (issue 15's
fused expressions): the bench problems (tether, bud, bleb, small force,
confined force) are solved with OTHER_TREE's package (a folder holding an
``energymin``, e.g. ``git archive 2de51f1 energymin | tar -x -C /tmp/base``),
their problems written down as plain data (node distribution, area, the
terms' parameters, the solution x), and both packages evaluate the same
problems at x: the energy and each term (relative to the other tree's), the
gradient at a profile perturbed by 0.01 rad (at x itself it vanishes to
rounding), relative to its largest entry, and a batch of three perturbed
profiles.  Each tree runs in its own process (``PYTHONPATH``).
"""

import argparse
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy

PROBLEM_NAMES = ("tether", "bud", "bleb", "small_force", "confined_force")
HERE = Path(__file__).resolve()


def _plain(value):
    """A field or step as a tuple (its class name and arguments); anything else as it is."""
    from energymin.physics.fields import CoatStep, MaterialField, UniformField

    if isinstance(value, CoatStep):
        return ("CoatStep", value.value, value.area, value.width)
    if isinstance(value, MaterialField):
        return ("MaterialField", value.a, value.values)
    if isinstance(value, UniformField):
        return ("UniformField", value.value)
    return value


def _field(value):
    """The inverse of :func:`_plain`, in this process's package."""
    from energymin.physics import fields

    if isinstance(value, tuple) and value and value[0] in ("CoatStep", "MaterialField", "UniformField"):
        return getattr(fields, value[0])(*value[1:])
    return value


def dump(nodes, path):
    """Solve each problem, write its data (the terms' parameters read from their closures)."""
    from energymin.solvers.equilibrium import solve
    from energymin.verify.reference_problems import PROBLEMS

    out = {}
    for name in PROBLEM_NAMES:
        for n in nodes:
            eq = solve(PROBLEMS[name].scene(n))
            prob = eq.problem
            terms = {}
            for key, term in prob.terms.items():
                code = term.energy.__code__
                terms[key] = (Path(code.co_filename).stem, code.co_names,
                              {v: _plain(c.cell_contents) for v, c in zip(code.co_freevars, term.energy.__closure__)})
            out[(name, n)] = dict(dt=prob.dt, area=prob.area, kappa=prob.kappa,
                                  edge_radius=getattr(prob, "edge_radius", None), terms=terms, x=eq.x)
    with open(path, "wb") as f:
        pickle.dump(out, f)


def _problem(data):
    from energymin.physics.terms import bending, force, linkers, pressure, tension
    from energymin.solvers.edge import ClampedProblem
    from energymin.solvers.problem import Problem

    terms = {}
    for key, (module, names, free) in data["terms"].items():
        v = {k: _field(x) for k, x in free.items()}
        if module == "force" and "pole_constraint" in names:
            terms[key] = force.pole_constraint_term(v["height"], v["multiplier"], v["penalty_weight"])
        elif module == "force":
            terms[key] = force.term(v["force"])
        elif module == "bending":
            terms[key] = bending.term(v["kappa"], v["coat"])
        elif module == "tension":
            terms[key] = tension.term(v["tension"])
        elif module == "pressure":
            terms[key] = pressure.term(v["pressure"], v.get("step"), v.get("ring"))
        elif module == "linkers":
            terms[key] = linkers.term(v["stiffness"], v["density"], v["phi"])
        else:
            raise ValueError(f"same_energy: unknown term module {module!r}")
    if data["edge_radius"] is not None:
        return ClampedProblem(dt=data["dt"], area=data["area"], terms=terms, kappa=data["kappa"],
                              edge_radius=data["edge_radius"])
    return Problem(data["dt"], data["area"], terms, data["kappa"])


def evaluate(problems_path, path):
    """Energy, terms, the gradient at a perturbed profile and a batch energy of each problem."""
    from autograd import value_and_grad

    with open(problems_path, "rb") as f:
        problems = pickle.load(f)
    out = {}
    for key, data in problems.items():
        prob, x = _problem(data), data["x"]
        X = x + 0.01 * numpy.random.default_rng(0).standard_normal((3, x.size))
        out[key] = (float(prob.energy(x)), numpy.asarray(value_and_grad(prob.energy)(X[0])[1]),
                    numpy.asarray(prob.energy(X)), prob.breakdown(x))
    with open(path, "wb") as f:
        pickle.dump(out, f)


def _run(tree, *args):
    env = dict(os.environ, PYTHONPATH=str(tree))
    subprocess.run([sys.executable, str(HERE), *args], env=env, check=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("other", nargs="?", help="folder holding the other energymin")
    ap.add_argument("--nodes", default="100,400")
    ap.add_argument("--dump", help=argparse.SUPPRESS)
    ap.add_argument("--evaluate", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.dump:
        return dump([int(v) for v in args.nodes.split(",")], args.dump)
    if args.evaluate:
        return evaluate(*args.evaluate)
    this = HERE.parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        problems, theirs, ours = (Path(tmp) / name for name in ("problems", "theirs", "ours"))
        _run(args.other, "--dump", str(problems), "--nodes", args.nodes)
        _run(args.other, "--evaluate", str(problems), str(theirs))
        _run(this, "--evaluate", str(problems), str(ours))
        with open(theirs, "rb") as f:
            a = pickle.load(f)
        with open(ours, "rb") as f:
            b = pickle.load(f)
    print("| problem | nodes | energy | largest term | gradient | batch |")
    print("|---|---:|---:|---:|---:|---:|")
    for (name, n), (ea, ga, Ea, pa) in a.items():
        eb, gb, Eb, pb = b[(name, n)]
        term = max(abs(pa[k] - pb[k]) / abs(pa[k]) for k in pa if k != "total" and pa[k] != 0.0)
        print(f"| {name} | {n} | {abs(ea - eb) / abs(ea):.1e} | {term:.1e} | "
              f"{numpy.max(numpy.abs(ga - gb)) / numpy.max(numpy.abs(ga)):.1e} | {numpy.max(numpy.abs(Ea - Eb) / numpy.abs(Ea)):.1e} |")


if __name__ == "__main__":
    main()
