"""The revolved trimesh mesh against the profile it was made from.

The mesh replaces each circle of revolution by an inscribed n_theta-gon, so
its area lies between the polygon factors lo = sin(2x)/(2x) (flat segments)
and hi = sin(x)/x (vertical segments), x = pi / n_theta, times the
profile's area, and its volume is exactly lo times the profile's volume,
for any polyline (overhangs included).  Both relative differences fall as
n_theta^-2.
"""

import functools

import numpy as np
import pytest

from energymin.solvers.equilibrium import solve
from energymin.output.mesh import polygon_factors, revolved_area_volume
from energymin.physics.profile import angles_from_points, build_profile
from energymin.scene import scene_from_dict

N_THETA = (32, 64, 128)
KAPPA = 370.26


@functools.lru_cache(maxsize=None)
def equilibrium(kind):
    d = {"membrane": {"kappa": KAPPA, "tension": 0.01}, "mesh": {"nodes": 100}}
    if kind == "tether":
        d["pole"] = {"height": 2000.0}
    else:
        d["force"] = {"value": 0.05}
    eq = solve(scene_from_dict(d))
    return eq.profile


def hemisphere(radius=100.0, n=80):
    t = np.linspace(0.0, np.pi / 2, n + 1)
    r, z = radius * np.sin(t), radius * np.cos(t)
    psi, lengths = angles_from_points(r, z)
    return build_profile(psi, lengths, psi_end=-np.pi / 2)


def bud(a=60.0, theta_neck=np.deg2rad(140.0), r_edge=300.0, n_arc=120, n_rim=30):
    """A sphere of radius a cut at polar angle theta_neck > 90 deg (the tangent
    passes the vertical: an overhang, r decreasing toward the neck), then a flat
    rim out to r_edge."""
    zc = -a * np.cos(theta_neck)
    t = np.linspace(0.0, theta_neck, n_arc + 1)
    r_arc, z_arc = a * np.sin(t), zc + a * np.cos(t)
    z_arc[-1] = 0.0
    r_rim = np.linspace(r_arc[-1], r_edge, n_rim + 1)[1:]
    r = np.concatenate([r_arc, r_rim])
    z = np.concatenate([z_arc, np.zeros(n_rim)])
    psi, lengths = angles_from_points(r, z)
    return build_profile(psi, lengths)


SHAPES = {
    "tether": lambda: equilibrium("tether"),
    "small-force": lambda: equilibrium("small-force"),
    "hemisphere": hemisphere,
    "bud": bud,
}


@pytest.mark.parametrize("name", list(SHAPES))
def test_mesh_area_and_volume_within_polygon_factors(name):
    p = SHAPES[name]()
    r, z = np.asarray(p.r), np.asarray(p.z)
    if name == "bud":
        assert np.any(np.cos(p.psi) < 0)  # really overhangs
    assert abs(p.volume) > 0
    da, dv = [], []
    for n in N_THETA:
        f = polygon_factors(n)
        lo, hi = f.area_bounds
        m = revolved_area_volume(r, z, n)
        ratio = m.area / p.area
        assert lo * (1 - 1e-12) <= ratio <= hi * (1 + 1e-12), (n, ratio, lo, hi)
        assert m.volume == pytest.approx(f.volume * p.volume, rel=1e-9), (n, m.volume, p.volume)
        da.append(1.0 - ratio)
        dv.append(1.0 - m.volume / p.volume)
    for d in (da, dv):
        assert all(x > 0 for x in d)
        rates = np.log(np.asarray(d[:-1]) / np.asarray(d[1:])) / np.log(2.0)
        assert np.all(np.abs(rates - 2.0) < 0.05), (name, d, rates)


def test_equilibria_are_what_they_claim():
    """The two solved shapes used above are a tether and a small bump."""
    t = equilibrium("tether")
    s = equilibrium("small-force")
    assert t.z[0] == pytest.approx(2000.0, rel=1e-5)
    assert np.min(t.psi) < -1.5  # a vertical tube
    assert 0 < s.z[0] < 5.0 and np.max(np.abs(s.psi)) < 0.05
