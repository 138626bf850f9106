"""Batched evaluation of the energy and the finite-difference Hessian built on it.

* A batch of K profiles, angles (K, n), gives the K energies (and the K
  gradients) of the single evaluations, for every kind of term.
* :func:`energymin.solvers.hessian.hessian` (central differences of the
  exact gradient, one batched trace) agrees with autograd's exact Hessian
  (reverse over reverse) for every kind of scene, is symmetric before it is
  symmetrised, and has the closed forms of the tension term on a flat patch
  and of the pole penalty at its own height (rank one).
* :func:`energymin.solvers.hessian.modified_cholesky` factors H + tau D with
  tau = 0 for a positive definite H and tau > 0 otherwise.
"""

import numpy as np
import pytest
from autograd import grad, value_and_grad

from energymin.physics.fields import CoatStep, MaterialField, ScaledCoat, UniformField
from energymin.physics.terms import bending, force, linkers, pressure, tension
from energymin.solvers.edge import ClampedProblem
from energymin.solvers.hessian import check_hessian, hessian, modified_cholesky
from energymin.solvers.problem import Problem
from conftest import random_distribution, smooth_random_angles

KAPPA = 370.26
AREA = 2.0e6  # nm^2: flat radius ~800 nm
N = 30


def dist(n=N, seed=0):
    return random_distribution(n, seed)


def smooth_angles(n=N, seed=0, amp=0.5):
    return smooth_random_angles(n, seed, amp)


def material_field(seed=0, low=0.2, high=1.0):
    rng = np.random.default_rng(seed)
    a = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.2 * AREA, 25))])
    return MaterialField(a, rng.uniform(low, high, a.size))


def _coat(dt, x, value=0.01):
    """A coat whose edge lies a third of the way along the profile (in area)."""
    a_edge = float(Problem(dt, AREA).profile(x).a_node[N // 3])
    return CoatStep(value, a_edge, a_edge / 10.0)


def problem_of(kind, dt, x):
    """A problem of one kind of scene, with bending (as every scene has) where it is part of the kind."""
    if kind == "tether":
        terms = {"bending": bending.term(KAPPA), "tension": tension.term(0.01),
                 "pole": force.pole_constraint_term(150.0, 12.0, 0.4)}
    elif kind == "tension":
        terms = {"tension": tension.term(0.01)}
    elif kind == "coat":
        terms = {"bending": bending.term(KAPPA, _coat(dt, x)), "tension": tension.term(0.001)}
    elif kind == "scaled-coat":
        step = _coat(dt, x, 1.0)
        f = material_field(3)
        terms = {"bending": bending.term(KAPPA, ScaledCoat(step, MaterialField(f.a, 0.015 * f.values)))}
    elif kind == "linkers":
        terms = {"bending": bending.term(KAPPA), "linkers": linkers.term(0.1, 4e-4, material_field())}
    elif kind == "pressure":
        terms = {"bending": bending.term(KAPPA), "pressure": pressure.term(3e-5)}
    elif kind == "pressure-region":
        p = Problem(dt, AREA).profile(x)
        step = CoatStep(1.0, float(p.a_node[N // 2]), 2000.0)
        terms = {"bending": bending.term(KAPPA),
                 "pressure": pressure.term(3e-5, step, pressure.frozen_ring(p))}
    elif kind == "force":
        terms = {"bending": bending.term(KAPPA), "force": force.term(7.0)}
    elif kind == "pole":
        terms = {"pole": force.pole_constraint_term(150.0, 12.0, 0.4)}
    elif kind == "clamped":
        terms = {"bending": bending.term(KAPPA, _coat(dt, x)), "tension": tension.term(0.01),
                 "linkers": linkers.term(0.1, 4e-4, UniformField(0.7)), "force": force.term(3.0)}
        radius = float(np.sum(np.asarray(Problem(dt, AREA).profile(x).lengths) * np.cos(x)))
        return ClampedProblem(dt=dt, area=AREA, terms=terms, kappa=KAPPA, edge_radius=0.98 * radius)
    else:
        raise KeyError(kind)
    return Problem(dt, AREA, terms, KAPPA)


KINDS = ["tether", "tension", "coat", "scaled-coat", "linkers", "pressure", "pressure-region", "force", "pole",
         "clamped"]


def random_batch(k, n=N, seed=0):
    """k admissible random profiles, (k, n)."""
    return np.stack([smooth_angles(n, seed + 10 + i, amp=0.3 + 0.1 * i) for i in range(k)])


@pytest.mark.parametrize("kind", KINDS)
def test_batched_energy_and_gradient_equal_single_evaluations(kind):
    dt, x = dist(), smooth_angles()
    prob = problem_of(kind, dt, x)
    X = random_batch(5)
    assert all(prob.admissible(row) for row in X)
    batch = prob.energy(X)
    assert np.shape(batch) == (5,)
    single = np.array([prob.energy(row) for row in X])
    assert np.all(np.abs(batch - single) <= 1e-15 * np.abs(single)), (batch - single) / single
    G = grad(lambda Y: np.sum(prob.energy(Y)))(X)
    G_single = np.stack([value_and_grad(prob.energy)(row)[1] for row in X])
    assert np.max(np.abs(G - G_single)) <= 1e-13 * np.max(np.abs(G_single))


def test_batched_profile_shapes():
    dt = dist()
    X = random_batch(3).reshape(3, 1, N)
    p = Problem(dt, AREA).profile(X)
    assert p.r.shape == p.z.shape == p.H.shape == p.cell_area.shape == (3, 1, N + 1)
    assert np.shape(p.area) == np.shape(p.volume) == np.shape(p.pole_height) == (3, 1)
    # every profile of the batch holds the patch area, and sits on the axis and the plane
    assert np.allclose(p.area, AREA, rtol=1e-13)
    assert np.all(p.r[..., 0] == 0.0) and np.all(p.z[..., -1] == 0.0)


@pytest.mark.parametrize("scheme", ["central", "forward"])
@pytest.mark.parametrize("kind", KINDS)
def test_hessian_matches_autograd_exact_hessian(kind, scheme):
    dt, x = dist(seed=1), smooth_angles(seed=1)
    prob = problem_of(kind, dt, x)
    ok, err = check_hessian(prob, x, rtol=1e-6, scheme=scheme)
    assert ok, f"{kind}, {scheme}: max relative error {err:.2e}"


@pytest.mark.parametrize("n", [20, 40])
def test_hessian_of_a_full_scene_at_two_sizes(n):
    dt, x = dist(n, seed=2), smooth_angles(n, seed=2)
    terms = {"bending": bending.term(KAPPA, CoatStep(0.01, 2e5, 2e4)), "tension": tension.term(0.01),
             "pressure": pressure.term(2e-5), "linkers": linkers.term(0.1, 4e-4, material_field()),
             "pole": force.pole_constraint_term(150.0, 12.0, 0.4)}
    ok, err = check_hessian(Problem(dt, AREA, terms, KAPPA), x, rtol=1e-6)
    assert ok, err


def test_hessian_before_symmetrising_is_symmetric():
    """The columns are differences of the exact gradient: their asymmetry is
    the finite-difference error, not a wrong gradient."""
    dt, x = dist(), smooth_angles()
    prob = problem_of("clamped", dt, x)
    H = hessian(prob, x, symmetrise=False)
    assert np.max(np.abs(H - H.T)) <= 1e-7 * np.max(np.abs(H))
    assert np.array_equal(hessian(prob, x), 0.5 * (H + H.T))


def test_tension_hessian_on_a_flat_patch_is_the_closed_form():
    """E_t = lambda sum_j 4 pi r_mid_j l_j sin^2(psi_j / 2): at psi = 0 the
    factor sin^2 and its slope vanish, so the Hessian is diagonal,
    lambda 2 pi r_mid_j l_j at the flat profile."""
    dt = dist()
    prob = Problem(dt, AREA, {"tension": tension.term(0.01)}, KAPPA)
    x0 = np.zeros(N)
    p = prob.profile(x0)
    r_mid = 0.5 * (p.r[:-1] + p.r[1:])
    expected = np.diag(0.01 * 2.0 * np.pi * r_mid * p.lengths)
    H = hessian(prob, x0)
    assert np.max(np.abs(H - expected)) <= 1e-8 * np.max(expected)


def test_pole_penalty_hessian_at_its_height_is_rank_one():
    """-f gap + mu/2 gap^2 with f = 0 at gap = 0: the Hessian is mu dz0 dz0^T,
    dz0 the gradient of the pole height (lengths following the area)."""
    dt, x = dist(), smooth_angles()
    height = float(Problem(dt, AREA).profile(x).pole_height)
    mu = 0.4
    prob = Problem(dt, AREA, {"pole": force.pole_constraint_term(height, 0.0, mu)}, KAPPA)
    dz0 = grad(lambda y: Problem(dt, AREA).profile(y).pole_height)(x)
    expected = mu * np.outer(dz0, dz0)
    H = hessian(prob, x)
    assert np.max(np.abs(H - expected)) <= 1e-7 * np.max(np.abs(expected))
    s = np.linalg.svd(H, compute_uv=False)
    assert s[1] <= 1e-7 * s[0]


def test_hessian_rejects_what_it_cannot_do():
    prob = problem_of("tension", dist(), smooth_angles())
    with pytest.raises(ValueError, match="MAX_DENSE"):
        hessian(Problem(np.full(1300, 1 / 1300), AREA, prob.terms, KAPPA), np.zeros(1300))
    with pytest.raises(ValueError, match="step"):
        hessian(prob, smooth_angles(), step=0.0)
    with pytest.raises(ValueError, match="scheme"):
        hessian(prob, smooth_angles(), scheme="backward")


def test_hessian_chunks_give_the_same_matrix(monkeypatch):
    from energymin.solvers import hessian as module

    dt, x = dist(), smooth_angles()
    prob = problem_of("coat", dt, x)
    whole = hessian(prob, x)
    monkeypatch.setattr(module, "MAX_ELEMENTS", 7 * (N + 1))  # 7 rows a chunk: 9 chunks, the last short
    chunked = module.hessian(prob, x)
    assert np.max(np.abs(chunked - whole)) <= 1e-12 * np.max(np.abs(whole))
    forward = module.hessian(prob, x, scheme="forward")  # 31 rows: 5 chunks of 7 and one short
    monkeypatch.setattr(module, "MAX_ELEMENTS", 2_000_000)
    assert np.array_equal(forward, module.hessian(prob, x, scheme="forward"))


def test_modified_cholesky():
    rng = np.random.default_rng(4)
    n = 12
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    D = rng.uniform(0.5, 2.0, n)
    spd = Q @ np.diag(rng.uniform(0.1, 3.0, n)) @ Q.T
    L, tau = modified_cholesky(spd, D)
    assert tau == 0.0 and np.allclose(L @ L.T, spd, rtol=0, atol=1e-12)
    indefinite = Q @ np.diag(np.linspace(-1.0, 3.0, n)) @ Q.T
    L, tau = modified_cholesky(indefinite, D)
    assert tau > 0.0
    M = L @ L.T
    assert np.allclose(M, indefinite + tau * np.diag(D), rtol=0, atol=1e-12)
    assert np.min(np.linalg.eigvalsh(M)) > 0.0
    assert modified_cholesky(np.full((n, n), np.nan), D)[0] is None
