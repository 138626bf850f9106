"""The profile's self-intersection and self-contact tests (physics/profile.py), against
closed-form geometry and against the all-pairs O(n^2) tests they replace."""

import numpy
import pytest

from energymin.physics.profile import self_contact, self_intersections


def _orient(p0, p1, q):
    return (p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1]) - (p1[..., 1] - p0[..., 1]) * (q[..., 0] - p0[..., 0])


def all_pairs_intersections(r, z):
    """Every pair of segments tested (the definition, O(n^2))."""
    p = numpy.stack([r, z], axis=1)
    a, b = p[:-1, None], p[1:, None]
    c, d = p[None, :-1], p[None, 1:]
    cross = (_orient(a, b, c) * _orient(a, b, d) <= 0) & (_orient(c, d, a) * _orient(c, d, b) <= 0)
    boxes = numpy.all((numpy.minimum(a, b) <= numpy.maximum(c, d)) & (numpy.minimum(c, d) <= numpy.maximum(a, b)),
                      axis=-1)
    n = len(r) - 1
    return numpy.argwhere(cross & boxes & (numpy.arange(n)[None] >= numpy.arange(n)[:, None] + 2))


def all_pairs_contact(r, z, gap):
    """Every node against every segment (the definition, O(n^2))."""
    p = numpy.stack([r, z], axis=1)
    s = numpy.concatenate([[0.0], numpy.cumsum(numpy.hypot(numpy.diff(r), numpy.diff(z)))])
    a, ab = p[:-1], p[1:] - p[:-1]
    L2 = numpy.maximum(numpy.sum(ab * ab, axis=1), 1e-300)
    t = numpy.clip(numpy.sum((p[:, None] - a[None]) * ab[None], axis=2) / L2[None], 0.0, 1.0)
    dist = numpy.linalg.norm(p[:, None] - (a[None] + t[..., None] * ab[None]), axis=2)
    near = numpy.abs(s[:, None] - (s[:-1][None] + t * numpy.sqrt(L2)[None])) <= 2 * numpy.pi * gap
    return bool(numpy.min(numpy.where(near, numpy.inf, dist)) < gap)


def u_neck(w, arm_segments, bottom_segments):
    """A U of width w: down a wall at r = 0 from z = 100, a half circle of radius w/2
    at the bottom, up a wall at r = w; (r, z) of its nodes."""
    up = numpy.linspace(0, 100, arm_segments + 1)
    theta = numpy.linspace(numpy.pi, 2 * numpy.pi, bottom_segments + 1)
    r = numpy.concatenate([numpy.zeros(arm_segments + 1), w / 2 + w / 2 * numpy.cos(theta[1:]),
                           numpy.full(arm_segments, w)])
    z = numpy.concatenate([up[::-1], w / 2 * numpy.sin(theta[1:]), up[1:]])
    return r, z


def test_a_lemniscate_crosses_only_at_its_node():
    """Bernoulli's lemniscate x = cos t / (1 + sin^2 t), y = sin t cos t / (1 + sin^2 t)
    passes the origin at t = pi/2 and 3 pi/2 and nowhere else meets itself."""
    t = numpy.linspace(0.0, 2 * numpy.pi - 0.3, 801)
    r, z = numpy.cos(t) / (1 + numpy.sin(t) ** 2), numpy.sin(t) * numpy.cos(t) / (1 + numpy.sin(t) ** 2)
    pairs = self_intersections(r, z)
    assert len(pairs) >= 1
    for i, j in pairs:  # both segments of every crossing touch the origin's neighbourhood
        for k in (i, j):
            mid = 0.5 * numpy.array([r[k] + r[k + 1], z[k] + z[k + 1]])
            assert numpy.hypot(*mid) < 0.01
    assert numpy.array_equal(pairs, all_pairs_intersections(r, z))


def test_an_embedded_bud_has_none_at_5000_nodes():
    """A bud (a 60 nm sphere's cap from the pole to a neck, a cone to the plane, a flat
    patch to 3000 nm) is embedded: no crossing, no contact at 1 nm."""
    t = numpy.linspace(0, 0.9 * numpy.pi, 2500)
    h = 10 + 60 * (1 - numpy.cos(0.9 * numpy.pi))
    r_cap, z_cap = 60 * numpy.sin(t), h - 60 * (1 - numpy.cos(t))
    r = numpy.concatenate([r_cap, numpy.linspace(30, 3000, 2500)])
    z = numpy.concatenate([z_cap, numpy.zeros(2500)])
    assert len(self_intersections(r, z)) == 0
    assert not self_contact(r, z, 1.0)
    z_crossed = z.copy()
    z_crossed[2500:2520] = 80.0  # lift part of the flat patch through the cap
    assert len(self_intersections(r, z_crossed)) > 0


def test_a_closing_neck_touches_within_its_gap_only():
    """Two parts of a neck a distance w apart touch for gap > w, not for gap < w."""
    w = 2.0
    r, z = u_neck(w, 200, 40)
    assert self_contact(r, z, 1.1 * w)
    assert not self_contact(r, z, 0.9 * w)
    assert all_pairs_contact(r, z, 1.1 * w) and not all_pairs_contact(r, z, 0.9 * w)


@pytest.mark.parametrize("seed", range(6))
def test_random_polylines_agree_with_all_pairs(seed):
    """Random walks with lengths over four decades, and lattice walks (collinear and
    touching segments): the same pairs and the same contact verdict as all pairs."""
    rng = numpy.random.default_rng(seed)
    for trial in range(150):
        n = int(rng.integers(3, 80))
        if trial % 2:
            r, z = rng.integers(-3, 4, size=(2, n)).astype(float)
        else:
            r, z = (rng.normal(size=(2, n)) * rng.lognormal(0, 2, size=n)).cumsum(axis=1)
        assert numpy.array_equal(self_intersections(r, z), all_pairs_intersections(r, z)), (seed, trial)
        gap = float(abs(rng.normal()) + 0.01)
        assert self_contact(r, z, gap) == all_pairs_contact(r, z, gap), (seed, trial, gap)


def test_finely_sampled_curves_agree_with_all_pairs():
    """Smooth random curves sampled with segments 10 to 100 times shorter than the gap
    (where each segment has many neighbours within the gap along the curve itself, and
    the test groups segments into chunks): the same verdict as all pairs, on curves that
    come near themselves and on curves that do not."""
    rng = numpy.random.default_rng(100)
    verdicts = []
    for trial in range(30):
        t = numpy.linspace(0.0, 1.0, int(rng.integers(400, 900)))
        k = numpy.arange(1, 6)
        cr, cz = rng.normal(size=(2, 5)) / k
        r = 40 * t + 10 * numpy.sin(2 * numpy.pi * numpy.outer(t, k)) @ cr
        z = 10 * numpy.cos(2 * numpy.pi * numpy.outer(t, k)) @ cz
        step = numpy.median(numpy.hypot(numpy.diff(r), numpy.diff(z)))
        gap = float(step * rng.uniform(10, 60))
        got = self_contact(r, z, gap)
        assert got == all_pairs_contact(r, z, gap), (trial, gap)
        verdicts.append(got)
    assert 5 <= sum(verdicts) <= 25, verdicts  # both kinds were met


def test_a_closing_neck_at_fine_resolution():
    """The U-shaped neck of width w with segments of w/100: contact for gap > w only."""
    w = 2.0
    r, z = u_neck(w, 5000, 160)
    assert self_contact(r, z, 1.05 * w)
    assert not self_contact(r, z, 0.95 * w)


@pytest.mark.parametrize("gap", [0.0, -1.0, float("nan")])
def test_a_gap_that_is_not_positive_is_refused(gap):
    with pytest.raises(ValueError, match="gap must be > 0"):
        self_contact(numpy.array([0.0, 1.0, 2.0]), numpy.array([1.0, 0.5, 0.0]), gap)
