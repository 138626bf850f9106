"""Discrete geometry of the polyline profile (energymin.physics.profile, energymin.physics.fields).

Every expected value is a property of the continuous surface (a sphere, a
cylinder, a catenoid, a hemisphere) or an exact identity of the polyline;
convergence orders are measured by a least-squares fit of log(error)
against log(n) and reported in the assertion message.
"""

import numpy as np
import pytest
from scipy.integrate import quad

from energymin.physics import closed_forms
from energymin.physics.fields import CoatStep, MaterialField, UniformField
from energymin.physics.profile import angles_from_points, build_profile, lengths_for_area
from energymin.physics.terms import bending

R = 100.0  # nm
KAPPA = 370.26  # pN nm
NS = (16, 32, 64, 128, 256)


def order_of(ns, errors):
    """Least-squares slope of -log(error) against log(n)."""
    slope = np.polyfit(np.log(np.asarray(ns, float)), np.log(np.asarray(errors, float)), 1)[0]
    return -slope


def graded(n):
    """A smoothly graded parameter in [0, 1]: node spacing varies by a factor ~2.3."""
    u = np.linspace(0.0, 1.0, n + 1)
    return u - 0.4 * np.sin(2.0 * np.pi * u) / (2.0 * np.pi)


def uniform(n):
    return np.linspace(0.0, 1.0, n + 1)


def from_points(r, z, **kw):
    psi, lengths = angles_from_points(r, z)
    return build_profile(psi, lengths, **kw)


def cap(n, theta_max, sign=+1.0, spacing=uniform):
    """Spherical cap of radius R, polar angle up to theta_max, bulging toward sign*z,
    its rim on z = 0, sampled at n + 1 exact nodes from the pole."""
    t = theta_max * spacing(n)
    r = R * np.sin(t)
    z = sign * R * (np.cos(t) - np.cos(theta_max))
    return from_points(r, z, psi_end=-sign * theta_max)


def closed_sphere(n, spacing=uniform):
    t = np.pi * spacing(n)
    r = R * np.sin(t)
    r[-1] = 0.0
    z = R * np.cos(t)
    return from_points(r, z, closed=True, psi_end=-np.pi)


# ------------------------------------------------------------------ sign convention
@pytest.mark.parametrize("sign", [+1.0, -1.0])
def test_cap_mean_curvature_sign_and_value(sign):
    """A cap bulging toward +z has H = +1/R at every node (psi < 0, z_pole > 0);
    toward -z, H = -1/R.  The error is O(h^2) at every node, the pole and the
    rim included."""
    errs = []
    for n in NS:
        p = cap(n, np.deg2rad(60.0), sign)
        if sign > 0:
            assert np.all(p.psi < 0) and p.z[0] > 0
        else:
            assert np.all(p.psi > 0) and p.z[0] < 0
        assert p.c1[0] == p.c2[0]  # pole: both principal curvatures agree, exactly
        assert np.all(np.sign(p.H) == sign)
        errs.append(np.max(np.abs(p.H * R - sign)))
    order = order_of(NS, errs)
    assert errs[-1] < 1e-5, errs
    assert order >= 1.9, f"order of H on a cap {order:.3f}, errors {errs}"


def test_pole_node_curvatures_agree_on_random_profile():
    rng = np.random.default_rng(1)
    psi = 0.4 * rng.standard_normal(40)
    p = build_profile(psi, rng.uniform(5.0, 15.0, 40))
    assert p.c1[0] == p.c2[0]
    assert p.r[0] == 0.0 and p.z[-1] == 0.0


# ------------------------------------------------------------------ closed sphere
@pytest.mark.parametrize("spacing", [uniform, graded], ids=["uniform", "graded"])
def test_closed_sphere_bending_energy_converges_second_order(spacing):
    """The bending term (energymin.physics.terms.bending) -> 4 pi kappa for a closed sphere."""
    exact = closed_forms.sphere_bending_energy(KAPPA)
    errs = []
    for n in NS:
        p = closed_sphere(n, spacing)
        e = bending.energy(p, KAPPA)
        errs.append(abs(e / exact - 1.0))
    order = order_of(NS, errs)
    assert errs[-1] < 1e-4, errs
    assert order >= 1.9, f"order of the sphere's bending energy ({spacing.__name__}) {order:.3f}, errors {errs}"


def test_closed_sphere_energy_independent_of_radius():
    e = []
    for radius in (10.0, 100.0, 1000.0):
        t = np.linspace(0.0, np.pi, 129)
        r = radius * np.sin(t)
        r[-1] = 0.0
        p = from_points(r, radius * np.cos(t), closed=True, psi_end=-np.pi)
        e.append(bending.energy(p, KAPPA))
    assert np.allclose(e, e[0], rtol=1e-12, atol=0)


# ------------------------------------------------------------------ cylinder
def capped_cylinder(radius=R, length=1000.0, n_cap=40, n_tube=50):
    t = np.linspace(0.0, np.pi / 2, n_cap + 1)
    r_cap, z_cap = radius * np.sin(t), radius * np.cos(t)
    r_cap[-1] = radius
    z_tube = -np.linspace(0.0, length, n_tube + 1)[1:]
    r = np.concatenate([r_cap, np.full(n_tube, radius)])
    z = np.concatenate([z_cap, z_tube])
    return from_points(r, z, psi_end=-np.pi / 2), n_cap


def test_cylinder_interior_nodes_exact():
    """On the tube, c1 = 0 and |c2| = 1/R exactly (H = 1/(2R) > 0, an outward
    tube), so the tube's bending energy is the cylinder's, exactly."""
    radius = 73.0
    p, n_cap = capped_cylinder(radius)
    tube = np.arange(n_cap + 1, p.r.size - 1)  # nodes with tube segments on both sides
    assert np.all(p.psi[n_cap:] == -np.pi / 2)
    np.testing.assert_allclose(p.r[tube], radius, rtol=1e-12)
    assert np.max(np.abs(p.c1[tube])) <= 1e-12 / radius
    np.testing.assert_allclose(-p.c2[tube], 1.0 / radius, rtol=1e-12)
    np.testing.assert_allclose(p.H[tube], 0.5 / radius, rtol=1e-12)
    length = np.sum(p.cell_length[tube])
    e = KAPPA * np.sum(p.H[tube] ** 2 * p.cell_area[tube])
    exact = closed_forms.cylinder_bending_energy(KAPPA, radius, length)
    assert e == pytest.approx(exact, rel=1e-12)
    # the end node with psi_end = -pi/2 is a tube node too
    assert p.c1[-1] == 0.0
    assert p.H[-1] == pytest.approx(0.5 / radius, rel=1e-12)


# ------------------------------------------------------------------ catenoid
def catenoid_profile(n, c=50.0, s_max=200.0):
    """A flat disc at the top joined to the catenoid r = c cosh(z/c) (H = 0),
    from one c above its neck over an arclength s_max, sampled uniformly in
    arclength (spacing c/4 at n = 16).  Returns the profile and the indices of
    the catenoid's interior nodes (the kinked junction and the end excluded)."""
    z1 = c
    # catenoid branch with r growing outward and z falling
    s0 = c * np.sinh(z1 / c)
    s = s0 + np.linspace(0.0, s_max, n + 1)
    zz = c * np.arcsinh(s / c)  # parameter along the catenoid, z1 .. z_end
    r_cat = c * np.cosh(zz / c)
    z_cat = -(zz - z1)
    m = 8
    r_disc = np.linspace(0.0, r_cat[0], m + 1)[:-1]
    r = np.concatenate([r_disc, r_cat])
    z = np.concatenate([np.zeros(m), z_cat])
    psi, lengths = angles_from_points(r, z)
    psi_end = -np.arctan(1.0 / np.sinh(zz[-1] / c))
    p = build_profile(psi, lengths, psi_end=psi_end)
    interior = np.arange(m + 1, r.size - 1)
    return p, interior, c


def test_catenoid_mean_curvature_converges_to_zero():
    errs = []
    for n in NS:
        p, interior, c = catenoid_profile(n)
        assert np.all(p.psi[8:] < 0)  # the catenoid piece falls as r grows
        errs.append(np.max(np.abs(p.H[interior])) * c)
    order = order_of(NS, errs)
    assert errs[-1] < 1e-4, errs
    assert order >= 1.9, f"order of H -> 0 on a catenoid {order:.3f}, errors {errs}"


# ------------------------------------------------------------------ areas and volumes
@pytest.mark.parametrize("spacing", [uniform, graded], ids=["uniform", "graded"])
def test_hemisphere_area_and_volume_second_order(spacing):
    ea, ev = [], []
    for n in NS:
        p = cap(n, np.pi / 2, +1.0, spacing)
        assert p.area == pytest.approx(np.sum(p.cell_area), rel=1e-13)
        ea.append(abs(p.area / (2 * np.pi * R**2) - 1.0))
        ev.append(abs(p.volume / (2.0 / 3.0 * np.pi * R**3) - 1.0))
    oa, ov = order_of(NS, ea), order_of(NS, ev)
    assert ea[-1] < 1e-4 and ev[-1] < 1e-4
    assert oa >= 1.9, f"order of the hemisphere area {oa:.3f}"
    assert ov >= 1.9, f"order of the hemisphere volume {ov:.3f}"


def test_cap_volume_sign():
    assert cap(64, 1.0, +1.0).volume > 0
    assert cap(64, 1.0, -1.0).volume < 0
    assert cap(64, 1.0, -1.0).volume == pytest.approx(-cap(64, 1.0, +1.0).volume, rel=1e-12)


def random_profile(n=60, seed=0, amp=0.6):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    psi = sum(amp / k * rng.standard_normal() * np.sin(np.pi * k * t) for k in range(1, 6))
    psi = np.clip(psi, -1.3, 1.3)  # cos psi > 0: r increasing, no crossing
    lengths = rng.uniform(5.0, 20.0, n)
    return psi, lengths


@pytest.mark.parametrize("seed", range(5))
def test_excess_area_identity(seed):
    psi, lengths = random_profile(seed=seed)
    p = build_profile(psi, lengths)
    assert np.all(np.diff(p.r) > 0)
    direct = p.area - np.pi * p.r[-1] ** 2
    assert p.excess_area == pytest.approx(direct, rel=1e-10)
    assert p.excess_area > 0
    # polyline area is the sum of the exact frustum areas
    frustum = np.sum(np.pi * (p.r[:-1] + p.r[1:]) * lengths)
    assert p.area == pytest.approx(frustum, rel=1e-13)


def test_flat_profile():
    lengths = np.random.default_rng(3).uniform(1.0, 10.0, 50)
    p = build_profile(np.zeros(50), lengths)
    assert p.volume == 0.0
    assert np.all(p.H == 0.0) and np.all(p.z == 0.0)
    assert p.excess_area == 0.0
    assert p.area == pytest.approx(np.pi * np.sum(lengths) ** 2, rel=1e-13)


@pytest.mark.parametrize("seed", range(3))
def test_lengths_for_area_prescribes_area(seed):
    rng = np.random.default_rng(seed)
    n = 80
    psi, _ = random_profile(n, seed)
    dt = rng.uniform(0.5, 2.0, n)
    dt /= dt.sum()
    for area in (1e4, 4e7):
        lengths = lengths_for_area(psi, dt, area)
        p = build_profile(psi, lengths)
        assert p.area == pytest.approx(area, rel=1e-12)
        np.testing.assert_allclose(lengths / lengths.sum(), dt, rtol=1e-12)


# ------------------------------------------------------------------ CoatStep
C0, A_COAT, W = 0.0125, 5.0e4, 2.5e3


def quad_c(coat, a, b, power):
    f = lambda x: coat.at(np.array([x]))[0] ** power
    pts = [x for x in (coat.area,) if a < x < b]
    return quad(f, a, b, points=pts or None, epsabs=1e-17 * coat.value**power * (b - a), epsrel=1e-12, limit=200)[0]


def test_coat_step_integrals_match_quadrature():
    coat = CoatStep(C0, A_COAT, W)
    rng = np.random.default_rng(7)
    intervals = [(0.0, 100.0), (A_COAT - 3 * W, A_COAT + 3 * W), (A_COAT - 10.0, A_COAT + 10.0),
                 (A_COAT - 2 * W, A_COAT - W), (A_COAT + W, A_COAT + 5 * W)]
    for _ in range(20):
        a = rng.uniform(0.0, 2.0 * A_COAT)
        intervals.append((a, a + rng.uniform(1.0, 3.0 * W)))
    for a, b in intervals:
        ic, ic2 = coat.integrals(np.array([a, b]))
        qc, qc2 = quad_c(coat, a, b, 1), quad_c(coat, a, b, 2)
        scale = C0 * (b - a)
        assert ic[0] == pytest.approx(qc, rel=1e-9, abs=1e-13 * scale), (a, b)
        assert ic2[0] == pytest.approx(qc2, rel=1e-9, abs=1e-13 * C0 * scale), (a, b)


def test_coat_step_integrals_add_up():
    coat = CoatStep(C0, A_COAT, W)
    bounds = np.sort(np.random.default_rng(2).uniform(0.0, 3 * A_COAT, 50))
    ic, ic2 = coat.integrals(bounds)
    whole = coat.integrals(bounds[[0, -1]])
    assert np.sum(ic) == pytest.approx(whole[0][0], rel=1e-12)
    assert np.sum(ic2) == pytest.approx(whole[1][0], rel=1e-12)


def test_coat_step_far_inside_is_uniform():
    coat = CoatStep(C0, A_COAT, W)
    ic, ic2 = coat.integrals(np.array([0.0, 10.0, 1000.0]))
    np.testing.assert_allclose(ic, C0 * np.array([10.0, 990.0]), rtol=1e-12)
    np.testing.assert_allclose(ic2, C0**2 * np.array([10.0, 990.0]), rtol=1e-12)


def test_coat_step_far_outside_no_cancellation_noise():
    """Beyond the coat C is ~0: its integrals must be non-negative and bounded by
    the largest value of C on the interval (C decreases), with no noise."""
    coat = CoatStep(C0, A_COAT, W)
    for a in (A_COAT + 20 * W, 2e5, 1e6, 4e7):
        for length in (1.0, 100.0, 1e4):
            ic, ic2 = coat.integrals(np.array([a, a + length]))
            bound = coat.at(np.array([a]))[0] * length
            assert 0.0 <= ic[0] <= bound + 1e-300, (a, length, ic[0])
            assert 0.0 <= ic2[0] <= C0 * bound + 1e-300, (a, length, ic2[0])


def test_coat_step_sharp_limit_is_indicator():
    """As the width -> 0 the integrals tend to those of the indicator of [0, a_coat],
    with an error that falls linearly with the width."""
    intervals = [(0.0, 0.5 * A_COAT), (0.9 * A_COAT, 1.1 * A_COAT), (0.99 * A_COAT, 1.003 * A_COAT),
                 (1.2 * A_COAT, 1.5 * A_COAT)]
    widths = (1e3, 1e2, 1e1, 1.0)
    for a, b in intervals:
        exact = C0 * max(0.0, min(b, A_COAT) - a)
        errs = []
        for w in widths:
            ic, ic2 = CoatStep(C0, A_COAT, w).integrals(np.array([a, b]))
            assert abs(ic[0] - exact) <= C0 * w
            assert abs(ic2[0] - C0 * exact) <= C0**2 * w
            errs.append(abs(ic[0] - exact))
        if errs[0] > 1e-9 * C0 * (b - a):  # straddling the edge: error ~ width
            assert errs[-1] <= errs[0] * widths[-1] / widths[0] * 1.01


def test_coat_step_at_values():
    coat = CoatStep(C0, A_COAT, W)
    c = coat.at(np.array([0.0, A_COAT, A_COAT + 30 * W]))
    assert c[0] == pytest.approx(C0, rel=1e-12)
    assert c[1] == pytest.approx(C0 / 2, rel=1e-12)
    assert 0.0 <= c[2] < 1e-20


# ------------------------------------------------------------------ MaterialField
def test_material_field_linear_exact_and_constant_beyond():
    rng = np.random.default_rng(4)
    grid = np.sort(rng.uniform(0.0, 1e5, 30))
    values = 0.3 + 2e-6 * grid
    field = MaterialField(grid, values)
    a = rng.uniform(grid[0], grid[-1], 200)
    np.testing.assert_allclose(field.at(a), 0.3 + 2e-6 * a, rtol=1e-13)
    np.testing.assert_allclose(field.at(grid), values, rtol=1e-14)
    below = np.array([grid[0] - 1e4, grid[0] - 1.0, 0.0 if grid[0] > 0 else grid[0]])
    above = np.array([grid[-1] + 1.0, grid[-1] + 1e7])
    np.testing.assert_array_equal(field.at(below), values[0])
    np.testing.assert_array_equal(field.at(above), values[-1])


def test_material_field_monotone_and_smooth():
    """A bound fraction must stay within its data (no overshoot: PCHIP) and the
    field must be C^1 in a, table points included (L-BFGS needs no kinks)."""
    from autograd import elementwise_grad

    rng = np.random.default_rng(5)
    grid = np.cumsum(rng.uniform(0.5, 2.0, 20)) * 1e3
    values = np.clip(np.cumsum(rng.uniform(-0.1, 0.15, 20)) + 0.2, 0.0, 1.0)
    field = MaterialField(grid, values)
    a = np.linspace(grid[0], grid[-1], 5001)
    v = field.at(a)
    assert np.all(v >= values.min() - 1e-15) and np.all(v <= values.max() + 1e-15)
    # monotone data stay monotone
    inc = MaterialField(grid, np.sort(values))
    assert np.all(np.diff(inc.at(a)) >= -1e-15)
    # C^1 at interior table points: one-sided difference quotients agree
    dfield = elementwise_grad(field.at)
    eps = 1e-6 * np.min(np.diff(grid))
    for g in grid[1:-1]:
        left = (field.at(np.array([g])) - field.at(np.array([g - eps])))[0] / eps
        right = (field.at(np.array([g + eps])) - field.at(np.array([g])))[0] / eps
        exact = dfield(np.array([g]))[0]
        scale = np.max(np.abs(np.diff(values) / np.diff(grid)))
        assert abs(left - right) <= 1e-4 * scale
        assert abs(exact - 0.5 * (left + right)) <= 1e-4 * scale


def test_uniform_field():
    np.testing.assert_array_equal(UniformField(0.7).at(np.linspace(0, 1e6, 7)), 0.7)


# ------------------------------------------------- the profile's weighted sums
def frustum_geometry(r, z):
    """Exact area, volume and half-frustum cell areas of the revolved polyline of
    nodes (r, z), from the node coordinates alone (plain numpy)."""
    lengths = np.hypot(np.diff(r), np.diff(z))
    r_mid = 0.5 * (r[:-1] + r[1:])
    lo = np.pi * (r[:-1] + r_mid) * 0.5 * lengths  # the half segment after node j
    hi = np.pi * (r_mid + r[1:]) * 0.5 * lengths  # the half segment before node j + 1
    cells = np.concatenate([lo, [0.0]]) + np.concatenate([[0.0], hi])
    volume = -np.sum(np.pi * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2) / 3.0 * np.diff(z)) + 0.0
    return np.sum(np.pi * (r[:-1] + r[1:]) * lengths), volume, cells


def wavy_angles(n, seed):
    """Angles of a profile with an overhang (psi beyond -pi/2), r > 0 off the pole."""
    t = np.linspace(0.0, 1.0, n)
    rng = np.random.default_rng(seed)
    return -2.2 * np.sin(np.pi * t) ** 2 * (1.0 - t) + 0.2 * rng.standard_normal() * np.sin(3 * np.pi * t)


@pytest.mark.parametrize("seed", range(4))
def test_linear_area_weights_give_the_revolved_polylines_area(seed):
    """profile_for_area's scale from the area linear in cos(psi) (constant
    weights of dt) against the frustum areas of the nodes it builds, one
    profile and a batch; the cell areas against the two half frustums."""
    from energymin.physics.profile import Segments, profile_for_area

    rng = np.random.default_rng(seed)
    n, area = 60, 4.0e6
    dt = rng.uniform(0.5, 2.0, n)
    dt /= dt.sum()
    batch = np.stack([wavy_angles(n, seed), 0.3 * rng.standard_normal(n), np.zeros(n)])
    p_batch = profile_for_area(batch, dt, area)
    for k, psi in enumerate(batch):
        r_unit = np.concatenate([[0.0], np.cumsum(dt * np.cos(psi))])
        z_unit = np.concatenate([[0.0], np.cumsum(dt * np.sin(psi))])
        unit_area, _, _ = frustum_geometry(r_unit, z_unit)
        assert np.sum(Segments(dt).area * np.cos(psi)) == pytest.approx(unit_area, rel=1e-13)
        p = profile_for_area(psi, dt, area)
        r, z = np.asarray(p.r), np.asarray(p.z)
        assert np.all(r[1:] > 0)
        exact_area, exact_volume, cells = frustum_geometry(r, z)
        assert exact_area == pytest.approx(area, rel=1e-13)
        np.testing.assert_allclose(p.cell_area, cells, rtol=1e-13, atol=1e-13 * area / n)
        assert float(p.volume) == pytest.approx(exact_volume, rel=1e-12, abs=1e-13 * area ** 1.5)
        np.testing.assert_allclose(np.diff(p.cell_bounds), cells, rtol=1e-12, atol=1e-12 * area / n)
        for name in ("r", "z", "H", "cell_area", "a_node", "cell_bounds", "volume", "excess_area", "pole_height"):
            np.testing.assert_allclose(getattr(p_batch, name)[k], getattr(p, name), rtol=1e-15, atol=0, err_msg=name)


def test_given_node_geometry_gives_the_summed_profiles_quantities():
    """Profile.scaled with the radii, heights and area coordinate given (the
    lifted energy's profile) reads them locally, and where they are the sums
    of the segments every quantity is the summed profile's."""
    from energymin.physics.profile import Profile, profile_for_area

    rng = np.random.default_rng(11)
    n = 50
    dt = rng.uniform(0.5, 2.0, n)
    dt /= dt.sum()
    psi = wavy_angles(n, 1)
    p = profile_for_area(psi, dt, 1.0e6)
    q = Profile.scaled(psi, dt, p.scale, r=p.r, z=p.z, a_node=p.a_node)
    for name in ("H", "cell_area", "cell_bounds", "volume", "excess_area", "pole_height", "c1", "c2"):
        np.testing.assert_allclose(getattr(q, name), getattr(p, name), rtol=1e-12, atol=1e-12 * np.max(
            np.abs(getattr(p, name))), err_msg=name)


def test_an_evaluation_leaves_no_reference_cycle():
    """The energy's profile, its boxes and its autograd graph are freed when an
    evaluation returns, not left to the cyclic garbage collector (a cached
    ``Profile.unit`` that referred back to its profile did that: 586 cyclic
    objects per value_and_grad of the tether, and the full collections that
    come with them).  The one cycle allowed is autograd's own VJP of
    ``np.diff`` (a recursive closure)."""
    import gc

    from autograd import value_and_grad

    from energymin.solvers.equilibrium import solve
    from energymin.verify.reference_problems import bleb, bud, tether

    for scene in (tether(40), bleb(40), bud(40)):
        eq = solve(scene)  # its problem holds every term the scene asks for
        prob, x = eq.problem, eq.x
        value_and_grad(prob.energy)(x)
        gc.collect()
        was = gc.isenabled()
        gc.disable()
        gc.set_debug(gc.DEBUG_SAVEALL)
        try:
            prob.energy(x)
            value_and_grad(prob.energy)(x)
            gc.collect()
            kinds = {type(o).__name__ for o in gc.garbage}
            names = {o.__qualname__ for o in gc.garbage if callable(o) and hasattr(o, "__qualname__")}
        finally:
            gc.set_debug(0)
            gc.garbage.clear()
            if was:
                gc.enable()
        assert not kinds & {"Profile", "VJPNode", "ArrayBox", "_UnitScale"}, (scene.name, kinds)
        assert names <= {"grad_diff.<locals>.undiff", "grad_diff.<locals>.helper"}, (scene.name, names)


def test_the_shared_constants_of_a_node_distribution_are_read_only():
    """Profiles of the same lengths share their unit-scale constants: an
    in-place edit of one profile's cell lengths must not reach another's."""
    from energymin.physics.profile import Profile

    lengths = [1.0, 2.0, 2.0, 1.0]
    a = build_profile(np.zeros(4), lengths)
    with pytest.raises(ValueError, match="read-only"):
        a.cell_length[0] = 3.0
    assert np.allclose(build_profile(np.zeros(4), lengths).cell_length, [0.5, 1.5, 2.0, 1.5, 0.5])
    p = Profile.scaled(np.full(4, -0.1), np.full(4, 0.25), np.array([2.0]))
    assert p._power(-3)[0] == pytest.approx(2.0**-3) and p._power(4)[0] == pytest.approx(16.0)
    with pytest.raises(ValueError, match="scale condition"):
        Profile.scaled(np.zeros(4), np.full(4, 0.25), lambda unit: 1.0, r=np.zeros(5))
