"""The extremes suite (energymin.verify.extremes): at and beyond the seed's
parameter ranges every scene converges, with an energy that checks out, a
small scaled gradient and an embedded profile, or stops and says why.

The fast subset runs here; the whole grid is a slow test
(``pytest -m slow tests/test_extremes.py``) whose table is in docs/accuracy.md.
"""

import numpy as np
import pytest

from energymin.physics import closed_forms
from energymin.verify import extremes
from energymin.solvers.equilibrium import solve
from energymin.physics.units import KBT

#: What each fast case must do: its status and, for a stop, words of the
#: reason that name the physics.  A case that stops converging, or starts
#: converging where it should stop, fails here (``status == "FAIL"`` alone
#: would let a "stopped" case through whatever it stopped on).
EXPECTED = {
    "force F=30 lambda=0.001": ("stopped", ["tether barrier", "stopped after stage 1"]),
    "force F=0.01 lambda=0.1": ("converged", []),
    "force F=30 k_lin=0.5 zeta=0.001": ("converged", []),
    # under the seed's edge condition (the default) the patch cannot hold it: the
    # clamped patch would need an edge radius below its floor
    "pressure p=0.001": ("stopped", ["edge condition", "no equilibrium on this patch"]),
    "pressure p=1e-06 k_lin=0.01 zeta=1": ("converged", []),
    "coat C=0.05 kappa=10kBT lambda=0.0001": ("stopped", ["crosses itself"]),
    # a 4.4 nm neck at 100 nodes since the coat edge has its own share of the
    # nodes (grid.EDGE_SHARE); before, the 50-node resampling crossed the axis
    "coat C=0.03 kappa=150kBT lambda=0.1": ("converged", []),
    "tether nodes=20": ("converged", []),
}


@pytest.fixture(scope="module")
def fast():
    """name -> (status, reason, checks, equilibrium), classified as run_case does."""
    out = {}
    for case in extremes.cases(full=False):
        eq = solve(case.scene())
        out[case.name] = (*extremes.classify(eq), eq)
    return out


def test_every_fast_case_has_its_expected_outcome(fast):
    assert set(fast) == set(EXPECTED), "give each new fast case its expected outcome in EXPECTED"
    for name, (status, reason, _, _) in fast.items():
        want, words = EXPECTED[name]
        assert status == want, (name, status, reason)
        for w in words:
            assert w in reason, (name, w, reason)


def test_converged_cases_check_out(fast):
    for name, (status, _, checks, _) in fast.items():
        if status == "converged":
            assert checks["finite"] and not checks["crosses_itself"]
            assert checks["energy_rel_error"] <= extremes.ENERGY_RTOL


def _membrane(eq):
    m = eq.scene.membrane
    return m.kappa, m.tension, float(np.sqrt(m.area / np.pi))


def test_small_force_on_a_tense_membrane_is_the_clamped_disc(fast):
    """0.01 pN at lambda0 = 0.1 pN/nm: linear response (measured 0.07% off at 40 nodes)."""
    eq = fast["force F=0.01 lambda=0.1"][3]
    kappa, lam, R = _membrane(eq)
    assert eq.pole_height == pytest.approx(closed_forms.point_force_height_disc(0.01, kappa, lam, R), rel=1e-2)


def test_linkers_hold_30_pN_near_the_linear_confined_response(fast):
    """Stiff, strongly bound linkers (rho k_lin = 2e-4 pN/nm^3) hold 30 pN to
    about the linear response of a uniformly confined membrane (19.40 nm;
    measured 19.97 nm: the slopes reach ~0.6 and the pole's linkers let go a
    little, phi 0.9967 against 0.9990 far away)."""
    eq = fast["force F=30 k_lin=0.5 zeta=0.001"][3]
    kappa, lam, _ = _membrane(eq)
    lk = eq.scene.linkers
    z_lin = closed_forms.point_force_height_confined(30.0, kappa, lam, lk.density * lk.stiffness / (1 + lk.zeta))
    assert eq.pole_height == pytest.approx(z_lin, rel=0.1)
    assert eq.phi[0] < eq.phi[-1] == pytest.approx(1 / (1 + lk.zeta))


def test_weak_pressure_on_linkers_is_an_elastic_foundation(fast):
    """Away from the pole and the edge, k z = p with k = rho k_lin phi
    (measured 2e-5 off at r = 1000 nm; the pole itself is 17% high at 40
    nodes and converges to p/k under refinement: 0.509 at 100, 0.502 at 200)."""
    eq = fast["pressure p=1e-06 k_lin=0.01 zeta=1"][3]
    p, lk = eq.profile, eq.scene.linkers
    z, phi = np.interp(1000.0, p.r, p.z), np.interp(1000.0, p.r, eq.phi)
    assert z == pytest.approx(1e-6 / (lk.density * lk.stiffness * phi), rel=1e-3)


def test_coarse_tether_holds_its_pole_near_f0(fast):
    """20 nodes: the pole is held at 3000 nm by a force 7% above f0 (measured)."""
    eq = fast["tether nodes=20"][3]
    kappa, lam, _ = _membrane(eq)
    assert eq.pole_height == pytest.approx(3000.0, rel=1e-6)
    assert eq.pole_force == pytest.approx(closed_forms.tether_force(kappa, lam), rel=0.1)


def test_linkers_hold_what_the_bare_membrane_cannot(fast):
    """30 pN is eight times f0 = 3.8 pN of the bare membrane, which gives way;
    the same force on the linkers deforms it by tens of nm."""
    assert fast["force F=30 lambda=0.001"][0] == "stopped"
    assert 1.0 < fast["force F=30 k_lin=0.5 zeta=0.001"][3].pole_height < 100.0


def test_neck_finer_than_the_nodes_keeps_an_admissible_result():
    """A 3 nm neck on a stiff, tense membrane (C = 0.032 1/nm; the fast case
    C = 0.03 converges since the coat edge has its share of the nodes):
    refining would pass the neck through the axis (from 41 to 50 nodes at
    1c4c5f2; from 2026-12-22, with another rounding of the path, from the
    third stage's 100 nodes to the adapted 100); the solve keeps the last
    stage's result."""
    case = extremes.Case("coat C=0.032 kappa=150kBT lambda=0.1", "coat",
                         {"membrane": {"kappa_kBT": 150.0, "tension": 0.1},
                          "curvature": {"value": 0.032, "area": extremes.COAT_AREA}})
    eq = solve(case.scene())
    status, reason, checks = extremes.classify(eq)
    assert status == "stopped" and "crosses the axis" in reason
    assert checks["admissible"] and np.all(eq.profile.r[1:] > 0)
    assert "stopped after stage" in reason and f"at {eq.nodes} nodes" in reason
    assert len(eq.stages) < 4  # the plan: 41, 50, 100 nodes and the adapted 100


def test_run_grid_and_table_of_one_case():
    """run_case's row (the table's source) and its line in the table."""
    case = next(c for c in extremes.FAST if c.name == "force F=0.01 lambda=0.1")
    (row,) = extremes.run_grid([case])
    assert row["status"] == "converged" and row["iterations"] > 0
    kappa, lam = 90.0 * KBT, 0.1
    R = float(np.sqrt(4.0e7 / np.pi))
    assert row["pole_height"] == pytest.approx(closed_forms.point_force_height_disc(0.01, kappa, lam, R), rel=1e-2)
    lines = extremes.format_table([row]).splitlines()
    cells = [c.strip() for c in lines[2].strip("|").split("|")]
    assert cells[:3] == [case.name, "40", "converged"]
    assert float(cells[5]) == pytest.approx(row["pole_height"], rel=1e-3)
    assert lines[-1] == "Counts: converged 1"


@pytest.mark.slow
def test_whole_grid(tmp_path):
    rows = extremes.run_grid()
    (tmp_path / "extremes.md").write_text(extremes.format_table(rows))
    bad = {r["name"]: r["reason"] for r in rows if r["status"] == "FAIL"}
    assert not bad, bad


def test_a_set_option_reaches_the_solver():
    """``--set solver.method=newton`` changes the minimiser of every case: the
    20-node tether takes more Hessians under Newton than under L-BFGS (none, or
    those of a Newton finish where L-BFGS stalls), and both reach the same
    energy (within gtol's promise) with the pole held at 3000 nm."""
    case = next(c for c in extremes.FAST if c.name == "tether nodes=20")
    overrides = extremes.parse_overrides(["solver.method=newton"])
    assert case.scene(overrides).solver.method == "newton"
    lbfgs, newton = extremes.run_case(case), extremes.run_case(case, overrides)
    assert lbfgs["status"] == newton["status"] == "converged"
    assert lbfgs["hessians"] < newton["hessians"]
    assert newton["pole_height"] == pytest.approx(3000.0, rel=1e-6)
    assert newton["energy"] == pytest.approx(lbfgs["energy"], rel=1e-6)


def test_a_set_option_the_schema_refuses_names_the_key(capsys):
    with pytest.raises(SystemExit) as exc:
        extremes.main(["--fast", "--set", "solver.method=newton-raphson"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--set" in err and "solver.method" in err and "lbfgs" in err


def test_the_coat_second_order_settings_stop_on_has_several_minima():
    """``coat C=0.03 kappa=150kBT lambda=0.1`` converges by default and stops
    under ``solver.method = "newton"`` (docs/accuracy.md, "Under solver
    settings"): not a convergence failure, its 41-node first stage has more
    than one local minimum.  On that problem, from the same start, Newton
    reaches the solve's own stage result (8288 pN nm, a 2.25 nm neck that the
    50-node stage cannot resample), L-BFGS a minimum 3140 pN nm lower (5147
    pN nm, a 4.8 nm neck); both Hessians are positive definite."""
    from energymin.solvers.guess import initial_guess
    from energymin.solvers.hessian import hessian
    from energymin.solvers.minimizer import minimize

    case = next(c for c in extremes.GRID if c.name == "coat C=0.03 kappa=150kBT lambda=0.1")
    scene = case.scene({"solver.method": "newton"})
    eq = solve(scene)
    status, reason, _ = extremes.classify(eq)
    assert status == "stopped" and "crosses the axis" in reason and "at 41 nodes" in reason
    dt, x0 = initial_guess(scene, eq.problem.n)
    assert np.allclose(dt, eq.problem.dt)
    s = scene.solver
    nt = minimize(eq.problem, x0, s.gtol, s.maxiter, s.history, method="newton")
    lb = minimize(eq.problem, x0, s.gtol, s.maxiter, s.history, method="lbfgs")
    assert nt.converged and lb.converged and nt.energy == pytest.approx(eq.energy["total"], rel=1e-9)
    assert lb.energy < nt.energy - 3000.0
    assert min(eq.problem.profile(lb.x).r[1:]) > 2 * min(eq.problem.profile(nt.x).r[1:])
    for m in (lb, nt):
        assert np.linalg.eigvalsh(hessian(eq.problem, m.x, scheme="central"))[0] > 0.0
