"""Node distributions (energymin.solvers.grid)."""

import numpy as np
import pytest

from energymin.solvers import grid


def _limit_loops(t, d, n, max_ratio):
    """The slope limiter written as the two sequential sweeps it stands for."""
    for _ in range(2):
        u = grid._cumulative(t, d)
        u = u / u[-1]
        lim = np.log(max_ratio) * n
        logd = np.log(d)
        for i in range(1, d.size):
            logd[i] = max(logd[i], logd[i - 1] - lim * (u[i] - u[i - 1]))
        for i in range(d.size - 2, -1, -1):
            logd[i] = max(logd[i], logd[i + 1] - lim * (u[i + 1] - u[i]))
        d = np.exp(logd)
    return d


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_vectorised_limiter_equals_the_sweeps(seed):
    rng = np.random.default_rng(seed)
    t = np.sort(np.concatenate([[0.0, 1.0], rng.random(500)]))
    d = np.exp(4.0 * rng.standard_normal(t.size))
    n = 60
    d_ref = _limit_loops(t, d, n, 1.3)
    u = grid._cumulative(t, d_ref)
    u = u / u[-1]
    nodes = np.interp(np.linspace(0.0, 1.0, n + 1), u, t)
    nodes[0], nodes[-1] = 0.0, 1.0
    expected = np.diff(nodes) / np.diff(nodes).sum()
    got = grid.equidistribute(t, d, n, smoothing=0)
    np.testing.assert_allclose(got, expected, rtol=1e-10)


def test_uniform_density_gives_uniform_segments():
    t = np.linspace(0.0, 1.0, 1001)
    np.testing.assert_allclose(grid.equidistribute(t, np.ones_like(t), 40), 1.0 / 40, rtol=1e-12)


def test_neighbouring_segments_grow_by_at_most_about_max_ratio():
    """A density step of 100: the segments grade, they do not jump."""
    t = np.linspace(0.0, 1.0, 20001)
    d = np.where(t < 0.05, 100.0, 1.0)
    dt = grid.equidistribute(t, d, 80, max_ratio=1.3)
    assert dt.sum() == pytest.approx(1.0)
    ratio = dt[1:] / dt[:-1]
    assert np.max(ratio) <= 1.3 * 1.05 and np.min(ratio) >= 1.0 / (1.3 * 1.05)
    assert dt[-1] / dt[0] > 10.0  # and still refined where the density is high
