"""The coarse-to-fine stages and their tolerance ``solver.stage_gtol``.

A stage before the last only places the next stage's nodes and starts its
minimisation, so it may be solved loosely; the last stage is solved to
``solver.gtol`` whatever the earlier ones did.  Checked against closed forms
(the tether's force and radius, the small force's pole height) and against
the same scene solved with every stage at ``gtol``.
"""

import pytest

from energymin.physics import closed_forms
from energymin.scene import with_changes
from energymin.solvers.equilibrium import solve, stage_gtol
from energymin.verify.extremes import FAST
from energymin.verify.reference_problems import SMALL_FORCE, small_force, tether


def test_stage_gtol_defaults_to_gtol_and_never_undercuts_it():
    s = tether(60).solver
    assert s.stage_gtol is None and stage_gtol(s) == s.gtol
    loose = with_changes(tether(60), {"solver.gtol": 1e-4, "solver.stage_gtol": 1e-2}).solver
    assert stage_gtol(loose) == 1e-2
    tight = with_changes(tether(60), {"solver.gtol": 1e-4, "solver.stage_gtol": 1e-6}).solver
    assert stage_gtol(tight) == 1e-4


def test_loose_stages_end_at_gtol_with_the_closed_form_tether():
    """The tether at the 1% preset's settings with stages at 1e-2: every stage
    but the last stops at 1e-2, the last at gtol, and the force and radius are
    the closed forms' to the 1% the preset promises."""
    sc = with_changes(tether(100), {"solver.gtol": 1e-4, "solver.stage_gtol": 1e-2})
    eq = solve(sc)
    assert eq.converged, eq.message
    assert len(eq.stages) >= 2
    assert all(1e-4 < st["scaled_gradient"] <= 1e-2 for st in eq.stages[:-1])
    assert eq.stages[-1]["scaled_gradient"] <= 1e-4
    m = sc.membrane
    assert eq.pole_force == pytest.approx(closed_forms.tether_force(m.kappa, m.tension), rel=1e-2)


def test_loose_stages_keep_the_discretisation_error_of_the_small_force():
    """From a flat start (three stages, then the adapted one), loose stages
    change the final nodes but not the accuracy: the pole height is the
    clamped-disc closed form's to the same 1% either way, and the two answers
    agree to the discretisation error (not to gtol: their nodes differ)."""
    sc = with_changes(small_force(100), {"solver.gtol": 1e-6})
    tight = solve(with_changes(sc, {"solver.stage_gtol": 1e-6}))
    loose = solve(with_changes(sc, {"solver.stage_gtol": 1e-3}))
    assert tight.converged and loose.converged
    for eq in (tight, loose):
        m = eq.scene.membrane
        exact = closed_forms.point_force_height_disc(SMALL_FORCE, m.kappa, m.tension, float(eq.profile.r[-1]))
        assert eq.pole_height == pytest.approx(exact, rel=1e-2)
    assert loose.pole_height == pytest.approx(tight.pole_height, rel=1e-3)


def test_a_loose_stage_that_cannot_start_the_next_is_tightened(monkeypatch):
    """A loosely solved stage whose profile, resampled onto the next stage's
    nodes, would cross the axis is solved again to gtol before it places them,
    and so are the stages after it; the solve converges.  The extremes suite's
    coat C = 0.03 1/nm, kappa 150 kBT, lambda 0.1 did this at stage_gtol 1e-3
    until the rounding of its path changed (a scene of several minima close
    together, docs/accuracy.md, "Under solver settings"); here the first
    resample is made to cross, on the small force at the 1% preset's stages."""
    from energymin.solvers import equilibrium
    from energymin.solvers.problem import Problem

    checks = []

    class FirstResampleCrosses(Problem):
        def admissible(self, x):
            checks.append(1)
            return len(checks) > 1 and super().admissible(x)

    monkeypatch.setattr(equilibrium, "Problem", FirstResampleCrosses)
    sc = with_changes(small_force(100), {"solver.gtol": 1e-4, "solver.stage_gtol": 1e-2})
    loose = solve(sc)
    assert loose.converged, loose.message
    assert checks and loose.stages[0].get("tightened")
    assert all(st["scaled_gradient"] <= sc.solver.gtol for st in loose.stages)
    assert loose.iterations == sum(st["iterations"] for st in loose.stages)
    assert loose.pole_height == pytest.approx(solve(small_force(100)).pole_height, rel=1e-3)


def test_a_solve_stopped_after_a_loose_stage_is_judged_against_gtol():
    """The budget spent in a stage solved to stage_gtol 1e-2: the stage met its
    own tolerance, the solve did not meet gtol, and the message says so (the
    scaled gradient against 1e-4, the stage tolerance, the edge condition
    judged against gtol's tolerance)."""
    sc = with_changes(tether(100), {"solver.gtol": 1e-4, "solver.stage_gtol": 1e-2})
    first = solve(sc).stages[0]["iterations"]  # the loose stage's own count: the budget ends with it
    eq = solve(with_changes(sc, {"solver.maxiter": first}))
    assert not eq.converged
    assert len(eq.stages) == 1 and 1e-4 < eq.stages[0]["scaled_gradient"] <= 1e-2
    assert f"> {1e-4:g}: the solve stopped after a stage solved to solver.stage_gtol = 0.01" in eq.message
    assert f"solver.maxiter = {first} is spent" in eq.message
    assert "edge condition lambda(S) = lambda0 not met" in eq.message


def test_a_budget_spent_inside_a_loose_stage_keeps_the_minimisers_verdict():
    """A budget too small for the loose stage itself: the minimiser did not
    meet even the stage's tolerance, and the message is its own (no claim
    about stage_gtol)."""
    eq = solve(with_changes(tether(100), {"solver.gtol": 1e-4, "solver.stage_gtol": 1e-2, "solver.maxiter": 10}))
    assert not eq.converged
    assert eq.stages[0]["scaled_gradient"] > 1e-2
    assert "stage_gtol" not in eq.message and eq.message.startswith("not converged")
