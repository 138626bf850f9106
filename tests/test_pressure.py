"""Pressure on the inner membrane area only (``[pressure] area``).

The load is p sigma(a) n on the region a < pressure.area of the material
coordinate: not conservative, solved by the minimiser as a fixed point of a
frozen ring force (energymin.physics.terms.pressure, docs/model.md).  Checked here:

- the minimiser converges to the BVP's solution of the same load at second
  order in the nodes, on a coat bud with the pressure on the coat;
- the BVP's load is the lab's: the lab's area-parametrised normal force
  balance (the equations of its solve_bvp code, written out below from
  docs/compare.md's conventions) gives the same shape, while the plain
  slab-closure potential (no ring force) does not;
- pressure.area = membrane.area reproduces the whole-patch numbers to rounding;
- the load has no potential: its Jacobian on the minimiser's unknowns is not
  symmetric on a region, and is on the whole patch;
- the term's autograd gradient against finite differences; scene errors.
"""

import numpy
import pytest
from autograd import grad
from scipy.integrate import solve_bvp

from energymin.verify.bvp import solve_scene
from energymin.verify.distance import max_normal_distance
from energymin.solvers.equilibrium import solve
from energymin.solvers.minimizer import check_gradient
from energymin.physics.model import build_terms
from energymin.solvers.problem import Problem
from energymin.scene import SceneError, describe, scene_from_dict, with_changes
from energymin.physics.terms import pressure as pressure_term

from conftest import central_difference

COAT = 50265.0


def _coat_bud(nodes=100, p=1.0e-5, gtol=1e-9):
    return scene_from_dict({
        "name": "pressure_on_coat",
        "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6},
        "mesh": {"nodes": nodes},
        "solver": {"gtol": gtol},
        "curvature": {"value": 0.010, "area": COAT},
        "pressure": {"value": p, "area": COAT},
    })


@pytest.fixture(scope="module")
def reference():
    """The BVP solution (tol 1e-8) from the 200-node minimiser, and that minimiser."""
    scene = _coat_bud(200)
    eq = solve(scene)
    assert eq.converged, eq.message
    res = solve_scene(scene, eq=eq, tol=1e-8)
    assert res.converged, res.message
    return eq, res


def test_minimiser_converges_to_bvp_at_second_order(reference):
    eq200, res = reference
    eq100 = solve(_coat_bud(100))
    assert eq100.converged, eq100.message
    errors = []
    for eq in (eq100, eq200):
        pole = abs(eq.pole_height / res.pole_height - 1.0)
        dist = max_normal_distance(eq.profile.r, eq.profile.z, res.r, res.z) / res.z_max
        energy = abs(eq.energy["total"] / res.energy["total"] - 1.0)
        errors.append((pole, dist, energy))
    # measured: pole 3.8e-4 -> 9.8e-5, distance/z_max 4.6e-4 -> 1.2e-4, energy 1.5e-3 -> 3.5e-4
    for coarse, fine in zip(*errors):
        order = numpy.log2(coarse / fine)
        assert 1.6 < order < 2.6, (errors, order)
    assert errors[1][0] < 2e-4 and errors[1][1] < 2e-4 and errors[1][2] < 1e-3, errors
    # the pressure is a real part of the problem: it lifts the pole by 10% over the coat alone
    assert res.pole_height > 1.05 * solve_scene(with_changes(_coat_bud(200), {"pressure": None}), eq=eq200).pole_height


def _lab_normal_balance(res):
    """Solve the lab's shape equations (normal load p sigma, no tangential load) from ``res``.

    States on the scaled area t = a / (2 pi R0^2): x = r/R0, y = z/R0, psi,
    h = -H R0 (the lab's sign), l = x^2 (h - c)', lam; c = -C R0; the lab's
    boundary conditions x = eps, psi = 0, l = 0 at the pole end and y = 0,
    psi = 0, lam = lambda0 at the edge (its lambda(S) = lambda0).
    Returns the height at the pole end, nm.
    """
    m, scene = res.model, res.scene
    R0, k0 = m.ell, m.kappa
    A2 = 2.0 * numpy.pi * R0**2
    cv, pr = scene.curvature, scene.pressure
    g_c, a_c = A2 / cv.edge_width, cv.area / A2
    g_p, a_p = A2 / pr.edge_width, pr.area / A2
    c0, P = -cv.value * R0, pr.value * R0**3 / k0
    lam0 = scene.membrane.tension * R0**2 / k0

    def coat(t):
        th = numpy.tanh(g_c * (t - a_c))
        return 0.5 * c0 * (1.0 - th), 0.5 * c0 * g_c * (th**2 - 1.0)

    def rhs(t, X):
        x, y, psi, h, l, lam = X
        c, dc = coat(t)
        p = 0.5 * P * (1.0 - numpy.tanh(g_p * (t - a_p)))
        sp = numpy.sin(psi)
        normal = p + 2 * h * ((h - c) ** 2 + lam) - 2 * (h - c) * (h**2 + (h - sp / x) ** 2)
        return numpy.vstack([numpy.cos(psi) / x, sp / x, (2 * x * h - sp) / x**2, l / x**2 + dc,
                             normal, 2 * (h - c) * dc])

    def bc(Xa, Xb):
        return numpy.array([Xa[0] - m.eps, Xb[1], Xa[2], Xb[2], Xa[4], Xb[5] - lam0])

    y = res.sol.y
    t = y[3] / (2.0 * numpy.pi)  # a in ell^2, R0 = ell
    h = -res.H[1:] * R0
    _, dc = coat(t)
    X = numpy.vstack([y[0], y[1], y[2], h, y[0] ** 2 * (numpy.gradient(h, t) - dc), -y[7]])
    keep = numpy.concatenate([[True], numpy.diff(t) > 0])
    with numpy.errstate(all="ignore"):
        sol = solve_bvp(rhs, bc, t[keep], X[:, keep], tol=1e-6, max_nodes=100000)
    assert sol.status == 0, sol.message
    return float(sol.y[1, 0] * R0), float(y[1, 0] * R0)


def test_bvp_load_is_the_labs_normal_load(reference):
    eq, _ = reference
    res = solve_scene(eq.scene, eq=eq, tol=1e-8, edge="paper")
    assert res.converged, res.message
    lab, ours = _lab_normal_balance(res)
    # The two formulations differ by 4e-6 without pressure too (the pole
    # offset's conditions); the pressure's 10% lift is reproduced within that.
    assert abs(lab / ours - 1.0) < 2e-5, (lab, ours)
    lab0, ours0 = _lab_normal_balance(solve_scene(with_changes(eq.scene, {"pressure.value": 0.0}), eq=eq,
                                                  tol=1e-8, edge="paper"))
    assert lab / lab0 > 1.05


def test_slab_closure_alone_is_not_the_load(reference, monkeypatch):
    """Without the ring force the region's potential (a lid at the region's
    edge) cancels almost all of the lift: 273.0 nm against 300.7."""
    eq, res = reference
    import energymin.verify.bvp as bvp

    def slab_only(self, y):
        r, psi, a = y[0], y[2], y[3]
        sig, d1, _ = self.p_step(a)
        p, sp, cp = self.p, numpy.sin(psi), numpy.cos(psi)
        return (p * sig * numpy.pi * r * r * sp, 2 * numpy.pi * p * sig * r * sp, 0.0 * r,
                p * sig * numpy.pi * r * r * cp, p * d1 * numpy.pi * r * r * sp)

    monkeypatch.setattr(bvp._Model, "pressure_parts", slab_only)
    lid = solve_scene(eq.scene, eq=eq, tol=1e-8)
    assert lid.converged
    assert lid.pole_height < 0.95 * res.pole_height


def test_region_as_large_as_the_patch_is_the_whole_patch():
    base = scene_from_dict({
        "name": "p", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6},
        "mesh": {"nodes": 100}, "curvature": {"value": 0.01, "area": COAT}, "pressure": {"value": 2.0e-6},
    })
    region = with_changes(base, {"pressure.area": 4.0e6})
    a, b = solve(base), solve(region)
    assert a.converged and b.converged
    assert b.pole_height == pytest.approx(a.pole_height, rel=1e-12, abs=0)
    for key in a.energy:
        assert b.energy[key] == pytest.approx(a.energy[key], rel=1e-11, abs=1e-12), key
    ra, rb = solve_scene(base, eq=a), solve_scene(region, eq=a)
    assert rb.pole_height == pytest.approx(ra.pole_height, rel=1e-12, abs=0)
    assert rb.energy["pressure"] == pytest.approx(ra.energy["pressure"], rel=1e-9)


def test_fixed_point_value_is_minus_p_v_region(reference):
    """At the fixed point the term's value is -p V_region (int sigma 2 pi r z dr)."""
    eq, res = reference
    step = pressure_term.region(COAT, COAT / 20.0, 4.0e6)
    v = pressure_term.region_volume(eq.profile, step)
    assert eq.energy["pressure"] == pytest.approx(-1.0e-5 * v, rel=1e-3)
    assert eq.energy["pressure"] == pytest.approx(res.energy["pressure"], rel=5e-4)
    # and V_region is neither the whole volume nor the lid-closed one
    assert v < 0.999 * float(eq.profile.volume)


def test_region_load_has_no_potential():
    """The load p sigma n as a generalised force on the minimiser's angles
    (the gradient of the term with R frozen at the current r^2) has a
    symmetric Jacobian on the whole patch (it is -grad of -p V) and a far
    from symmetric one on a region: there is no energy whose gradient it is
    (docs/model.md)."""
    n = 40
    dt = numpy.full(n, 1.0 / n)
    x0 = -0.5 * numpy.sin(numpy.linspace(0.0, numpy.pi, n)) ** 2
    asym = {}
    for area in (4.0e5, COAT):
        scene = scene_from_dict({"name": "s", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e5},
                                 "pressure": {"value": 1e-5, "area": area}})

        def load(x):
            ring = pressure_term.frozen_ring(Problem(dt, scene.membrane.area).profile(x))
            prob = Problem(dt, scene.membrane.area, {"pressure": build_terms(scene, ring=ring)["pressure"]})
            return grad(prob.energy)(x)

        h = 1e-6
        J = central_difference(load, x0, h)
        asym[area] = numpy.linalg.norm(J - J.T) / numpy.linalg.norm(J)
    # measured: 5e-9 (finite differences) on the whole patch, 0.45 on the coat
    assert asym[4.0e5] < 1e-6 and asym[COAT] > 0.1, asym


def test_region_term_gradient():
    scene = _coat_bud(60)
    rng = numpy.random.default_rng(3)
    dt = numpy.full(59, 1.0 / 59)
    x = -0.4 * numpy.sin(numpy.linspace(0, numpy.pi, 59)) + 0.01 * rng.standard_normal(59)
    prob0 = Problem(dt, scene.membrane.area)
    ring = pressure_term.frozen_ring(prob0.profile(x + 0.05))
    terms = {"pressure": build_terms(scene, ring=ring)["pressure"]}  # the pressure term alone
    prob = Problem(dt, scene.membrane.area, terms, scene.membrane.kappa)
    ok, err = check_gradient(prob, x)
    assert ok, err


def test_scene_keys_and_check():
    d = {"membrane": {"kappa": 370.0}, "pressure": {"value": 1e-5, "edge_width": 10.0}}
    with pytest.raises(SceneError, match="pressure.edge_width"):
        scene_from_dict(d)
    d["pressure"]["area"] = 5.0
    with pytest.raises(SceneError, match="wider than the pressure region"):
        scene_from_dict(d)
    d["pressure"] = {"value": 1e-5, "area": 0.0}
    with pytest.raises(SceneError, match="pressure.area"):
        scene_from_dict(d)
    s = _coat_bud()
    assert s.pressure.edge_width == pytest.approx(COAT / 20.0)
    text = describe(s)
    assert "inner area a < 5.026e+04 nm^2" in text and "not conservative" in text
    assert "whole patch" in describe(with_changes(s, {"pressure.area": None}))
    assert "whole patch" in describe(with_changes(s, {"pressure.area": 4.0e6}))
