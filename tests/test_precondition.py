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


# --- The O(n) factor of the Gauss-Newton estimate (energymin.solvers.gauss_newton_factor) ---

#: Nodes of the shapes below: 239 unknowns, past precondition.FACTOR_FROM,
#: so that the Preconditioner takes the structured factor.
FACTOR_NODES = 240


@functools.lru_cache(maxsize=None)
def solved_large(name):
    d = dict(SOLVED[name], mesh={"nodes": FACTOR_NODES})
    return solve(scene_from_dict(d))


def _structured(prob, x):
    pre = precondition.Preconditioner(prob, x)
    assert pre.kind == "gauss-newton" and pre._factor is not None  # not the dense route
    return pre

def _factor_matrix(pre):
    """S of x = x0 + S y, (n, size), column by column."""
    return np.column_stack([pre.to_x(e) - pre.x0 for e in np.eye(pre.x0.size)])


@pytest.mark.parametrize("name", list(SOLVED))
def test_the_factor_is_a_square_root_of_the_inverse_estimate(name):
    """S S^T = M^-1 for the dense estimate M of the same terms, and the gradient
    map is S's transpose: on a bud (tridiagonal bending only), a linker-confined
    force (weights on every height) and a tether (vertical segments, whose
    l cos psi vanish, and the pole's weight)."""
    eq = solved_large(name)
    prob, x = eq.problem, np.asarray(eq.x, float)
    pre = _structured(prob, x)
    M = precondition.gauss_newton(prob, x) / prob.kappa
    M = M + 1e-10 * np.diag(np.diag(M))
    S = _factor_matrix(pre)
    assert rel(S @ S.T @ M, np.eye(x.size)) < 1e-7
    gradient_map = np.column_stack([pre.gradient(e) for e in np.eye(x.size)])
    assert np.allclose(gradient_map, S.T, rtol=0, atol=1e-12 * np.abs(S).max())


@pytest.mark.parametrize("name", list(SOLVED))
def test_the_factor_is_the_dense_cholesky_factor(name):
    """L^-1 g and L^-T y of the structured recursion are the dense Cholesky
    factor's (scipy.linalg.cholesky of the same regularised M), to rounding."""
    eq = solved_large(name)
    prob, x = eq.problem, np.asarray(eq.x, float)
    pre = _structured(prob, x)
    M = precondition.gauss_newton(prob, x) / prob.kappa
    L = cholesky(M + 1e-10 * np.diag(np.diag(M)), lower=True)
    g = np.random.default_rng(1).normal(size=x.size)
    assert rel(pre.gradient(g), solve_triangular(L, g, lower=True)) < 1e-10
    assert rel(pre.to_x(g) - x, solve_triangular(L, g, lower=True, trans="T")) < 1e-10


def test_the_factor_holds_where_segments_are_vertical_and_weights_vanish():
    """Vertical segments (l cos psi = 0, a tether's tube) and near-vertical ones,
    with node weights zero on half the nodes: M positive definite, and the
    structured factor still gives S S^T = M^-1 and M^-1 g."""
    from energymin.physics.terms import GaussNewton
    from energymin.solvers.gauss_newton_factor import GaussNewtonFactor
    rng = np.random.default_rng(3)
    n = 80
    slope = rng.uniform(0.5, 2.0, n) * np.where(np.arange(n) % 3 == 0, 1e-9, 1.0)
    slope[10:30] = 0.0  # vertical
    main, below = rng.uniform(1.0, 2.0, n), rng.uniform(-1.0, 1.0, n)
    area = rng.uniform(0.5, 1.5, n + 1)
    estimate = GaussNewton(diagonal=area[:-1] * main**2 + area[1:] * below**2,
                           superdiagonal=area[1:-1] * below[:-1] * main[1:],
                           heights=np.where(np.arange(n + 1) % 2 == 0, rng.uniform(0.0, 5.0, n + 1), 0.0))
    dz = -np.triu(np.ones((n + 1, n))) * slope[None, :]
    dH = np.zeros((n + 1, n))
    dH[np.arange(n), np.arange(n)] = main
    dH[np.arange(n) + 1, np.arange(n)] = below
    M = (dH.T * area) @ dH + dz.T @ (dz * estimate.heights[:, None])
    M = M + 1e-10 * np.diag(np.diag(M))
    factor = GaussNewtonFactor(estimate, slope)
    S = np.column_stack([factor.step(e) for e in np.eye(n)])
    assert rel(S @ S.T @ M, np.eye(n)) < 1e-8
    g = rng.normal(size=n)
    assert rel(factor.solve(g), np.linalg.solve(M, g)) < 1e-8


@pytest.mark.parametrize("name, amplitude", [("tether", 0.2), ("bud", 0.1)])
def test_lbfgs_takes_the_dense_factors_path(monkeypatch, name, amplitude):
    """The O(n) factor is the dense Cholesky factor of the same estimate (the
    preconditioner until 2026-12-22): L-BFGS takes the same iterates, energy
    by energy.  (Not every start shows it: from the linker-confined shape at
    amplitude 0.2, whose first line search meets a profile crossing the axis,
    two runs with the dense factor itself parted at the second iteration
    after a change of rounding, 2.86e6 against 2.84e6 pN nm.)"""
    from energymin.solvers import minimizer

    eq = solved_large(name)
    x0 = eq.x + amplitude * np.sin(0.37 * np.arange(eq.x.size))
    _structured(eq.problem, x0)
    runs = {"banded": minimizer.minimize(eq.problem, x0, gtol=1e-6)}
    monkeypatch.setattr(precondition, "FACTOR_FROM", 10**9)  # the dense route at every size
    assert precondition.Preconditioner(eq.problem, x0)._factor.__class__.__name__ == "_DenseFactor"
    runs["dense"] = minimizer.minimize(eq.problem, x0, gtol=1e-6)
    banded, dense = runs["banded"], runs["dense"]
    assert banded.converged and dense.converged
    assert abs(banded.iterations - dense.iterations) <= 1 and dense.iterations >= 10, (banded.iterations, dense.iterations)
    k = min(banded.iterations, dense.iterations) - 1
    assert np.allclose(banded.log.energy[:k], dense.log.energy[:k], rtol=1e-11, atol=0)


def test_gauss_newton_beyond_max_dense():
    """Beyond MAX_DENSE unknowns the minimiser keeps the Gauss-Newton change of
    variables (the diagonal one took the 1600-node tether 3017 iterations
    against 187 at 800 nodes, docs/performance.md)."""
    n = precondition.MAX_DENSE + 300
    scene = scene_from_dict(dict(SOLVED["tether"], mesh={"nodes": n + 1}))
    from energymin.physics.model import build_terms as terms_of
    prob = Problem(grid.graded(n, 0.3), scene.membrane.area,
                   terms_of(scene, pole_multiplier=2.0, pole_penalty_weight=5.0), scene.membrane.kappa)
    x = 0.2 * np.sin(np.linspace(0.0, np.pi, n))
    pre = precondition.Preconditioner(prob, x)
    assert pre.kind == "gauss-newton"
    g = np.random.default_rng(0).normal(size=n)
    # S S^T g = M^-1 g, checked through M, which only here is formed densely
    found = prob.gauss_newton(x)
    estimate, lin = found
    M = estimate.dense(lin) / prob.kappa
    M = M + 1e-10 * np.diag(np.diag(M))
    assert rel(M @ (pre.to_x(pre.gradient(g)) - x), g) < 1e-7
