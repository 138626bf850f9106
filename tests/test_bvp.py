"""The shape equations solved by solve_bvp (energymin.verify.bvp) against energymin
and against closed forms.

Energymin runs at test resolution (100 nodes); the BVP at tol 1e-6.  The
agreement asked of every scene: pole height within 0.5%, the largest normal
distance between the two profiles within 1% of z_max, energy within 0.5%.
"""

import json
from pathlib import Path

import numpy
import pytest

from energymin.physics import closed_forms
from energymin.verify.bvp import BvpError, check_static, solve_scene
from energymin.app.cli import main
from energymin.verify.distance import max_normal_distance
from energymin.solvers.equilibrium import solve
from energymin.scene import load_scene, scene_from_dict, with_changes

NODES = 100
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
KAPPA = 370.26
F0 = closed_forms.tether_force(KAPPA, 0.01)


def _bud(c):
    return {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
            "curvature": {"value": c, "area": 50265.0}}


SCENES = {
    # A tether held at 1 um on a 1e7 nm^2 patch; pole_force compared too.
    "tether_pole": {"membrane": {"kappa": KAPPA, "tension": 0.01, "area": 1.0e7}, "pole": {"height": 1000.0}},
    # Force control below f0 (above it a tether has no equilibrium): a finite funnel.
    "tether_force": {"membrane": {"kappa": KAPPA, "tension": 0.01, "area": 1.0e7}, "force": {"value": 0.8 * F0}},
    # Pressure alone, below the 2 lambda0 / R_patch at which a cap would balloon.
    "pressure": {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6}, "pressure": {"value": 1.0e-6}},
    # The bleb of examples/bleb: pressure against linkers at their steady state
    # (the frame edge condition, as in the example: the seed's does not hold it).
    "bleb_linkers": {"membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6, "edge": "frame"},
                     "pressure": {"value": 5.0e-5},
                     "linkers": {"stiffness": 0.1, "density": 1.0e-6, "bond_length": 0.5, "zeta": 0.01}},
    "bud_0.005": _bud(0.005),
    "bud_0.01": _bud(0.01),
    # (At C = 0.016 the bud closes to a 1.4 nm neck: energymin converges on it,
    # but at 100 nodes its pole height is 0.88% from the BVP's, outside the
    # 0.5% bound; docs/cross-validation.md.)
    "bud_0.015": _bud(0.015),
}


def _scene(name):
    d = dict(SCENES[name], name=name, mesh={"nodes": NODES})
    return scene_from_dict(d)


@pytest.fixture(scope="module", params=sorted(SCENES))
def pair(request):
    scene = _scene(request.param)
    eq = solve(scene)
    assert eq.converged, eq.message
    return request.param, eq, solve_scene(scene, eq=eq, tol=1e-6)


def test_bvp_agrees_with_energymin(pair):
    name, eq, res = pair
    assert res.converged, res.message
    assert res.residual <= 1e-6
    assert res.hamiltonian < 1e-5  # the first integral of the free-length problem
    assert abs(res.pole_height / eq.pole_height - 1) < 5e-3
    dist = max_normal_distance(res.r, res.z, eq.profile.r, eq.profile.z)
    assert dist < 1e-2 * max(eq.z_max, res.z_max)
    assert abs(res.energy["total"] / eq.energy["total"] - 1) < 5e-3
    assert set(res.energy) - {"_area", "_volume"} == set(eq.energy)
    assert abs(res.energy["_area"] / eq.scene.membrane.area - 1) < 1e-8
    if eq.pole_force is not None:
        assert abs(res.pole_force / eq.pole_force - 1) < 5e-3
    assert res.overhang == eq.overhang
    if name.startswith("bud"):
        # A bud toward +z: H > 0 and psi < 0 at the pole, C = C0 on the coat.
        assert res.H[1] > 0 and res.psi[1] < 0 and res.pole_height > 0
        assert res.C[0] == pytest.approx(eq.C[0], rel=1e-6)
        # No net force on a bud: the edge is flat and lambda(S) = lambda0.
        assert res.edge_tension == pytest.approx(eq.scene.membrane.tension, rel=1e-5)


def _long_tether(nodes=60):
    return with_changes(load_scene(EXAMPLES / "tether" / "tether.toml"), {"mesh.nodes": nodes})


def test_tether_closed_forms():
    """f = 2 pi sqrt(kappa lambda) and R = sqrt(kappa/(4 lambda)) with the tube's own
    tension lambda(S); with the paper's edge condition lambda(S) = lambda0, f = f0."""
    scene = _long_tether()
    frame = with_changes(scene, {"membrane.edge": "frame"})
    eq = solve(frame)
    k, lam0 = scene.membrane.kappa, scene.membrane.tension
    res = solve_scene(frame, eq=eq)
    assert res.converged
    assert res.pole_height == pytest.approx(3000.0, rel=1e-9)
    # The fixed-area patch's natural edge condition raises the edge tension (docs/model.md).
    assert res.edge_tension > lam0 * 1.001
    assert res.pole_force == pytest.approx(closed_forms.tether_force(k, res.edge_tension), rel=1e-6)
    mid = numpy.argmin(numpy.abs(res.z - 2000.0))  # the middle of the tube
    assert res.r[mid] == pytest.approx(closed_forms.tether_radius(k, res.edge_tension), rel=1e-3)
    paper = solve_scene(scene)  # the scene's default edge condition, from energymin's own paper solution
    assert paper.converged
    assert paper.edge_tension == pytest.approx(lam0, rel=1e-9)
    assert paper.pole_force == pytest.approx(closed_forms.tether_force(k, lam0), rel=1e-6)
    assert res.pole_force > paper.pole_force


def test_small_force_linear_response():
    """A 0.05 pN point force on a clamped disc: the linear (Monge) pole height."""
    scene = scene_from_dict({"name": "small_force", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4e6},
                             "force": {"value": 0.05}, "mesh": {"nodes": 60}})
    res = solve_scene(scene)
    assert res.converged
    linear = closed_forms.point_force_height_disc(0.05, scene.membrane.kappa, 0.001, res.r[-1])
    assert res.pole_height == pytest.approx(linear, rel=1e-4)


def test_cli_writes_run_folder(tmp_path):
    toml = tmp_path / "p.toml"
    toml.write_text('name = "p"\n[membrane]\nkappa_kBT = 90.0\ntension = 0.001\narea = 4.0e6\n'
                    "[mesh]\nnodes = 60\n[pressure]\nvalue = 1.0e-6\n")
    out = tmp_path / "out"
    assert main(["bvp", str(toml), "-o", str(out), "--quiet", "--tol", "1e-6"]) == 0
    s = json.loads((out / "summary.json").read_text())
    for key in ("converged", "nodes", "iterations", "wall_time_s", "energy", "pole_height", "z_max", "pole_force",
                "area", "volume", "mesh_area", "mesh_volume", "overhang", "neck_radius", "scene", "version",
                "method", "bvp_residual", "bvp_mesh_nodes", "guess_wall_time_s"):
        assert key in s, key
    assert s["method"] == "bvp" and s["converged"] and s["bvp_residual"] <= 1e-6
    assert set(s["energy"]) == {"bending", "tension", "pressure", "total"}
    header = (out / "profile.csv").read_text().splitlines()[0]
    assert header == "s,r,z,psi,H,C,phi"
    # Too few mesh nodes: runs, does not converge, exit 1, folder still written.
    assert main(["bvp", str(toml), "-o", str(tmp_path / "o1"), "--quiet", "--max-nodes", "10"]) == 1


def test_kinetics_scene_refused(tmp_path, capsys):
    scene = load_scene(EXAMPLES / "wt_bud" / "wt_bud.toml")
    with pytest.raises(BvpError):
        check_static(scene)
    out = tmp_path / "o"
    assert main(["bvp", str(EXAMPLES / "wt_bud" / "wt_bud.toml"), "-o", str(out), "--quiet"]) == 2
    assert "static scenes only" in capsys.readouterr().err
    assert not out.exists()
