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
     {"solver.method": "trust-krylov", "solver.precondition": "diagonal"}],
    ids=["trust-krylov", "diagonal", "trust-krylov-diagonal"],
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
        with_changes(small_force(NODES), {"solver.method": "newton"})
    with pytest.raises(ValueError, match="unknown method"):
        minimize(None, np.zeros(3), method="newton")


def coat_problem(n=40):
    """A coat bud on a graded grid, started flat: a nonlinear problem of ``n`` angles."""
    sc = scene_from_dict({"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4e6},
                          "curvature": {"value": 0.013, "area": 50265.0}})
    return Problem(grid.graded(n, 0.2), sc.membrane.area, build_terms(sc), sc.membrane.kappa)


@pytest.mark.parametrize("options", [{}, {"precondition": "diagonal"}, {"method": "trust-krylov"}],
                         ids=["lbfgs", "lbfgs-diagonal", "trust-krylov"])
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
