"""Autograd gradients of every energy term against central finite differences.

Each term is checked on its own (a Problem with one term), then composed as
a scene builds it, on smooth random profiles, on profiles touching the pole
(first segments exactly flat, and the flat patch x = 0), and at a profile
whose first segment is nearly vertical.  Gradients must be finite
everywhere: the pole (r = 0) is where 1/r, sqrt and arctan2 produce NaN.
"""

import numpy as np
import pytest
from autograd import grad
from autograd.test_util import check_grads

from energymin.physics import fields
from energymin.physics import model
from energymin.physics.fields import CoatStep, MaterialField, UniformField
from energymin.solvers.minimizer import check_gradient
from energymin.solvers.problem import Problem
from energymin.scene import scene_from_dict
from energymin.physics.terms import bending, force, linkers, pressure, tension
from conftest import random_distribution, smooth_random_angles

from conftest import central_difference

KAPPA = 370.26
N = 30
AREA = 2.0e6  # nm^2: flat radius ~800 nm


def dist(n=N, seed=0):
    return random_distribution(n, seed)


def smooth_angles(n=N, seed=0, amp=0.5):
    return smooth_random_angles(n, seed, amp)


def touching_pole(n=N, seed=0, flat=3):
    """Random angles with the first ``flat`` segments exactly 0 (a flat pole)."""
    psi = smooth_angles(n, seed)
    psi[:flat] = 0.0
    return psi


def near_vertical(n=N, seed=0):
    psi = 0.3 * smooth_angles(n, seed)
    psi[0] = -np.pi / 2 + 1e-3
    return psi


def coat_straddling(dt, x):
    """A coat whose edge lies inside the profile's area range, near the middle."""
    p = Problem(dt, AREA).profile(x)
    a_edge = float(p.a_node[N // 3])
    return CoatStep(0.01, a_edge, a_edge / 10.0)


def random_material_field(seed=0):
    rng = np.random.default_rng(seed)
    a = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.2 * AREA, 25))])
    return MaterialField(a, rng.uniform(0.2, 1.0, a.size))


def terms_for(name, dt, x):
    if name == "bending":
        return {"bending": bending.term(KAPPA)}
    if name == "bending+coat":
        return {"bending": bending.term(KAPPA, coat_straddling(dt, x))}
    if name == "bending+scaled-coat":
        if getattr(fields, "ScaledCoat", None) is None:
            pytest.skip("no ScaledCoat in this version")
        step = coat_straddling(dt, x)
        f = random_material_field(3)
        g = MaterialField(f.a, 0.015 * f.values)  # C from 0.003 to 0.015 1/nm
        return {"bending": bending.term(KAPPA, fields.ScaledCoat(CoatStep(1.0, step.area, step.width), g))}
    if name == "tension":
        return {"tension": tension.term(0.01)}
    if name == "pressure":
        return {"pressure": pressure.term(3e-5)}
    if name == "force":
        return {"force": force.term(7.0)}
    if name == "pole":
        return {"pole": force.pole_constraint_term(150.0, 12.0, 0.4)}
    if name == "linkers-uniform":
        return {"linkers": linkers.term(0.1, 4e-4, UniformField(0.8))}
    if name == "linkers-field":
        return {"linkers": linkers.term(0.1, 4e-4, random_material_field())}
    raise KeyError(name)


TERMS = ["bending", "bending+coat", "bending+scaled-coat", "tension", "pressure", "force", "pole", "linkers-uniform", "linkers-field"]
SHAPES = {"smooth": smooth_angles, "pole-flat": touching_pole, "near-vertical": near_vertical}
# Finite-difference step, rad.  Near the vertical the first node sits at
# r ~ 1e-3 l0, the energy varies on an angle scale of 1e-3 rad, and the
# central-difference truncation error (step/1e-3)^2 needs a smaller step.
STEP = {"near-vertical": 1e-7}

# Terms whose energy is quadratic about the flat patch: zero gradient at x = 0.
ZERO_AT_FLAT = {"bending", "tension", "linkers-uniform", "linkers-field"}


@pytest.mark.parametrize("shape", list(SHAPES))
@pytest.mark.parametrize("name", TERMS)
def test_term_gradient_matches_finite_differences(name, shape):
    dt = dist()
    x = SHAPES[shape]()
    prob = Problem(dt, AREA, terms_for(name, dt, x), KAPPA)
    assert prob.admissible(x)
    g = grad(prob.energy)(x)
    assert np.all(np.isfinite(g)), f"{name} on {shape}: non-finite gradient"
    assert np.max(np.abs(g)) > 0
    ok, err = check_gradient(prob, x, step=STEP.get(shape, 1e-6), rtol=1e-6)
    assert ok, f"{name} on {shape}: max relative error {err:.2e}"


@pytest.mark.parametrize("name", TERMS)
def test_term_gradient_check_grads(name):
    """autograd's own directional (VJP) check, in reverse mode."""
    np.random.seed(11)
    dt = dist(seed=3)
    x = smooth_angles(seed=5)
    prob = Problem(dt, AREA, terms_for(name, dt, x), KAPPA)
    check_grads(prob.energy, modes=["rev"], order=1)(x)


@pytest.mark.parametrize("name", TERMS)
def test_term_gradient_at_flat_patch(name):
    """x = 0: every gradient finite; terms quadratic about the flat patch have a
    zero gradient there, the others agree with finite differences."""
    dt = dist()
    x0 = np.zeros(N)
    prob = Problem(dt, AREA, terms_for(name, dt, smooth_angles()), KAPPA)
    g = grad(prob.energy)(x0)
    assert np.all(np.isfinite(g))
    fd = central_difference(prob.energy, x0)
    if name in ZERO_AT_FLAT:
        assert np.max(np.abs(g)) <= 1e-12 * KAPPA
        assert np.max(np.abs(fd)) <= 1e-6 * KAPPA
    else:
        assert np.max(np.abs(g - fd)) <= 1e-6 * np.max(np.abs(fd)), (g, fd)


def test_bending_with_coat_gradient_at_flat_patch():
    """A coat makes the flat patch a non-stationary point: dE/dpsi = -2 kappa
    sum dH/dpsi int C; FD agrees."""
    dt = dist()
    x0 = np.zeros(N)
    coat = coat_straddling(dt, smooth_angles())
    prob = Problem(dt, AREA, {"bending": bending.term(KAPPA, coat)}, KAPPA)
    g = grad(prob.energy)(x0)
    fd = central_difference(prob.energy, x0)
    assert np.all(np.isfinite(g))
    assert np.max(np.abs(g)) > 1.0
    assert np.max(np.abs(g - fd)) <= 1e-6 * np.max(np.abs(fd))


@pytest.mark.parametrize("shape", list(SHAPES))
def test_linker_field_on_own_nodes_gradient(shape):
    """The solver tabulates phi on the current nodes' area coordinates, so every
    node sits exactly on a table point.  The field is C^1 there but its second
    derivative jumps, so a central difference has an O(step) error (large
    near the vertical, where the first table interval is ~3 nm^2); Richardson
    extrapolation 2 D(s/2) - D(s) removes it and must match autograd."""
    dt = dist(seed=6)
    x = SHAPES[shape](seed=6)
    p = Problem(dt, AREA).profile(x)
    values = np.random.default_rng(6).uniform(0.3, 1.0, p.a_node.size)
    phi = MaterialField(np.asarray(p.a_node), values)
    prob = Problem(dt, AREA, {"linkers": linkers.term(0.1, 4e-4, phi)}, KAPPA)
    g = grad(prob.energy)(x)
    assert np.all(np.isfinite(g))
    s = STEP.get(shape, 1e-6)
    fd = 2.0 * central_difference(prob.energy, x, s / 2) - central_difference(prob.energy, x, s)
    err = np.max(np.abs(g - fd)) / np.max(np.abs(fd))
    assert err <= 1e-6, f"linkers on own nodes, {shape}: max relative error {err:.2e}"


def full_scene(load):
    d = {
        "membrane": {"kappa": KAPPA, "tension": 0.01, "area": AREA},
        "pressure": {"value": 2e-5},
        "curvature": {"value": 0.01, "area": 1e5},
        "linkers": {"stiffness": 0.1},
    }
    d.update(load)
    return scene_from_dict(d)


@pytest.mark.parametrize("phi", ["initial", "field"])
@pytest.mark.parametrize("load", [{"force": {"value": 5.0}}, {"pole": {"height": 120.0}}], ids=["force", "pole"])
@pytest.mark.parametrize("shape", ["smooth", "pole-flat", "near-vertical", "flat"])
def test_composed_problem_gradient(load, phi, shape):
    scene = full_scene(load)
    field = random_material_field(2) if phi == "field" else None
    terms = model.build_terms(scene, field, pole_multiplier=10.0, pole_penalty_weight=0.3)
    expected = {"bending", "tension", "pressure", "linkers"} | ({"force"} if "force" in load else {"pole"})
    assert set(terms) == expected
    dt = dist(seed=4)
    x = np.zeros(N) if shape == "flat" else SHAPES[shape](seed=4)
    prob = Problem(dt, AREA, terms, KAPPA)
    g = grad(prob.energy)(x)
    assert np.all(np.isfinite(g))
    ok, err = check_gradient(prob, x, step=STEP.get(shape, 1e-6), rtol=1e-6)
    assert ok, f"composed {list(terms)} on {shape}: max relative error {err:.2e}"


@pytest.mark.parametrize("psi0", [0.0, 1e-12, -1e-12, -np.pi / 2 + 1e-3, np.pi / 2 - 1e-3])
def test_no_nan_at_the_pole(psi0):
    """Every term together: finite energy and gradient whatever the first angle."""
    scene = full_scene({"force": {"value": 5.0}})
    terms = model.build_terms(scene, random_material_field(1))
    terms["bending"] = bending.term(KAPPA, CoatStep(0.01, 1e5, 5e3))
    prob = Problem(dist(), AREA, terms, KAPPA)
    for x in (np.zeros(N), np.r_[psi0, np.zeros(N - 1)], np.r_[psi0, 0.3 * smooth_angles()[1:]]):
        e = prob.energy(x)
        g = grad(prob.energy)(x)
        assert np.isfinite(e)
        assert np.all(np.isfinite(g)), (psi0, g)
