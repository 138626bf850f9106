"""The structured Hessian: the reduced Hessian of the lifted Lagrangian.

* For every kind of term and scene (bending with and without a coat, a coat
  scaled by a field, tension, whole-patch and region pressure, force, the
  pole penalty, linkers on a non-uniform phi field, a clamped patch) the
  structured Hessian equals autograd's exact Hessian of the energy in the
  angles, and the reduced gradient from the multipliers equals autograd's
  gradient.
* The lifted point satisfies the geometry's constraints, and the sweeps of
  :class:`ConstraintJacobian` invert autograd's Jacobian of the constraints.
* The colouring: the exact Hessian of the Lagrangian (autograd) vanishes
  beyond BAND nodes outside the row and column of L, not at BAND, and the
  coloured products rebuild it; with a band of one the Hessian is wrong.
"""

import numpy as np
import pytest
from autograd import hessian as exact_hessian
from autograd import grad, jacobian, value_and_grad

import autograd.numpy as anp
from energymin.physics.fields import CoatStep, MaterialField
from energymin.physics.terms import bending, force, linkers, pressure, tension
from energymin.solvers.edge import ClampedProblem
from energymin.solvers.hessian import check_hessian, hessian
from energymin.solvers.problem import Problem
from energymin.solvers.reduced_hessian import (BAND, ConstraintJacobian, LiftedEnergy, coloured_products,
                                               lagrangian_hessian, multipliers, structured_hessian)
from test_hessian import AREA, KAPPA, KINDS, dist, material_field, problem_of, smooth_angles

#: Rounding: the structured Hessian is exact, measured within 2e-15 of the
#: largest entry of autograd's at 30 segments for every kind.
EXACT = 1e-12


def full_scene(n, seed=0, clamped=False):
    """Every term at once: a coat, tension, region pressure, linkers on a varying phi, force, pole penalty."""
    dt, x = dist(n, seed), smooth_angles(n, seed)
    p = Problem(dt, AREA).profile(x)
    a = np.asarray(p.a_node)
    terms = {"bending": bending.term(KAPPA, CoatStep(0.01, float(a[n // 3]), 2e4)), "tension": tension.term(0.01),
             "pressure": pressure.term(3e-5, CoatStep(1.0, float(a[n // 2]), 2000.0), pressure.frozen_ring(p)),
             "linkers": linkers.term(0.1, 4e-4, material_field()), "force": force.term(3.0),
             "pole": force.pole_constraint_term(150.0, 12.0, 0.4)}
    if clamped:
        radius = float(np.sum(np.asarray(p.lengths) * np.cos(x)))
        return ClampedProblem(dt=dt, area=AREA, terms=terms, kappa=KAPPA, edge_radius=0.98 * radius), x
    return Problem(dt, AREA, terms, KAPPA), x


def relative(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("kind", KINDS)
def test_structured_hessian_is_autograds_exact_hessian(kind):
    dt, x = dist(seed=1), smooth_angles(seed=1)
    prob = problem_of(kind, dt, x)
    exact = np.asarray(exact_hessian(prob.energy)(x))
    H = structured_hessian(prob, x)
    assert relative(H, exact) <= EXACT, kind
    assert np.array_equal(H, H.T)


@pytest.mark.parametrize("kind", KINDS)
def test_reduced_gradient_from_the_multipliers_is_autograds_gradient(kind):
    dt, x = dist(seed=2), smooth_angles(seed=2)
    prob = problem_of(kind, dt, x)
    lifted = LiftedEnergy(prob)
    y = lifted.lift(x)
    _, g, _ = multipliers(lifted, y)
    e, g_exact = value_and_grad(prob.energy)(x)
    assert abs(lifted.energy(y) - e) <= 1e-13 * abs(e)
    assert relative(g, g_exact) <= EXACT


@pytest.mark.parametrize("clamped", [False, True])
def test_full_scene_through_hessian_and_check_hessian(clamped):
    prob, x = full_scene(40, seed=3, clamped=clamped)
    ok, err = check_hessian(prob, x, rtol=EXACT, scheme="structured")
    assert ok, err


@pytest.mark.parametrize("clamped", [False, True])
def test_lifted_point_satisfies_the_geometry(clamped):
    prob, x = full_scene(20, clamped=clamped)
    lifted = LiftedEnergy(prob)
    y = lifted.lift(x)
    c = np.asarray(lifted.constraints(y))
    n = lifted.n
    size = np.array([y[-1]] * (2 * n) + [AREA] * n + [AREA if not clamped else y[-1]])  # nm, nm, nm^2
    assert np.max(np.abs(c) / size) <= 1e-14


@pytest.mark.parametrize("clamped", [False, True])
def test_constraint_sweeps_invert_autograds_jacobian(clamped):
    prob, x = full_scene(9, clamped=clamped)
    lifted = LiftedEnergy(prob)
    y = lifted.lift(x)
    n = lifted.n
    J = np.asarray(jacobian(lifted.constraints)(y))  # (3n+1, 4n+1)
    c_u, c_psi = J[:, n:], J[:, :n]
    sweeps = ConstraintJacobian(lifted, y)
    rng = np.random.default_rng(5)
    b = rng.standard_normal((3 * n + 1, 3))
    scale = np.max(np.abs(c_u))
    assert np.max(np.abs(c_u @ sweeps.solve(b) - b)) <= 1e-12 * scale * np.max(np.abs(sweeps.solve(b)))
    assert np.max(np.abs(c_u.T @ sweeps.solve_transposed(b) - b)) <= 1e-12 * scale * np.max(
        np.abs(sweeps.solve_transposed(b)))
    assert np.allclose(sweeps.solve(b[:, 0]), sweeps.solve(b)[:, 0], rtol=1e-14, atol=0)
    assert np.array_equal(sweeps.psi_columns(), c_psi)
    assert np.allclose(sweeps.matrix().toarray(), J, rtol=1e-15, atol=0)
    assert np.allclose(sweeps.psi_transposed(b), c_psi.T @ b, rtol=1e-14, atol=0)


def _exact_lagrangian_hessian(lifted, y, lam):
    return np.asarray(exact_hessian(lambda v: lifted.energy(v) + anp.sum(lam * lifted.constraints(v)))(y))


@pytest.mark.parametrize("clamped", [False, True])
def test_the_band_of_the_lagrangian_is_band_nodes_wide(clamped):
    """Outside L's row and column the exact Hessian of Lag vanishes beyond BAND
    nodes and not at BAND; the coloured products give all of it."""
    prob, x = full_scene(14, seed=4, clamped=clamped)
    lifted = LiftedEnergy(prob)
    y = lifted.lift(x)
    lam, _, _ = multipliers(lifted, y)
    W = _exact_lagrangian_hessian(lifted, y, lam)
    distance = np.abs(lifted.node[:, None] - lifted.node[None, :])
    # each entry against the largest of its block of kinds (psi, R, Z, A, L): the units differ
    kinds = np.append(lifted.kind, 4)
    block = np.zeros((5, 5))
    np.maximum.at(block, (kinds[:, None], kinds[None, :]), np.abs(W))
    scale = np.maximum(block[kinds[:, None], kinds[None, :]], 1e-300)
    inner = (np.abs(W) / scale)[:-1, :-1]
    assert np.max(inner[distance > BAND]) <= 1e-13
    assert np.max(inner[distance == BAND]) >= 1e-3
    coloured = lagrangian_hessian(lifted, y, lam).toarray()
    assert np.max(np.abs(coloured - W) / scale) <= 1e-12
    # the gradient read from the trace of the products is F's
    assert np.allclose(coloured_products(lifted, y)[0], grad(lifted.energy)(y), rtol=1e-14, atol=0)


def test_a_band_too_narrow_gives_a_wrong_hessian():
    prob, x = full_scene(30, seed=6)
    exact = np.asarray(exact_hessian(prob.energy)(x))
    assert relative(structured_hessian(prob, x, band=BAND), exact) <= EXACT
    assert relative(structured_hessian(prob, x, band=BAND - 1), exact) >= 1e-6


def test_structured_scheme_takes_no_step():
    prob, x = full_scene(10)
    with pytest.raises(ValueError, match="no step"):
        hessian(prob, x, step=1e-6, scheme="structured")
