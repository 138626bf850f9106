"""The Gauss-Newton Hessian estimates (energymin.solvers.precondition, the
terms' ``.hessian_estimate`` and Problem.hessian_estimates) against the exact
Hessian from autograd.

- At the flat patch (x = 0) every residual vanishes (H = 0, z = 0, the pole
  gap and the tension's second-order area are exact quadratics, and the
  segment lengths do not move to first order): there the Gauss-Newton
  matrix of each term *is* its Hessian, to rounding.
- On solved shapes (a coat bud, a linker-confined force, a tether held by
  its pole) the estimate stays close to the Hessian, and the change of
  variables it defines brings the Hessian's condition number down by one to
  five orders of magnitude (measured: 2.3e3 -> 65, 5.2e5 -> 1.004, 557 -> 4.1
  at 60 nodes; ``python -m pytest tests/test_precondition.py -q``).
"""

import functools

import numpy as np
import pytest
from autograd import hessian
from scipy.linalg import cholesky, solve_triangular

from energymin.solvers import grid
from energymin.solvers import precondition
from energymin.solvers.equilibrium import solve
from energymin.physics.model import build_terms
from energymin.solvers.problem import Problem
from energymin.scene import scene_from_dict

N = 30
#: Every term that carries a Gauss-Newton Hessian estimate, with a pole multiplier
#: and penalty so that the pole term is not zero.  No coat: with one, the
#: bending residual H - C is not zero on the flat patch.
SCENE = scene_from_dict({"membrane": {"kappa": 370.26, "tension": 0.01, "area": 4.0e6},
                         "linkers": {"stiffness": 0.1}, "pole": {"height": 100.0}})
TERMS = build_terms(SCENE, pole_multiplier=2.0, pole_penalty_weight=5.0)
CURVED = [name for name, t in TERMS.items() if getattr(t, "hessian_estimate", None)]


def test_every_term_of_the_scene_has_an_estimate():
    # keeps the parametrised checks below from running on an empty list
    # (as they would if the attribute were renamed in one place only)
    assert CURVED == ["bending", "tension", "pole", "linkers"]


def test_a_point_force_has_no_estimate():
    """The point-force energy -F z_0 is linear in z_0: no Gauss-Newton part,
    and with nothing else the preconditioner falls back to the diagonal."""
    scene = scene_from_dict({"membrane": {"kappa": 370.26, "tension": 0.01, "area": 4.0e6},
                             "force": {"value": 1.0}})
    terms = build_terms(scene)
    prob = Problem(grid.graded(N, 0.3), scene.membrane.area, {"force": terms["force"]}, scene.membrane.kappa)
    x = np.zeros(N)
    assert prob.hessian_estimates(x) == {}
    assert precondition.gauss_newton(prob, x) is None
    assert precondition.Preconditioner(prob, x).kind == "diagonal"
    assert np.allclose(hessian(prob.energy)(x), 0.0, atol=1e-9)


def rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.mark.parametrize("name", CURVED)
def test_gauss_newton_is_the_hessian_at_the_flat_patch(name):
    dt = grid.graded(N, 0.3)
    prob = Problem(dt, SCENE.membrane.area, {name: TERMS[name]}, SCENE.membrane.kappa)
    x = np.zeros(N)
    exact = hessian(prob.energy)(x)
    estimate = precondition.gauss_newton(prob, x)
    assert np.all(np.isfinite(exact))
    assert np.linalg.norm(exact) > 0
    assert rel(estimate, exact) < 1e-10, name
    # the same term's entry among all the terms' estimates
    everything = Problem(dt, SCENE.membrane.area, TERMS, SCENE.membrane.kappa).hessian_estimates(x)
    assert list(everything) == CURVED
    assert rel(everything[name], exact) < 1e-10, name


def test_summed_estimate_is_the_hessian_of_the_flat_patch():
    dt = grid.graded(N, 0.3)
    prob = Problem(dt, SCENE.membrane.area, TERMS, SCENE.membrane.kappa)
    x = np.zeros(N)
    assert rel(precondition.gauss_newton(prob, x), hessian(prob.energy)(x)) < 1e-10


SOLVED = {
    "bud": {"membrane": {"kappa_kBT": 90.0, "tension": 0.001}, "curvature": {"value": 0.013, "area": 50265.0}},
    "linkers": {"membrane": {"kappa": 370.26, "tension": 0.01}, "force": {"value": 5.0},
                "linkers": {"stiffness": 0.1, "zeta": 0.01}},
    "tether": {"membrane": {"kappa": 370.26, "tension": 0.01}, "pole": {"height": 1000.0}},
}
#: Largest condition number of the preconditioned Hessian (measured 65, 1.004, 4.1).
COND_LIMIT = {"bud": 200.0, "linkers": 1.1, "tether": 20.0}


@functools.lru_cache(maxsize=None)
def solved(name):
    d = dict(SOLVED[name], mesh={"nodes": 60})
    return solve(scene_from_dict(d))


@pytest.mark.parametrize("name", list(SOLVED))
def test_gauss_newton_on_solved_shapes(name):
    eq = solved(name)
    assert eq.converged, eq.message
    x = np.asarray(eq.x, float)
    exact = hessian(eq.problem.energy)(x)
    estimate = precondition.gauss_newton(eq.problem, x)
    # close to the Hessian (measured 1.6e-2 bud, 3e-7 linkers, 1.2e-2 tether) ...
    assert rel(estimate, exact) < 0.05
    # ... and a good change of variables: L^-1 H L^-T near the identity
    L = cholesky(estimate, lower=True)
    scaled = solve_triangular(L, solve_triangular(L, exact, lower=True).T, lower=True)
    ev = np.linalg.eigvalsh(0.5 * (scaled + scaled.T))
    ev_raw = np.linalg.eigvalsh(exact)
    assert ev_raw.min() > 0 and ev.min() > 0  # a minimum, seen in either variables
    cond, cond_raw = ev.max() / ev.min(), ev_raw.max() / ev_raw.min()
    assert cond < COND_LIMIT[name], (cond, cond_raw)
    assert cond < cond_raw / 20.0, (cond, cond_raw)
