"""Equilibria against the closed forms of the model (energymin.physics.closed_forms).

Seed convention W = kappa (H - C)^2 + lambda: a long tether has radius
R0 = sqrt(kappa / (4 lambda)) and force f0 = 2 pi sqrt(kappa lambda); small
deformations obey (kappa/2) lap^2 z - lambda lap z + k z = F delta(r).
kappa = 370.26 pN nm, lambda = 0.01 pN/nm unless said; default patch area
4e7 nm^2 (flat radius 3568 nm).  Each solve is done once per session.
"""

import functools
import tempfile

import numpy as np
import pytest
from autograd import grad

from energymin.physics import closed_forms
from energymin.solvers.equilibrium import solve
from energymin.verify import bvp
from energymin.solvers.stopping import scaled_gradient
from energymin.scene import scene_from_dict, with_changes
from energymin.app.simulate import simulate
from energymin.physics.units import KBT

KAPPA = 370.26
LAM = 0.01


def scene(tension=LAM, nodes=None, **tables):
    d = {"membrane": {"kappa": KAPPA, "tension": tension}}
    if nodes is not None:
        d["mesh"] = {"nodes": nodes}
    d.update(tables)
    return scene_from_dict(d)


@functools.lru_cache(maxsize=None)
def tether(height, tension=LAM):
    return solve(scene(tension, pole={"height": height}))


@functools.lru_cache(maxsize=None)
def pushed(force, nodes=None):
    return solve(scene(nodes=nodes, force={"value": force}))


def patch_radius(eq):
    return float(np.sqrt(eq.scene.membrane.area / np.pi))


def pole_held(eq, h, rtol=1e-6):
    return abs(eq.pole_height - h) <= rtol * abs(h)


# ------------------------------------------------------------------ tether by pole height
@pytest.mark.parametrize("tension, height", [(0.01, 3000.0), (0.005, 4500.0)])
def test_tether_radius_and_force(tension, height):
    """Default 200 nodes.  A long tube of radius R0 held by f0.

    The tube is measured on z in [0.4h, 0.6h]: below that sits the foot,
    whose height grows like 2 R0 ln(R_patch / R0) (the far field
    z ~ -f0/(2 pi lambda) ln r), followed by a damped oscillation of the
    radius, the end mode (decay length sqrt(2) R0, docs/model.md; 7% deep at
    0.29 h and still 3e-3 at 0.43 h, inside the window: its mean is
    R0 (1 + 1.1e-3) in the continuum); the cap has its own bulge (~9%) over
    the top few R0.  Hence the 5e-3 bounds; the radius is tested to 1e-6 on
    a longer tube (test_long_tether_tube_is_R0_with_its_end_modes).
    h = 4500 nm at 0.005 pN/nm keeps h / R0 about the same as 3000 nm at
    0.01 pN/nm.
    """
    eq = tether(height, tension)
    assert eq.converged, eq.message
    assert pole_held(eq, height)
    r0 = closed_forms.tether_radius(KAPPA, tension)
    f0 = closed_forms.tether_force(KAPPA, tension)
    p = eq.profile
    tube = (p.z > 0.4 * height) & (p.z < 0.6 * height)
    seg = tube[:-1] & tube[1:]
    # the tube exists: vertical tangent, nearly constant radius, several nodes
    assert tube.sum() >= 8
    assert np.max(np.abs(eq.x[seg] + np.pi / 2)) < 0.02
    assert np.ptp(p.r[tube]) < 0.01 * r0
    mean_r = float(np.mean(p.r[tube]))
    mid_r = float(p.r[np.argmin(np.abs(p.z - height / 2))])
    assert mean_r == pytest.approx(r0, rel=5e-3), f"tube radius {mean_r:.3f} vs R0 {r0:.3f}"
    assert mid_r == pytest.approx(r0, rel=5e-3), f"mid radius {mid_r:.3f} vs R0 {r0:.3f}"
    assert eq.pole_force == pytest.approx(f0, rel=1e-2), f"force {eq.pole_force:.4f} vs f0 {f0:.4f}"


def test_tether_force_below_overdrive_and_relaxing_to_f0():
    """A force 1.2 f0 exceeds the holding force at every tube length tested, so
    under force control it would keep pulling (no static tether above f0 on a
    tension reservoir).  The holding force overshoots f0 past the barrier
    (Derenyi et al. 2002) -- here near h ~ 800-900 nm, somewhat beyond where
    the far-field response z = F ln(R_patch/xi) / (2 pi lambda) reaches f0
    (~630 nm) -- and then
    relaxes to f0 in a damped oscillation (0.99 f0 at 1200 nm): closer at
    1500 and 3000 nm than at 1000 nm."""
    f0 = closed_forms.tether_force(KAPPA, LAM)
    forces = {}
    for h in (1000.0, 1500.0, 3000.0):
        eq = tether(h)
        assert pole_held(eq, h)
        assert eq.scaled_gradient <= eq.scene.solver.gtol
        forces[h] = eq.pole_force
        assert eq.pole_force < 1.2 * f0, (h, eq.pole_force / f0)
    assert forces[1000.0] > 1.03 * f0  # overshoot past the barrier
    assert abs(forces[3000.0] - f0) < abs(forces[1000.0] - f0)
    assert abs(forces[1500.0] - f0) < abs(forces[1000.0] - f0)
    assert abs(forces[3000.0] / f0 - 1.0) < 0.01


def test_pole_height_control_reports_converged_at_1000nm():
    eq = tether(1000.0)
    assert pole_held(eq, 1000.0)
    assert eq.scaled_gradient <= eq.scene.solver.gtol
    assert eq.converged, eq.message


def test_pole_height_control_linear_regime_matches_force_control():
    """At a small pole height, the holding force is h over the clamped-disc
    compliance z(F = 1 pN): the two controls are the same linear problem."""
    h = 10.0
    eq = solve(scene(pole={"height": h}))
    assert eq.converged and pole_held(eq, h)
    compliance = closed_forms.point_force_height_disc(1.0, KAPPA, LAM, patch_radius(eq))
    assert eq.pole_force == pytest.approx(h / compliance, rel=5e-3)


# ------------------------------------------------------------------ small point force
F_SMALL = 0.05


def test_small_force_height_clamped_disc():
    eq = pushed(F_SMALL)
    assert eq.converged, eq.message
    R = patch_radius(eq)
    # the fixed-area patch's edge moves inward a negligible amount
    assert abs(eq.profile.r[-1] - R) < 1e-6 * R
    z0 = closed_forms.point_force_height_disc(F_SMALL, KAPPA, LAM, R)
    assert eq.pole_height > 0
    assert eq.pole_height == pytest.approx(z0, rel=1e-2), (eq.pole_height, z0)


def test_small_force_linear_and_symmetric():
    z1 = pushed(F_SMALL).pole_height
    z2 = pushed(2 * F_SMALL).pole_height
    zm = pushed(-F_SMALL).pole_height
    assert z2 / z1 == pytest.approx(2.0, abs=1e-3)
    assert zm == pytest.approx(-z1, rel=1e-6)
    np.testing.assert_allclose(pushed(-F_SMALL).profile.z, -pushed(F_SMALL).profile.z, rtol=0, atol=1e-6 * z1)


def test_small_force_profile_clamped_disc():
    eq = pushed(F_SMALL)
    R = patch_radius(eq)
    zf = closed_forms.point_force_profile_disc(F_SMALL, KAPPA, LAM, R)
    p = eq.profile
    sel = (p.r >= 50.0) & (p.r <= 2000.0)
    assert sel.sum() >= 20
    err = np.max(np.abs(p.z[sel] - zf(p.r[sel])))
    assert err <= 0.02 * zf.pole, f"max |z - z_disc| = {err:.3e} nm, z(0) = {zf.pole:.3e} nm"


@functools.lru_cache(maxsize=None)
def confined(phi):
    linkers = {"stiffness": 0.1, "bond_length": 0.0}
    if phi is not None:
        linkers["phi"] = phi
    return solve(scene(force={"value": F_SMALL}, linkers=linkers))


@pytest.mark.parametrize("phi", [None, 0.5], ids=["steady", "fixed"])
def test_small_force_with_uniform_linker_confinement(phi):
    """bond_length = 0: phi = 1/(1 + zeta) everywhere (or the fixed phi), a
    uniform confinement k = rho phi k_lin on an effectively infinite patch."""
    eq = confined(phi)
    assert eq.converged, eq.message
    lk = eq.scene.linkers
    phi_value = 1.0 / (1.0 + lk.zeta) if phi is None else phi
    np.testing.assert_allclose(eq.phi, phi_value, rtol=1e-12)
    k = lk.density * lk.stiffness * phi_value
    z0 = closed_forms.point_force_height_confined(F_SMALL, KAPPA, LAM, k)
    p = eq.profile
    # the patch is large: the deflection has died out long before the edge
    assert np.max(np.abs(p.z[p.r > 0.25 * patch_radius(eq)])) < 1e-4 * z0
    assert eq.pole_height == pytest.approx(z0, rel=1e-2), (eq.pole_height, z0)
    # the confinement stiffens the membrane compared with the bare patch
    assert eq.pole_height < pushed(F_SMALL).pole_height


# ------------------------------------------------------------------ linker steady state
@functools.lru_cache(maxsize=None)
def linker_coupled(steps=None):
    """5 pN on linkers whose unbinding matters (zeta = 1, delta = 2 nm): the
    steady state (an Equilibrium), or with ``steps`` the kinetics run of that
    many 100 s steps (a Run).  The steady state's pole is 8% higher than with
    phi held at 1/(1 + zeta)."""
    d = {"mesh": {"nodes": 100}, "force": {"value": 5.0},
         "linkers": {"stiffness": 0.1, "bond_length": 2.0, "zeta": 1.0}}
    if steps is None:
        return solve(scene(**d))
    with tempfile.TemporaryDirectory() as work:
        return simulate(scene(time={"duration": 100.0 * steps, "steps": steps}, **d), work, progress=False)


def test_linker_steady_state_is_where_the_kinetics_relax():
    """Another method: the time loop, which advances phi by the exact Bell
    step at fixed shape (checked against the ODE in test_kinetics) and
    re-equilibrates, relaxes in 8 steps of 100 s (k_on dt = 10) to the shape
    the fixed-point solve returns (measured: pole heights 1.3e-4 apart, the
    two runs' grids differ; phi 3.6e-4 apart, against 0.12 of unbinding)."""
    eq = linker_coupled()
    assert eq.converged, eq.message
    lk = eq.scene.linkers
    held = solve(with_changes(eq.scene, {"linkers.phi": 1.0 / (1.0 + lk.zeta)}))
    assert eq.pole_height > 1.05 * held.pole_height  # the coupling matters here
    run = linker_coupled(steps=8)
    assert run.stop_reason == "completed"
    relaxed = run.final
    assert relaxed.pole_height == pytest.approx(eq.pole_height, rel=1e-3)
    phi_relaxed = np.interp(eq.profile.a_node, relaxed.profile.a_node, relaxed.phi)
    assert np.max(np.abs(phi_relaxed - eq.phi)) < 2e-3
    # Bell's law (signed, the default): the stretched bonds at the pole are
    # the least occupied; where the membrane dips below the cortex they bind
    # longer than at rest.
    z = eq.profile.z
    assert np.argmin(eq.phi) == np.argmax(z)
    assert eq.phi[0] < 0.9 / (1.0 + lk.zeta)
    rest = 1.0 / (1.0 + lk.zeta)
    assert np.all(eq.phi[z >= 0] <= rest + 1e-15)
    assert np.all(eq.phi[z < 0] >= rest - 1e-15)


# ------------------------------------------------------------------ energy bookkeeping
@pytest.mark.parametrize("which", ["bare", "linkers"])
def test_small_force_energy_is_minus_half_the_work(which):
    """Clapeyron's theorem: at the equilibrium of a linear elastic membrane
    under a point load, the stored energy is half the load's work, so the
    total is -F z_pole / 2 and the load term is -F z_pole (measured 7e-7 and
    2e-7 relative).  With phi fixed, the linker springs are quadratic too."""
    eq = pushed(F_SMALL) if which == "bare" else confined(0.5)
    parts = dict(eq.energy)
    work = F_SMALL * eq.pole_height
    assert parts["total"] == pytest.approx(-0.5 * work, rel=1e-4)
    assert parts["force"] == pytest.approx(-work, rel=1e-12)
    stored = [v for k, v in parts.items() if k not in ("total", "force")]
    assert all(v > 0 for v in stored) and sum(stored) == pytest.approx(0.5 * work, rel=1e-4)
    assert "pole" not in parts


def test_holding_force_is_the_energy_slope():
    """f = dE/dh under pole-height control: the reported force against central
    differences of the reported energy at h = 1000 +- 20 nm, 120 nodes
    (measured 4.2e-4; 1.7e-4 at 200 nodes, 9.8e-4 at 80)."""
    e = {h: solve(scene(nodes=120, pole={"height": h})) for h in (980.0, 1000.0, 1020.0)}
    assert all(eq.converged for eq in e.values())
    slope = (e[1020.0].energy["total"] - e[980.0].energy["total"]) / 40.0
    assert e[1000.0].pole_force == pytest.approx(slope, rel=2e-3)


# ------------------------------------------------------------------ converged flag
def recomputed_scaled_gradient(eq):
    g = grad(eq.problem.energy)(np.asarray(eq.x, float))
    return scaled_gradient(eq.problem, eq.x, g)


def test_converged_flag_false_when_out_of_iterations():
    # A coat bud needs tens of iterations (a small force, linear, needs few).
    eq = solve(scene(nodes=100, curvature={"value": 0.013, "area": 50265.0}, solver={"maxiter": 2}))
    assert eq.converged is False
    assert recomputed_scaled_gradient(eq) > eq.scene.solver.gtol


def test_converged_flag_true_is_a_small_gradient():
    eq = pushed(F_SMALL)
    assert eq.converged is True
    assert recomputed_scaled_gradient(eq) <= eq.scene.solver.gtol


# ------------------------------------------------------------------ slow studies
@pytest.mark.slow
def test_tether_force_extension_barrier():
    """Force-extension under pole-height control: linear at small h, a smooth
    maximum above f0, then relaxation to f0 (Derenyi et al. 2002)."""
    f0 = closed_forms.tether_force(KAPPA, LAM)
    hs = [50.0, 200.0, 400.0, 600.0, 800.0, 900.0, 1000.0, 1200.0, 2000.0, 3000.0]
    f = np.array([tether(h).pole_force for h in hs]) / f0
    k = np.argmax(f)
    assert 1.03 < f[k] < 1.25
    assert np.all(np.diff(f[: k + 1]) > 0)
    assert 400.0 < hs[k] < 1500.0
    assert abs(f[-1] - 1.0) < 0.01


def tube_window(z, height):
    """Nodes of a tether's tube window 0.4 h < z < 0.6 h ((k,) bool)."""
    return (z > 0.4 * height) & (z < 0.6 * height)


def tube_extrema(s, r, z):
    """Interior local extrema of r along a profile (a tether's tube), pole first.

    Each at the vertex of the parabola r(s) through the extreme node and its
    two neighbours; z there by linear interpolation.

    Parameters
    ----------
    s, r, z : (m,) float
        Arclength, radius, height, nm.

    Returns
    -------
    z_ext, delta : (k,) float
        Heights, nm, and r_ext / R0 - 1 of the extrema.
    """
    keep = np.concatenate([[True], np.diff(s) > 0.0])
    s, r, z = (np.asarray(v, float)[keep] for v in (s, r, z))
    dr = np.diff(r)
    i = np.flatnonzero(dr[:-1] * dr[1:] < 0.0) + 1
    z_ext, r_ext = [], []
    for k in i:
        c = np.polyfit(s[k - 1:k + 2] - s[k], r[k - 1:k + 2], 2)
        sv = -c[1] / (2.0 * c[0])
        r_ext.append(np.polyval(c, sv))
        z_ext.append(np.interp(sv, s[k - 1:k + 2] - s[k], z[k - 1:k + 2]))
    return np.array(z_ext), np.array(r_ext) / closed_forms.tether_radius(KAPPA, LAM) - 1.0


@pytest.mark.slow
def test_tether_converges_with_nodes():
    """Refinement study, 200 -> 1600 nodes at h = 3000 nm: the energy converges
    at second order (successive differences fall ~4x per doubling), and the
    holding force converges to f0 = 2 pi sqrt(kappa lambda0) at second order
    (measured f/f0 - 1: -1.56e-3, -3.87e-4, -9.97e-5, -4.60e-5; the last step
    meets the floor of the pole tolerance 1e-6 h and gtol 1e-7).  Under the
    seed's edge condition lambda(S) = lambda0 the tube's tension is lambda0,
    so f0 is the force's limit: the BVP on the same scene gives f0 to 2e-8.
    (Under ``edge = "frame"`` the edge tension is 1.0016 lambda0, the force
    0.08% above f0: what this docstring used to call a finite-patch effect.)

    The tube radius is not tested against R0 here: on a 3 um tube the window
    0.4 h < z < 0.6 h lies within five decay lengths sqrt(2) R0 of the foot,
    whose end mode (test_long_tether_tube_is_R0_with_its_end_modes) has an
    extremum r = R0 (1 + 3.06e-3) at z = 1295 nm inside it: the window's
    mean is R0 (1 + 1.10e-3) in the continuum.  That the minimiser converges
    to that continuum value is checked here against the BVP.

    The nodes stay on the tether start's graded distribution
    (``mesh.distribution = "uniform"``: no re-gridding), a fixed family of
    grids.  Adaptive grids are rebuilt from each solution, so their sequence
    is not a refinement family and the energy differences carry the grid's
    own noise: measured at gtol 1e-7, orders 1.95 and 1.25 adaptive, 1.98 and
    1.92 on the fixed grids.  Numbers: ``python benchmarks/tether_tube.py``."""
    f0 = closed_forms.tether_force(KAPPA, LAM)
    h = 3000.0
    energy, force = [], []
    for n in (200, 400, 800, 1600):
        # Solved to 1e-7: at the default 1e-6 the 1600-node energy moves by
        # 0.02 pN nm with the tolerance, a fifth of the difference measured.
        eq = solve(scene(nodes=n, pole={"height": h}, solver={"gtol": 1e-7},
                         mesh={"nodes": n, "distribution": "uniform"}))
        assert pole_held(eq, h, 1e-6)
        assert eq.scaled_gradient <= eq.scene.solver.gtol
        energy.append(eq.energy["total"])
        force.append(eq.pole_force)
    d = np.abs(np.diff(energy))
    orders = np.log2(d[:-1] / d[1:])
    assert np.all(orders >= 1.7), f"orders of the energy {orders}, differences {d}"
    error = np.array(force) / f0 - 1.0
    force_orders = np.log2(error[:2] / error[1:3])
    assert np.all(force_orders >= 1.7), f"orders of the force error {force_orders}, errors {error}"
    assert abs(error[-1]) < 1e-4, error
    # The same scene by the BVP (an independent method): the window's mean
    # radius is the continuum's, 1.1e-3 above R0 (the foot's end mode).
    res = bvp.solve_scene(eq.scene, tol=1e-7, eq=eq)
    assert res.converged, res.message
    assert abs(res.pole_force / f0 - 1.0) < 1e-6
    _, r_bvp, z_bvp, _ = res.dense(200001)
    mean_bvp = float(np.mean(r_bvp[tube_window(z_bvp, h)]))
    mean_em = float(np.mean(eq.profile.r[tube_window(eq.profile.z, h)]))
    assert abs(mean_em / mean_bvp - 1.0) < 1e-5, (mean_em, mean_bvp)


@pytest.mark.slow
def test_long_tether_tube_is_R0_with_its_end_modes():
    """A 6 um tether: its middle is the closed-form tube, and it approaches it
    as the closed-form end mode.

    Linearised about the cylinder r = R0 (energy per length pi kappa/(2r)
    + 2 pi lambda0 r, docs/model.md), a radius perturbation obeys
    d^4 delta/dz^4 + delta / R0^4 = 0: delta ~ exp(-x) cos(x + phase) with
    x = distance / (sqrt(2) R0).  So successive extrema of r from either end
    are pi sqrt(2) R0 = 427 nm apart and shrink by exp(-pi) = 0.0432.  At
    h = 6000 nm the window 0.4 h < z < 0.6 h is more than 11 decay lengths
    from both ends: its radius is R0 (the BVP: mean 3e-8, max 6e-7 from R0).

    Measured (``python benchmarks/tether_tube.py``), window mean r/R0 - 1:
    2.6e-8 at 200 nodes, 6.3e-8 at 1600 (max |r/R0 - 1| 3.1e-7, 3.7e-6);
    force -2.5e-3, -4.6e-5 from f0; at 1600 nodes the extrema with
    1e-4 < |delta| < 1e-2 come in two pairs, spacing 1.0055 pi sqrt(2) R0
    and amplitude ratios 1.009 and 1.003 exp(-pi)."""
    r0 = closed_forms.tether_radius(KAPPA, LAM)
    f0 = closed_forms.tether_force(KAPPA, LAM)
    h = 6000.0
    for n in (200, 1600):
        eq = solve(scene(nodes=n, pole={"height": h}, solver={"gtol": 1e-7},
                         mesh={"nodes": n, "distribution": "uniform"}))
        assert eq.converged, eq.message
        assert pole_held(eq, h, 1e-6)
        p = eq.profile
        window = tube_window(p.z, h)
        assert window.sum() >= 20
        delta = p.r[window] / r0 - 1.0
        assert abs(np.mean(delta)) < 1e-6, (n, np.mean(delta))
        assert np.max(np.abs(delta)) < 1e-5, (n, np.max(np.abs(delta)))
    assert abs(eq.pole_force / f0 - 1.0) < 1e-4
    z_ext, delta = tube_extrema(p.s, p.r, p.z)
    # linear (|delta| < 1e-2) and above the discretisation's 4e-6
    linear = (np.abs(delta) < 1e-2) & (np.abs(delta) > 1e-4)
    pairs = np.flatnonzero(linear[:-1] & linear[1:])
    assert pairs.size >= 2, (z_ext, delta)
    spacing = np.abs(z_ext[pairs + 1] - z_ext[pairs]) / (np.pi * np.sqrt(2.0) * r0)
    ratio = np.abs(delta[pairs + 1] / delta[pairs])
    ratio = np.where(ratio > 1.0, 1.0 / ratio, ratio) / np.exp(-np.pi)  # decaying away from either end
    assert np.all(delta[pairs] * delta[pairs + 1] < 0.0), delta  # the mode alternates
    assert np.all(np.abs(spacing - 1.0) < 0.02), spacing
    assert np.all(np.abs(ratio - 1.0) < 0.05), ratio
