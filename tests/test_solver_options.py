"""The solver options reach the same equilibrium; the minimiser's result says why it stopped.

``solver.method`` (L-BFGS-B or trust-region Newton-Krylov with autograd
Hessian-vector products) and ``solver.precondition`` change how the
minimum is found, not where it is: on a closed-form problem both agree with
the closed form, and with each other to the solver tolerance.
"""

import numpy as np
import pytest

from energymin.physics import closed_forms
from energymin.verify.reference_problems import SMALL_FORCE, small_force, tether
from energymin.physics.model import build_terms
from energymin.solvers import grid
from energymin.solvers.equilibrium import solve
from energymin.solvers.minimizer import minimize
from energymin.solvers.problem import Problem
from energymin.scene import SceneError, scene_from_dict, with_changes

NODES = 60


def small(**changes):
    return solve(with_changes(small_force(NODES), changes))


@pytest.mark.parametrize(
    "changes",
    [{"solver.method": "trust-krylov"}, {"solver.precondition": "diagonal"},
     {"solver.method": "trust-krylov", "solver.precondition": "diagonal"},
     {"solver.method": "newton"}, {"solver.method": "lbfgs-newton"}, {"solver.precondition": "hessian"}],
    ids=["trust-krylov", "diagonal", "trust-krylov-diagonal", "newton", "lbfgs-newton", "hessian"],
)
def test_small_force_same_equilibrium(changes):
    ref = small()
    eq = small(**changes)
    assert eq.converged, eq.message
    assert eq.pole_height == pytest.approx(ref.pole_height, rel=1e-5)
    assert eq.energy["total"] == pytest.approx(ref.energy["total"], rel=1e-6)
    m = eq.scene.membrane
    exact = closed_forms.point_force_height_disc(SMALL_FORCE, m.kappa, m.tension, float(eq.profile.r[-1]))
    assert eq.pole_height == pytest.approx(exact, rel=1e-2)


def test_trust_krylov_counts_hessian_products():
    eq = small(**{"solver.method": "trust-krylov"})
    assert eq.hessian_products > 0
    assert small().hessian_products == 0


def test_trust_krylov_tether_force():
    """A tether held at 3000 nm: the holding force is f0 to the 60-node
    discretisation error, with either method."""
    sc = tether(NODES)
    ref = solve(sc)
    eq = solve(with_changes(sc, {"solver.method": "trust-krylov"}))
    assert eq.converged, eq.message
    f0 = closed_forms.tether_force(sc.membrane.kappa, sc.membrane.tension)
    assert eq.pole_force == pytest.approx(f0, rel=1e-2)
    assert eq.pole_force == pytest.approx(ref.pole_force, rel=1e-4)


def test_loose_gtol_holds_pole_to_gtol():
    """Pole-height control holds the height to a relative max(1e-6, gtol)."""
    sc = with_changes(tether(NODES), {"solver.gtol": 1e-4})
    eq = solve(sc)
    assert eq.converged, eq.message
    assert abs(eq.pole_height / sc.pole.height - 1.0) <= 1e-4


def test_unknown_method_rejected():
    with pytest.raises(SceneError, match="solver.method"):
        with_changes(small_force(NODES), {"solver.method": "bfgs"})
    with pytest.raises(ValueError, match="unknown method"):
        minimize(None, np.zeros(3), method="bfgs")
    with pytest.raises(ValueError, match="unknown precondition"):
        minimize(None, np.zeros(3), precondition="exact")


def coat_problem(n=40):
    """A coat bud on a graded grid, started flat: a nonlinear problem of ``n`` angles."""
    sc = scene_from_dict({"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4e6},
                          "curvature": {"value": 0.013, "area": 50265.0}})
    return Problem(grid.graded(n, 0.2), sc.membrane.area, build_terms(sc), sc.membrane.kappa)


@pytest.mark.parametrize("options", [{}, {"precondition": "diagonal"}, {"method": "trust-krylov"},
                                     {"method": "newton"}, {"method": "lbfgs-newton"}, {"precondition": "hessian"}],
                         ids=["lbfgs", "lbfgs-diagonal", "trust-krylov", "newton", "lbfgs-newton", "lbfgs-hessian"])
def test_iteration_log(options):
    """One log row per iteration (over restarts); every accepted step lowers
    the energy (the line search's sufficient decrease, the trust region's
    accepted reduction); the last row is the returned point, where the
    stopping rule saw the scaled gradient below gtol."""
    prob = coat_problem()
    m = minimize(prob, np.zeros(prob.n), 1e-8, **options)
    assert m.converged and m.status == "converged", m.message
    assert len(m.log) == m.iterations > 5
    assert np.all(np.diff(m.log.energy) < 0.0)
    assert m.log.energy[-1] == pytest.approx(m.energy, rel=1e-12)
    assert m.log.energy[-1] == pytest.approx(prob.energy(m.x), rel=1e-12)
    assert m.log.scaled_gradient[-1] <= 1e-8 < m.log.scaled_gradient[0]
    # the stopping rule's measure uses the diagonal of each run's start; the
    # verdict's, that of the end: the same to the change of the shape
    assert m.scaled_gradient == pytest.approx(m.log.scaled_gradient[-1], rel=0.5)


def test_status_says_why_it_stopped():
    prob = coat_problem()
    m = minimize(prob, np.zeros(prob.n), 1e-8, maxiter=5)
    assert (m.status, m.converged, m.iterations, len(m.log)) == ("maxiter", False, 5, 5)
    assert m.scaled_gradient > 1e-8
    again = minimize(prob, minimize(prob, np.zeros(prob.n), 1e-8).x, 1e-6)
    assert again.status == "converged" and again.iterations == 0 and len(again.log) == 0
    assert again.message.startswith("converged; scipy: already converged at the start")
    crossing = np.full(prob.n, 2.0)  # every segment points back toward the axis
    assert not prob.admissible(crossing)
    with np.errstate(invalid="ignore"):  # its energy is evaluated, and is not a number
        bad = minimize(prob, crossing, 1e-8)
    assert bad.status == "inadmissible start" and not bad.converged and len(bad.log) == 0


@pytest.mark.parametrize("method", ["lbfgs", "trust-krylov", "newton"])
def test_a_converged_start_is_returned_as_it_is(method):
    """From a minimum (an outer loop's next minimisation starts from one
    often) every method returns at once, without a step and without a
    floating-point warning: scipy's trust-krylov checks no stopping rule
    before its first step, and its subproblem solver formed 0 * inf on the
    gradient of 6.5e-10 it was given there."""
    import warnings
    prob = coat_problem()
    x = minimize(prob, np.zeros(prob.n), 1e-9).x
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        again = minimize(prob, x, 1e-6, method=method)
    assert again.converged and again.iterations == 0 and len(again.log) == 0
    assert np.array_equal(again.x, x)


def test_spent_budget_stops_the_stages_and_says_so():
    """solver.maxiter spent on the first, coarse stage: the finer stages are
    not solved, the result is not converged, and its message gives both
    reasons (the budget, and the stage it stopped after)."""
    eq = small(**{"solver.maxiter": 2})
    assert not eq.converged
    assert len(eq.stages) == 1 and eq.stages[0]["nodes"] < NODES
    assert eq.iterations == 2
    assert "the iteration budget solver.maxiter = 2 is spent" in eq.message
    assert eq.message.endswith("; stopped after stage 1 of 3")


def test_newton_agrees_with_lbfgs_and_converges_fast():
    """From a flat start on the coat bud: the same minimum as L-BFGS (to the
    tolerance), in fewer iterations (15 against 25), each with at most one
    Hessian; below a scaled gradient of 1e-3 the steps divide it by at least
    4 on average (a stale factor's step is kept without a new Hessian only if
    it divides it by 4; measured: 5 to 8 each)."""
    prob = coat_problem()
    ref = minimize(prob, np.zeros(prob.n), 1e-10)
    m = minimize(prob, np.zeros(prob.n), 1e-10, method="newton")
    assert m.converged and m.status == "converged", m.message
    assert m.energy == pytest.approx(ref.energy, rel=1e-12)
    assert np.max(np.abs(m.x - ref.x)) <= 1e-6 * np.max(np.abs(ref.x))
    assert 0 < m.hessians <= m.iterations < ref.iterations
    g = m.log.scaled_gradient
    late = np.flatnonzero(g < 1e-3)
    assert late.size >= 3
    assert (g[-1] / g[late[0]]) ** (1.0 / (late.size - 1)) <= 0.25


def test_polish_and_hessian_preconditioner_count_their_hessians():
    prob = coat_problem()
    polish = minimize(prob, np.zeros(prob.n), 1e-10, method="lbfgs-newton")
    assert polish.converged and polish.hessians >= 1
    # the L-BFGS part stopped at the hand-over measure, Newton took it from there
    from energymin.solvers.newton import POLISH_FROM
    g = polish.log.scaled_gradient
    handover = np.flatnonzero(g <= POLISH_FROM)[0]
    newton_steps = polish.iterations - handover - 1
    assert 1 <= polish.hessians <= newton_steps
    assert (g[-1] / g[handover]) ** (1.0 / newton_steps) <= 0.25
    pre = minimize(prob, np.zeros(prob.n), 1e-8, precondition="hessian")
    assert pre.converged and pre.hessians == 1 + pre.restarts
    assert minimize(prob, np.zeros(prob.n), 1e-10).hessians == 0


def test_newton_backtracks_from_inadmissible_points():
    """Newton's line search never evaluates an inadmissible point: here the
    first three trial points of the first step are declared inadmissible
    (as a profile through the axis would be); the search halves the step
    three times, evaluates only admissible points, and reaches the minimum
    L-BFGS finds."""
    from dataclasses import dataclass

    prob = coat_problem()
    ref = minimize(prob, np.zeros(prob.n), 1e-10)
    rejected, evaluated = [], []

    @dataclass(frozen=True)
    class Fenced(Problem):
        def admissible(self, x):
            if np.any(x) and len(rejected) < 3:
                rejected.append(np.array(x, copy=True))
                return False
            return Problem.admissible(self, x)

        def energy(self, x):
            if np.ndim(x) == 1:
                evaluated.append(np.array(getattr(x, "_value", x), copy=True))
            return Problem.energy(self, x)

    fenced = Fenced(prob.dt, prob.area, prob.terms, prob.kappa)
    m = minimize(fenced, np.zeros(prob.n), 1e-10, method="newton")
    assert m.converged, m.message
    assert len(rejected) == 3
    # the trial steps halve: x0 + p, x0 + p/2, x0 + p/4 (x0 = 0)
    assert np.allclose(rejected[1], 0.5 * rejected[0], rtol=0, atol=1e-15)
    assert np.allclose(rejected[2], 0.25 * rejected[0], rtol=0, atol=1e-15)
    assert not any(np.array_equal(e, r) for e in evaluated for r in rejected)
    assert any(np.allclose(e, 0.125 * rejected[0], rtol=0, atol=1e-15) for e in evaluated)
    assert m.energy == pytest.approx(ref.energy, rel=1e-12)


def test_newton_beyond_max_dense_takes_the_sparse_kkt_step(monkeypatch):
    """Past MAX_DENSE Newton's direction comes from the sparse KKT system: the same minimum."""
    from energymin.solvers import newton as newton_module

    prob = coat_problem()
    dense = minimize(prob, np.zeros(prob.n), 1e-8, method="newton")
    monkeypatch.setattr(newton_module, "MAX_DENSE", 10)
    sparse = minimize(prob, np.zeros(prob.n), 1e-8, method="newton")
    assert dense.converged and sparse.converged and sparse.hessians > 0
    assert sparse.energy == pytest.approx(dense.energy, rel=1e-12)
    assert np.max(np.abs(sparse.x - dense.x)) <= 1e-6


def test_newton_tether_force():
    sc = tether(NODES)
    f0 = closed_forms.tether_force(sc.membrane.kappa, sc.membrane.tension)
    ref = solve(sc)
    for method in ("newton", "lbfgs-newton"):
        eq = solve(with_changes(sc, {"solver.method": method}))
        assert eq.converged, eq.message
        assert eq.hessians > 0
        assert eq.pole_force == pytest.approx(f0, rel=1e-2)
        assert eq.pole_force == pytest.approx(ref.pole_force, rel=1e-4)


def test_warm_start_carries_the_hessian_factor():
    """A warm start with the last solve's factor (``solve(..., memory=...)``)
    on the same nodes takes no new Hessian for a small change of the load,
    and finds the equilibrium a fresh solve finds."""
    sc = with_changes(small_force(NODES), {"solver.method": "newton", "mesh.distribution": "uniform"})
    eq = solve(sc)
    assert eq.converged and eq.hessians > 0 and eq.hessian_memory is not None
    moved = with_changes(sc, {"force.value": 1.02 * SMALL_FORCE})
    warm = solve(moved, x0=eq.x, dt0=eq.problem.dt, adapt=False, memory=eq.hessian_memory)
    cold = solve(moved, x0=eq.x, dt0=eq.problem.dt, adapt=False)
    assert warm.converged and cold.converged
    assert warm.hessians == 0 < cold.hessians
    assert warm.pole_height == pytest.approx(cold.pole_height, rel=1e-6)


def test_a_stalled_newton_hands_over_to_lbfgs():
    """Where Newton's line search finds no admissible lower point (here every
    trial point of the first Newton step is declared inadmissible), L-BFGS
    goes on from where it stopped, reaches the same minimum, and the
    message and the counts say so."""
    from dataclasses import dataclass

    from energymin.solvers.newton import MAX_HALVINGS

    prob = coat_problem()
    ref = minimize(prob, np.zeros(prob.n), 1e-8)
    calls = []

    @dataclass(frozen=True)
    class Fenced(Problem):
        def admissible(self, x):
            if np.any(x) and len(calls) < MAX_HALVINGS:
                calls.append(1)
                return False
            return Problem.admissible(self, x)

    fenced = Fenced(prob.dt, prob.area, prob.terms, prob.kappa)
    m = minimize(fenced, np.zeros(prob.n), 1e-8, method="newton")
    assert len(calls) == MAX_HALVINGS
    assert m.converged, m.message
    assert "L-BFGS after newton stalled" in m.message and "line search found no lower" in m.message
    assert m.hessians == 1 and len(m.log) == m.iterations > 0
    assert m.energy == pytest.approx(ref.energy, rel=1e-10)


def test_newton_out_of_patience_hands_over_to_lbfgs(monkeypatch):
    from energymin.solvers import newton as newton_module

    monkeypatch.setattr(newton_module, "PATIENCE", 2)
    prob = coat_problem()
    ref = minimize(prob, np.zeros(prob.n), 1e-8)
    m = minimize(prob, np.zeros(prob.n), 1e-8, method="newton")
    assert m.converged, m.message
    assert "L-BFGS after newton stalled: " in m.message and "not converged in 2 iterations" in m.message
    assert m.hessians <= 2 < m.iterations
    assert m.energy == pytest.approx(ref.energy, rel=1e-10)


def test_newton_counts_its_hessians_in_the_records(tmp_path):
    """summary.json and to_dict() carry the dense Hessians a second-order setting took
    (none under the default), as they carry the Hessian-vector products of trust-krylov."""
    import json

    from energymin.output.run_writer import write_run

    eq = small(**{"solver.method": "newton"})
    assert eq.converged and eq.hessians > 0
    assert eq.to_dict()["hessians"] == eq.hessians
    write_run(eq, tmp_path / "out")
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["hessians"] == eq.hessians
    assert small().to_dict()["hessians"] == 0




@pytest.mark.parametrize("amplitude", [0.002, 0.02])
def test_newton_goes_on_where_lbfgs_stalls_near_the_minimum(monkeypatch, amplitude):
    """Where L-BFGS's line searches fail above gtol (status "stalled") within
    POLISH_FROM of the minimum, the minimiser goes on with Newton from that
    point: here L-BFGS is made to stall after three iterations, and the result
    converges, says so, and counts and logs the iterations of both.  Farther
    out (the larger perturbation) the stall is returned as it is."""
    from energymin.solvers import minimizer
    from energymin.solvers.newton import POLISH_FROM

    eq = solve(tether(NODES))
    x0 = eq.x + amplitude * np.sin(0.37 * np.arange(eq.x.size))
    real = minimizer._lbfgs
    stalled = []

    def stalls(problem, x, gtol, maxiter, *args):
        m = real(problem, x, gtol, 3, *args)  # three iterations, then as if the line search failed
        stalled.append(m.scaled_gradient)
        return minimizer.replace(m, status="stalled", converged=False)

    monkeypatch.setattr(minimizer, "_lbfgs", stalls)
    m = minimize(eq.problem, x0, gtol=1e-8)
    if stalled[0] > POLISH_FROM:
        assert amplitude == 0.02 and not m.converged and m.hessians == 0 and m.iterations == 3
        return
    assert amplitude == 0.002
    assert m.converged and m.scaled_gradient <= 1e-8
    assert "Newton after L-BFGS stalled" in m.message
    assert m.iterations > 3 and len(m.log.energy) == m.iterations
    assert np.all(np.diff(m.log.energy) <= 1e-9 * abs(m.log.energy[0]))


def test_no_restart_from_a_run_that_did_not_lower_the_energy(monkeypatch):
    """A run that ends at no lower energy than its start would be repeated
    exactly by a restart (the same change of variables from the same point):
    L-BFGS stops restarting there (and Newton finishes near the minimum)."""
    from energymin.solvers import minimizer

    eq = solve(tether(NODES))
    x0 = eq.x + 1e-4 * np.sin(0.37 * np.arange(eq.x.size))
    runs = []
    real = minimizer._scipy_minimize

    def stands_still(fun, y0, **kwargs):
        runs.append(1)
        res = real(fun, y0, **{**kwargs, "options": {**kwargs["options"], "maxiter": 1}})
        res.x, res.nit, res.message = np.zeros_like(y0), 1, "ABNORMAL: (forced by the test)"
        return res

    monkeypatch.setattr(minimizer, "_scipy_minimize", stands_still)
    m = minimizer._lbfgs(eq.problem, x0, 1e-10, 100, 10, 4, "gauss-newton")
    assert len(runs) == 1 and m.restarts == 0 and m.status == "stalled"
    np.testing.assert_array_equal(m.x, x0)
