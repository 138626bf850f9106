"""Tests for energymin.kinetics: exact linker and PS updates, presets, noise."""

import numpy
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from energymin.physics import closed_forms
from energymin.solvers.equilibrium import solve
from energymin.scene import scene_from_dict
from energymin.kinetics import linkers, lipids, noise
from energymin.physics.units import KBT

K_LIN, DELTA, K_ON = 0.1, 0.5, 0.1


def bell_closed_form(phi, z, dt, zeta, bell="signed"):
    """phi_eq + (phi - phi_eq) exp(-(k_on + k_off) dt), written out independently."""
    height = z if bell == "signed" else numpy.abs(z)
    boltz = numpy.exp(-K_LIN * height * DELTA / KBT)
    eq = boltz / (zeta + boltz)
    k_off = zeta * K_ON / boltz
    return eq + (phi - eq) * numpy.exp(-(K_ON + k_off) * dt)


# --------------------------------------------------------------------------
# linkers


@pytest.mark.parametrize("bell", ["signed", "absolute"])
@pytest.mark.parametrize("zeta", [0.001, 0.01, 0.1, 1.0])
def test_linker_step_is_the_exact_relaxation(zeta, bell):
    rng = numpy.random.default_rng(1)
    phi = rng.uniform(0, 1, 500)
    z = rng.uniform(-200, 200, 500)
    dt = rng.uniform(0, 50, 500)
    got = linkers.step(phi, z, dt, K_LIN, DELTA, K_ON, zeta, bell=bell)
    numpy.testing.assert_allclose(got, bell_closed_form(phi, z, dt, zeta, bell), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("bell", ["signed", "absolute"])
def test_linker_step_below_the_cortex_matches_ivp(bell):
    """z < 0: the exact update against an independent ODE integration."""
    z = numpy.array([-5.0, -40.0, -150.0])
    zeta = 0.1
    height = z if bell == "signed" else -z
    k_off = zeta * K_ON * numpy.exp(K_LIN * height * DELTA / KBT)

    def rhs(t, phi):
        return K_ON * (1 - phi) - k_off * phi

    phi0 = numpy.array([0.2, 0.5, 0.05])
    for dt in (0.5, 7.0, 60.0):
        ref = solve_ivp(rhs, (0, dt), phi0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        got = linkers.step(phi0, z, dt, K_LIN, DELTA, K_ON, zeta, bell=bell)
        numpy.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)
    # Signed: pressed below the cortex the linkers bind longer than at rest;
    # absolute: as if pulled up by as much.
    ss = linkers.steady_state(z, K_LIN, DELTA, zeta, bell=bell)
    rest = 1.0 / (1.0 + zeta)
    if bell == "signed":
        assert numpy.all(ss > rest) and numpy.all(numpy.diff(ss) > 0)
    else:
        numpy.testing.assert_allclose(ss, linkers.steady_state(-z, K_LIN, DELTA, zeta, bell="signed"), rtol=1e-15)
        assert numpy.all(ss < rest)


@settings(max_examples=300, deadline=None)
@given(
    phi=st.floats(0.0, 1.0),
    z=st.floats(-1e12, 1e12),
    dt=st.floats(0.0, 1e12),
    zeta=st.floats(1e-6, 1e3),
    bell=st.sampled_from(["signed", "absolute"]),
)
def test_linker_step_stays_in_unit_interval_for_any_step(phi, z, dt, zeta, bell):
    with numpy.errstate(over="raise", invalid="raise", divide="raise"):
        out = linkers.step(phi, z, dt, K_LIN, DELTA, K_ON, zeta, bell=bell)
        eq = linkers.steady_state(z, K_LIN, DELTA, zeta, bell=bell)
    assert 0.0 <= out <= 1.0
    # a convex combination of the start and the steady state
    assert min(phi, eq) - 1e-12 <= out <= max(phi, eq) + 1e-12


def test_bell_form_rejects_unknown():
    with pytest.raises(ValueError, match="signed, absolute"):
        closed_forms.bell_exponent(1.0, K_LIN, DELTA, KBT, "abs")


def test_linker_step_solves_the_ode():
    # (phi(h) - phi)/h -> k_on (1 - phi) - k_off phi as h -> 0
    phi = numpy.array([0.0, 0.3, 0.9, 1.0])
    z = numpy.array([0.0, 40.0, 120.0, 10.0])
    zeta = 0.05
    k_off = linkers.off_rate(z, K_LIN, DELTA, K_ON, zeta)
    rhs = K_ON * (1 - phi) - k_off * phi
    h = 1e-6
    numpy.testing.assert_allclose((linkers.step(phi, z, h, K_LIN, DELTA, K_ON, zeta) - phi) / h, rhs, rtol=1e-5)
    numpy.testing.assert_allclose(k_off, zeta * K_ON * numpy.exp(K_LIN * z * DELTA / KBT))
    # |z| and z agree above the cortex
    numpy.testing.assert_array_equal(linkers.off_rate(z, K_LIN, DELTA, K_ON, zeta, bell="absolute"), k_off)


def test_linker_step_semigroup():
    rng = numpy.random.default_rng(2)
    phi = rng.uniform(0, 1, 300)
    z = rng.uniform(0, 300, 300)
    for dt in (0.01, 1.0, 10.0, 100.0):
        one = linkers.step(phi, z, dt, K_LIN, DELTA, K_ON, 0.01)
        half = linkers.step(phi, z, dt / 2, K_LIN, DELTA, K_ON, 0.01)
        two = linkers.step(half, z, dt / 2, K_LIN, DELTA, K_ON, 0.01)
        numpy.testing.assert_allclose(two, one, rtol=1e-12, atol=1e-14)


def test_linker_step_bounded_for_huge_steps_and_heights():
    phi = numpy.linspace(0, 1, 101)
    z = numpy.linspace(-500, 500, 101)
    for dt in (1e-3, 1.0, 1e2, 1e4):
        for zeta in (0.001, 1.0):
            with numpy.errstate(over="raise", invalid="raise", divide="raise"):
                out = linkers.step(phi, z, dt, K_LIN, DELTA, K_ON, zeta)
            assert numpy.all((out >= 0) & (out <= 1))
    # explicit Euler at this step would leave [0, 1]; the exact step cannot
    z = 500.0
    k_off = float(linkers.off_rate(z, K_LIN, DELTA, K_ON, 0.01))
    assert k_off * 10.0 > 2
    euler = 0.5 + 10.0 * (K_ON * 0.5 - k_off * 0.5)
    assert euler < 0
    assert 0 <= linkers.step(0.5, z, 10.0, K_LIN, DELTA, K_ON, 0.01) <= 1
    # the Bell exponent is clipped: no overflow even far out
    with numpy.errstate(over="raise", invalid="raise", divide="raise"):
        assert numpy.isfinite(linkers.off_rate(1e9, 0.5, 1.0, K_ON, 1.0))
        assert 0.0 <= linkers.step(0.7, 1e9, 1.0, 0.5, 1.0, K_ON, 1.0) < 1e-300


def test_linker_long_time_limit_is_phi_eq():
    z = numpy.linspace(0, 400, 41)
    for zeta in (0.001, 0.1, 1.0):
        ss = linkers.steady_state(z, K_LIN, DELTA, zeta)
        # a zero of Bell's rate, written out here: k_on (1 - phi) = k_off0 e^(k_lin z delta / kBT) phi
        k_off = zeta * K_ON * numpy.exp(K_LIN * z * DELTA / KBT)
        numpy.testing.assert_allclose(K_ON * (1 - ss), k_off * ss, rtol=1e-12)
        for phi0 in (0.0, 1.0):
            out = linkers.step(numpy.full_like(z, phi0), z, 1e4, K_LIN, DELTA, K_ON, zeta)
            numpy.testing.assert_allclose(out, ss, rtol=1e-12, atol=1e-300)
        assert ss[0] == pytest.approx(1 / (1 + zeta))
        assert numpy.all(numpy.diff(ss) < 0)  # pulled linkers let go
        # phi_eq is a fixed point of the step
        numpy.testing.assert_allclose(linkers.step(ss, z, 3.0, K_LIN, DELTA, K_ON, zeta), ss, rtol=1e-14)


def test_linker_step_rejects_negative_dt():
    with pytest.raises(ValueError):
        linkers.step(0.5, 0.0, -1.0, K_LIN, DELTA, K_ON, 0.01)


# --------------------------------------------------------------------------
# lipids


def ivp(ps0, H, t, rates):
    """Reference: the fixed-H PS ODE by an implicit high-order integrator."""
    a = rates.k_scr * numpy.exp(rates.alpha * H)
    b = rates.k_P4 * numpy.exp(rates.beta * H)
    K = rates.K_m

    def f(_, y):
        return a * y / (K + y) - b * y

    def jac(_, y):
        return numpy.array([[a * K / (K + y[0]) ** 2 - b]])

    sol = solve_ivp(f, (0.0, max(t)), [ps0], method="Radau", jac=jac, t_eval=t, rtol=1e-12, atol=1e-14)
    assert sol.success
    return sol.y[0]


TIMES = numpy.array([60.0, 300.0, 600.0, 960.0])


@pytest.mark.parametrize("preset", list(lipids.PRESETS))
def test_ps_step_matches_ivp_single_big_steps(preset):
    r = lipids.params({"preset": preset})
    ref = ivp(r.ps0, 0.0, TIMES, r)
    got = numpy.array([float(lipids.step(r.ps0, 0.0, t, r)) for t in TIMES])
    numpy.testing.assert_allclose(got, ref, rtol=1e-6)


@pytest.mark.parametrize("preset", list(lipids.PRESETS))
def test_ps_step_matches_ivp_many_small_steps(preset):
    r = lipids.params({"preset": preset})
    ref = ivp(r.ps0, 0.0, TIMES, r)
    dt = 2.0  # 480 steps to 960 s
    ps = numpy.array([r.ps0])
    got, t = [], 0.0
    for target in TIMES:
        while t < target - 1e-9:
            ps = lipids.step(ps, 0.0, dt, r)
            t += dt
        got.append(ps[0])
    numpy.testing.assert_allclose(got, ref, rtol=1e-6)


@pytest.mark.parametrize("alpha,beta,H", [(50.0, 0.0, 0.01), (50.0, 30.0, 0.01), (0.0, 50.0, 0.01), (50.0, 0.0, -0.01)])
def test_ps_step_with_feedback_matches_ivp(alpha, beta, H):
    r = lipids.params({"preset": "wt", "alpha": alpha, "beta": beta})
    ref = ivp(r.ps0, H, TIMES, r)
    got = numpy.array([float(lipids.step(r.ps0, H, t, r)) for t in TIMES])
    numpy.testing.assert_allclose(got, ref, rtol=1e-6)
    # with alpha > 0 an outward bud (H > 0) raises the plateau
    ss = float(lipids.steady_state(H, r))
    assert float(lipids.rate(ss, H, r)) == pytest.approx(0.0, abs=1e-12)
    if beta == 0:
        assert (ss > r.plateau) == (alpha * H > 0)


@pytest.mark.parametrize(
    "k_scr,k_P4,ps0",
    [
        (0.03737, 0.006435, 10.0),  # relaxing from above the plateau
        (0.001, 0.01, 2.0),  # c < 0: the flippase wins, PS decays to 0
        (0.01, 0.01, 2.0),  # c = 0 exactly: decay as -b P^2 / (K_m + P)
        (0.01 * (1 + 1e-12), 0.01, 2.0),  # c ~ 0 from above
        (0.01 * (1 - 1e-9), 0.01, 1e-3),  # c ~ 0 from below, small P
        (0.5, 0.01, 1e-6),  # tiny start, large plateau
    ],
)
def test_ps_step_other_regimes_match_ivp(k_scr, k_P4, ps0):
    r = lipids.LipidRates(k_scr=k_scr, K_m=1.0, k_P4=k_P4, gamma=0.0026, ps0=ps0)
    times = numpy.array([0.1, 10.0, 100.0, 600.0])
    ref = ivp(ps0, 0.0, times, r)
    with numpy.errstate(over="raise", invalid="raise", divide="raise"):
        got = numpy.array([float(lipids.step(ps0, 0.0, t, r)) for t in times])
    numpy.testing.assert_allclose(got, ref, rtol=1e-6)


def test_ps_step_c_zero_closed_form():
    # c = 0: K_m (1/P0 - 1/P) + ln(P/P0) = -b t, here to far beyond where an
    # integrator keeps 1e-12 accuracy
    r = lipids.LipidRates(k_scr=0.01, K_m=1.0, k_P4=0.01, gamma=0.0026, ps0=2.0)
    for t in (1.0, 1e3, 1e5):
        P = float(lipids.step(2.0, 0.0, t, r))
        assert (1 / 2.0 - 1 / P) + numpy.log(P / 2.0) == pytest.approx(-0.01 * t, rel=1e-13)


def test_ps_step_semigroup_and_vectorised():
    rng = numpy.random.default_rng(3)
    r = lipids.params({"preset": "wt", "alpha": 40.0, "beta": -20.0})
    ps = rng.uniform(0.01, 8.0, 400)
    H = rng.uniform(-0.03, 0.03, 400)
    for dt in (0.1, 5.0, 60.0, 900.0):
        one = lipids.step(ps, H, dt, r)
        two = lipids.step(lipids.step(ps, H, dt / 2, r), H, dt / 2, r)
        numpy.testing.assert_allclose(two, one, rtol=1e-12)
    # vectorised over mixed regimes = entry by entry
    one = lipids.step(ps, H, 30.0, r)
    each = [float(lipids.step(p, h, 30.0, r)) for p, h in zip(ps[:40], H[:40])]
    numpy.testing.assert_array_equal(one[:40], each)
    assert one.shape == ps.shape


def test_ps_step_monotone_toward_steady_state_for_any_dt():
    r = lipids.params({"preset": "fast", "alpha": 50.0})
    H = numpy.linspace(-0.05, 0.05, 11)
    ss = lipids.steady_state(H, r)
    for ps0 in (1e-8, 1.0, 20.0):
        prev = numpy.full_like(H, ps0)
        for dt in (1e-3, 1.0, 1e2, 1e4, 1e8):
            with numpy.errstate(over="raise", invalid="raise", divide="raise"):
                out = lipids.step(numpy.full_like(H, ps0), H, dt, r)
            assert numpy.all(numpy.isfinite(out)) and numpy.all(out >= 0)
            # between the start and the steady state, moving further with dt
            lo, hi = numpy.minimum(ps0, ss), numpy.maximum(ps0, ss)
            assert numpy.all((out >= lo) & (out <= hi))
            assert numpy.all(numpy.abs(out - ss) <= numpy.abs(prev - ss) * (1 + 1e-15))
            prev = out
        numpy.testing.assert_allclose(out, ss, rtol=1e-14)


def test_ps_step_fixed_points_and_input_checks():
    r = lipids.params({"preset": "wt"})
    assert lipids.step(0.0, 0.0, 100.0, r) == 0.0  # no PS, nothing to scramble
    assert lipids.step(1.7, 0.0, 0.0, r) == 1.7
    P = r.plateau
    assert lipids.step(P, 0.0, 100.0, r) == pytest.approx(P, rel=1e-15)
    with pytest.raises(ValueError):
        lipids.step(-1.0, 0.0, 1.0, r)
    with pytest.raises(ValueError):
        lipids.step(1.0, 0.0, -1.0, r)


def test_rate_and_steady_state():
    r = lipids.params({"preset": "wt"})
    P = numpy.array([0.5, 1.0, 3.0])
    numpy.testing.assert_allclose(
        lipids.rate(P, 0.0, r), r.k_scr * P / (r.K_m + P) - r.k_P4 * P, rtol=1e-15
    )
    assert float(lipids.steady_state(0.0, r)) == pytest.approx(r.k_scr / r.k_P4 - r.K_m)
    assert float(lipids.rate(lipids.steady_state(0.0, r), 0.0, r)) == pytest.approx(0.0, abs=1e-15)
    weak = lipids.LipidRates(k_scr=0.001, K_m=1.0, k_P4=0.01, gamma=0.0026, ps0=1.0)
    assert float(lipids.steady_state(0.0, weak)) == 0.0


# presets ----------------------------------------------------------------


def fraction_at(rates, t):
    """How far C has gone from C(0) to C* after t, without feedback."""
    P = float(lipids.step(rates.ps0, 0.0, t, rates))
    return (P - rates.ps0) / (rates.plateau - rates.ps0)


def test_presets_share_start_and_plateau():
    for name in lipids.PRESETS:
        r = lipids.params({"preset": name})
        assert r.C0 == pytest.approx(0.0026, rel=1e-12)
        assert r.C_plateau == pytest.approx(0.0125, rel=1e-3)
        assert r.K_m == 1.0 and r.ps0 == 1.0


def test_wt_saturates_in_15_to_16_minutes():
    wt = lipids.params({"preset": "wt"})
    t99 = lipids.saturation_time(wt, 0.99)
    assert 900 <= t99 <= 960
    assert fraction_at(wt, t99) == pytest.approx(0.99, rel=1e-10)  # closed form = the step
    assert fraction_at(wt, 960.0) > 0.99


def test_preset_ordering():
    t = {n: lipids.saturation_time(lipids.params({"preset": n})) for n in lipids.PRESETS}
    assert t["fast"] < t["wt"] < t["slow"]
    assert t["fast"] == pytest.approx(300.0, rel=0.02)  # about 5 min
    at16 = {n: fraction_at(lipids.params({"preset": n}), 960.0) for n in lipids.PRESETS}
    assert at16["slow"] < 0.4 < at16["wt"] <= at16["fast"]
    for tt in (60.0, 300.0, 600.0):
        f = {n: fraction_at(lipids.params({"preset": n}), tt) for n in lipids.PRESETS}
        assert f["slow"] < f["wt"] < f["fast"]


def test_presets_rederived_by_calibrate():
    for name, t99 in lipids.PRESET_T99.items():
        cal = lipids.calibrate(t99)
        for key, val in lipids.PRESETS[name].items():
            assert val == pytest.approx(cal[key], rel=1e-3), (name, key)
        assert lipids.saturation_time(lipids.LipidRates(**cal)) == pytest.approx(t99, rel=1e-10)
        assert lipids.saturation_time(lipids.params({"preset": name})) == pytest.approx(t99, rel=1e-3)
    # at fixed plateau and K_m the saturation time scales exactly as 1/k_P4
    a, b = lipids.calibrate(900.0), lipids.calibrate(1800.0)
    assert a["k_P4"] / b["k_P4"] == pytest.approx(2.0, rel=1e-10)


def test_saturation_time_matches_ivp():
    r = lipids.params({"preset": "wt"})
    for frac in (0.1, 0.5, 0.9, 0.99):
        t = lipids.saturation_time(r, frac)
        P = ivp(r.ps0, 0.0, numpy.array([t]), r)[0]
        assert (P - r.ps0) / (r.plateau - r.ps0) == pytest.approx(frac, rel=1e-8)
    assert lipids.saturation_time(r, 0.0) == 0.0


def test_params_sources():
    from energymin.scene import scene_from_dict

    s = scene_from_dict(
        {"membrane": {"kappa": 370}, "curvature": {"area": 50265},
         "time": {"duration": 960, "step": 5}, "lipids": {"preset": "slow", "alpha": 10.0}}
    )
    r = lipids.params(s.lipids)
    assert r == lipids.LipidRates(**lipids.PRESETS["slow"], alpha=10.0, beta=0.0)
    assert lipids.params(r) is r
    assert lipids.params({"preset": "fast", "k_P4": 0.1}).k_P4 == 0.1
    with pytest.raises(ValueError):
        lipids.params({"preset": "custom", "k_scr": 1.0})
    with pytest.raises(ValueError):
        lipids.params({"preset": "medium"})


# --------------------------------------------------------------------------
# noise


def test_noise_reproducible_and_seed_dependent():
    phi = numpy.full(200, 0.6)
    a = noise.perturb(noise.initial(phi, 0.05, numpy.random.default_rng(7)), 0.01, 2.0, numpy.random.default_rng(8))
    b = noise.perturb(noise.initial(phi, 0.05, numpy.random.default_rng(7)), 0.01, 2.0, numpy.random.default_rng(8))
    c = noise.perturb(noise.initial(phi, 0.05, numpy.random.default_rng(9)), 0.01, 2.0, numpy.random.default_rng(8))
    numpy.testing.assert_array_equal(a, b)
    assert not numpy.array_equal(a, c)
    # a checkpointed generator state resumes the same stream
    rng = numpy.random.default_rng(11)
    noise.perturb(phi, 0.01, 1.0, rng)
    state = rng.bit_generator.state
    x = noise.perturb(phi, 0.01, 1.0, rng)
    rng2 = numpy.random.default_rng(0)
    rng2.bit_generator.state = state
    numpy.testing.assert_array_equal(noise.perturb(phi, 0.01, 1.0, rng2), x)


def test_noise_clipped_and_input_untouched():
    phi = numpy.array([0.0, 0.01, 0.5, 0.99, 1.0] * 100)
    keep = phi.copy()
    rng = numpy.random.default_rng(0)
    for out in (noise.initial(phi, 2.0, rng), noise.perturb(phi, 2.0, 4.0, rng)):
        assert numpy.all((out >= 0) & (out <= 1))
        assert out.min() == 0.0 and out.max() == 1.0
    numpy.testing.assert_array_equal(phi, keep)


def test_noise_amplitude_zero_draws_nothing():
    phi = numpy.linspace(0, 1, 50)
    rng = numpy.random.default_rng(5)
    before = rng.bit_generator.state
    numpy.testing.assert_array_equal(noise.initial(phi, 0.0, rng), phi)
    numpy.testing.assert_array_equal(noise.perturb(phi, 0.0, 10.0, rng), phi)
    assert rng.bit_generator.state == before
    with pytest.raises(ValueError):
        noise.perturb(phi, -1.0, 1.0, rng)


def test_noise_scales_as_sqrt_dt():
    # a Wiener increment: std amplitude sqrt(dt), whatever the step
    phi = numpy.full(200000, 0.5)
    rng = numpy.random.default_rng(1)
    for dt in (0.25, 4.0):
        d = noise.perturb(phi, 0.01, dt, rng) - phi
        assert d.std() == pytest.approx(0.01 * numpy.sqrt(dt), rel=0.01)
        assert abs(d.mean()) < 5 * 0.01 * numpy.sqrt(dt) / numpy.sqrt(phi.size)
    d = noise.initial(phi, 0.02, rng) - phi
    assert d.std() == pytest.approx(0.02, rel=0.01)


@pytest.mark.parametrize("bell", ["signed", "absolute"])
def test_static_linker_fixed_point_uses_the_bell_form(bell):
    """The static steady state phi = phi_eq(z) under an inward force (z < 0)."""
    scene = scene_from_dict({
        "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6},
        "mesh": {"nodes": 40},
        "force": {"value": -5.0},
        "linkers": {"stiffness": 0.1, "density": 1e-5, "zeta": 0.1, "bond_length": 2.0, "bell": bell},
    })
    eq = solve(scene)
    assert eq.converged, eq.message
    z = eq.profile.z
    assert z[0] < -10.0
    numpy.testing.assert_allclose(eq.phi, closed_forms.phi_eq(z, 0.1, 2.0, 0.1, KBT, bell), atol=2e-5)
    rest = 1.0 / 1.1
    assert (eq.phi[0] > rest) if bell == "signed" else (eq.phi[0] < rest)
