"""The Newton direction of the sparse KKT system (beyond MAX_DENSE).

* Where the Hessian is positive definite, the KKT direction is the dense
  Newton step -H^-1 g of autograd's exact Hessian and gradient, with its
  curvature p.H.p, unshifted; on both kinds of patch.
* Where it is indefinite, the direction is shifted until it descends with
  positive curvature, and the shifted KKT step solves (H + tau D) p = -g.
* Newton past MAX_DENSE (the sparse step) reaches the dense Newton's minimum:
  tests/test_solver_options.py.
"""

import numpy as np
import pytest
from autograd import grad
from autograd import hessian as exact_hessian

from energymin.solvers.kkt_newton import kkt_direction
from test_reduced_hessian import full_scene


@pytest.mark.parametrize("clamped", [False, True])
def test_kkt_direction_is_the_dense_newton_step(clamped):
    prob, x = full_scene(30, seed=0, clamped=clamped)
    H = np.asarray(exact_hessian(prob.energy)(x))
    g = np.asarray(grad(prob.energy)(x))
    assert np.min(np.linalg.eigvalsh(H)) > 0
    p, g_kkt, tau, curvature = kkt_direction(prob, x, prob.hessian_diagonal(x))
    newton = -np.linalg.solve(H, g)
    assert tau == 0.0
    assert np.max(np.abs(g_kkt - g)) <= 1e-12 * np.max(np.abs(g))
    assert np.max(np.abs(p - newton)) <= 1e-9 * np.max(np.abs(newton))
    assert curvature == pytest.approx(float(newton @ H @ newton), rel=1e-9)


def test_kkt_direction_is_shifted_where_the_hessian_is_indefinite():
    prob, x = full_scene(30, seed=3)
    H = np.asarray(exact_hessian(prob.energy)(x))
    g = np.asarray(grad(prob.energy)(x))
    assert np.min(np.linalg.eigvalsh(H)) < 0
    D = prob.hessian_diagonal(x)
    p, _, tau, curvature = kkt_direction(prob, x, D)
    assert tau > 0.0
    assert g @ p < 0.0 and curvature > 0.0
    assert curvature == pytest.approx(float(p @ H @ p), rel=1e-9)
    shifted = -np.linalg.solve(H + tau * np.diag(D), g)
    assert np.max(np.abs(p - shifted)) <= 1e-9 * np.max(np.abs(shifted))
