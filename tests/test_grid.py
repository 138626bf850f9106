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


# --- field edges (grid.material_edges and the edge share) -------------------------------------

from energymin.physics.fields import CoatStep  # noqa: E402
from energymin.scene import scene_from_dict, with_changes  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.verify.bvp import solve_scene  # noqa: E402

#: The bench's coat bud (examples/bud) with the lab's solve_bvp coat edge, 125.66 nm^2 (a 20th of
#: the default area/20): about 0.33 nm of arclength at the edge, far below a segment at 100-800 nodes.
SHARP_BUD = {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
             "curvature": {"value": 0.013, "area": 50265.0, "edge_width": 125.66}}


def _flat(length, m=20001):
    s = np.linspace(0.0, length, m)
    return s, s, np.pi * s**2  # s, r, a of a flat disc


def test_edge_density_is_the_steps_own_variation_along_the_arclength():
    """On a flat disc (a = pi s^2) the coat edge's density is |dC/ds| / C0 of the coat field itself,
    taken by central differences of CoatStep.at(pi s^2)."""
    area, width = 50265.0, 2513.0
    scene = scene_from_dict({"membrane": {"kappa_kBT": 90.0, "area": 4.0e6}, "curvature": {"value": 0.01, "area": area,
                                                                       "edge_width": width}})
    (x, d), = grid.material_edges(scene, *_flat(1128.0))
    assert grid._cumulative(x, d)[-1] == pytest.approx(1.0)
    step = CoatStep(1.0, area, width)
    h = 1e-4
    expected = -(step.at(np.pi * (x + h) ** 2) - step.at(np.pi * (x - h) ** 2)) / (2.0 * h)
    np.testing.assert_allclose(d, expected, rtol=1e-5, atol=1e-9 * d.max())
    assert x[np.argmax(d)] == pytest.approx(np.sqrt(area / np.pi), rel=1e-3)


def test_a_pressure_region_edge_is_found_and_a_whole_patch_has_none():
    base = {"membrane": {"kappa_kBT": 90.0, "area": 4.0e6}, "pressure": {"value": 1e-6}}
    assert grid.material_edges(scene_from_dict(base), *_flat(1128.0)) == []
    region = scene_from_dict({**base, "pressure": {"value": 1e-6, "area": 1.0e6, "edge_width": 1e4}})
    (x, d), = grid.material_edges(region, *_flat(1128.0))
    assert x[np.argmax(d)] == pytest.approx(np.sqrt(1.0e6 / np.pi), rel=1e-3)


@pytest.mark.parametrize("width", [2513.0, 125.66])
def test_the_coat_edge_segment_shrinks_as_one_over_n(width):
    """The issue: the curvature monitor alone gave the coat edge a segment shrinking as n^-0.63.
    With the edge's share, every doubling of n at least halves it (to rounding of the grading),
    neighbouring segments still grade by at most about 1.3, and the edge holds its share."""
    scene = scene_from_dict({"membrane": {"kappa_kBT": 90.0, "area": 4.0e7}, "curvature": {"value": 0.013, "area": 50265.0,
                                                                        "edge_width": width}})
    s = np.linspace(0.0, 3568.0, 4001)
    c1 = -0.013 * np.exp(-((s / 150.0) ** 8))  # a cap of curvature C0 over the coat, flat beyond
    r = np.concatenate([[0.0], np.cumsum(np.diff(s))])  # the edge is placed by a; r = s suffices here
    edges = grid.material_edges(scene, s, r, np.pi * r**2)
    s_edge = np.sqrt(50265.0 / np.pi)
    cells = []
    for n in (100, 200, 400, 800):
        dt = grid.adapted(s, c1, n, edges=edges)
        nodes = np.concatenate([[0.0], np.cumsum(dt)]) * s[-1]
        i = np.searchsorted(nodes, s_edge) - 1
        cells.append(nodes[i + 1] - nodes[i])
        ratio = dt[1:] / dt[:-1]
        assert np.max(ratio) <= 1.3 * 1.05 and np.min(ratio) >= 1.0 / (1.3 * 1.05)
        # the share: over the edge's extent (its width, or the segment the monitor alone gives
        # there, if wider) the edge adds EDGE_SHARE of the nodes to (1 - EDGE_SHARE) of the monitor's
        plain = np.concatenate([[0.0], np.cumsum(grid.adapted(s, c1, n))]) * s[-1]
        j = np.searchsorted(plain, s_edge) - 1
        reach = 3.0 * max(width / (2.0 * np.pi * s_edge), plain[j + 1] - plain[j])
        held, held_plain = (np.sum(np.abs(v - s_edge) < reach) for v in (nodes, plain))
        assert held >= (1.0 - grid.EDGE_SHARE) * held_plain + 0.9 * grid.EDGE_SHARE * np.tanh(3.0) * n - 1
    assert np.all(np.array(cells[:-1]) / np.array(cells[1:]) >= 1.8), cells


def _errors(scene, nodes, gtol=1e-9, tol=1e-6):
    """Relative errors of energy and pole height against solve_bvp (started from the finest solve)."""
    eqs = [solve(with_changes(scene, {"mesh.nodes": n, "solver.gtol": gtol})) for n in nodes]
    assert all(eq.converged for eq in eqs)
    ref = solve_scene(with_changes(scene, {"mesh.nodes": nodes[-1]}), tol=tol, eq=eqs[-1])
    assert ref.converged
    return {"energy": np.array([eq.energy["total"] / ref.energy["total"] - 1.0 for eq in eqs]),
            "pole height": np.array([eq.pole_height / ref.pole_height - 1.0 for eq in eqs])}


def _assert_clean_second_order(errors):
    for q, e in errors.items():
        e = np.abs(e)
        orders = np.log2(e[:-1] / e[1:])
        assert np.all(orders >= 1.7) and np.all(orders <= 2.4), (q, e, orders)


def test_sharp_coat_edge_bud_converges_at_second_order_against_the_bvp():
    """100, 200, 400 nodes (measured: energy -4.19e-3, -1.12e-3, -2.83e-4, orders 1.90, 1.98; pole
    -3.16e-3, -8.71e-4, -2.23e-4, orders 1.86, 1.97; benchmarks/coat_convergence.py)."""
    _assert_clean_second_order(_errors(scene_from_dict(SHARP_BUD), (100, 200, 400)))


@pytest.mark.slow
@pytest.mark.parametrize("bud", [SHARP_BUD, {"membrane": SHARP_BUD["membrane"],
                                            "curvature": {"value": 0.013, "area": 50265.0}}],
                         ids=["sharp edge", "examples/bud"])
def test_coat_bud_converges_at_second_order_to_800_nodes(bud):
    """200, 400, 800 nodes.  Before the edge share the sharp bud's pole height fell at orders 1.93
    and 1.38 here; measured now 1.97, 2.05 (sharp) and 1.98, 1.98 (examples/bud; energies 1.98 to
    2.00), docs/accuracy.md "Coat buds"."""
    _assert_clean_second_order(_errors(scene_from_dict(bud), (200, 400, 800)))
