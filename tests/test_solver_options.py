"""The solver options reach the same equilibrium.

``solver.method`` (L-BFGS-B or trust-region Newton-Krylov with autograd
Hessian-vector products) and ``solver.precondition`` change how the
minimum is found, not where it is: on a closed-form problem both agree with
the closed form, and with each other to the solver tolerance.
"""

import numpy as np
import pytest

from energymin.physics import closed_forms
from energymin.verify.reference_problems import SMALL_FORCE, small_force, tether
from energymin.solvers.equilibrium import solve
from energymin.solvers.minimizer import minimize
from energymin.scene import SceneError, with_changes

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
