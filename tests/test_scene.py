"""Tests for energymin.scene: parsing, validation, round trip, describe."""

import dataclasses
import json
import math
import re
from pathlib import Path

import pytest

from energymin.scene import (
    TABLES,
    Curvature,
    Linkers,
    Membrane,
    Mesh,
    Scene,
    SceneError,
    Solver,
    describe,
    load_scene,
    scene_from_dict,
    scene_to_dict,
    validate_scene,
    with_changes,
)
from energymin.units import KBT

MEMBRANE = "[membrane]\nkappa = 370.26\n"

# (id, TOML text, expected err.key)
BAD_SCENES = [
    ("unknown-table", MEMBRANE + "[springs]\nk = 1.0\n", "springs"),
    ("unknown-top-key", 'colour = "red"\n' + MEMBRANE, "colour"),
    ("unknown-key", "[membrane]\nkappa = 370.26\nkapa = 1.0\n", "membrane.kapa"),
    ("kappa-negative", "[membrane]\nkappa = -1.0\n", "membrane.kappa"),
    ("kappa-zero", "[membrane]\nkappa = 0\n", "membrane.kappa"),
    ("kappa-and-kappa_kBT", "[membrane]\nkappa = 370.26\nkappa_kBT = 90\n", "membrane.kappa"),
    ("neither-kappa", "[membrane]\ntension = 0.01\n", "membrane.kappa"),
    ("kappa_kBT-negative", "[membrane]\nkappa_kBT = -90\n", "membrane.kappa_kBT"),
    ("tension-zero", MEMBRANE + "tension = 0.0\n", "membrane.tension"),
    ("area-negative", MEMBRANE + "area = -4e7\n", "membrane.area"),
    ("kappa-nan", "[membrane]\nkappa = nan\n", "membrane.kappa"),
    ("tension-inf", MEMBRANE + "tension = inf\n", "membrane.tension"),
    ("kappa-bool", "[membrane]\nkappa = true\n", "membrane.kappa"),
    ("kappa-string", '[membrane]\nkappa = "90"\n', "membrane.kappa"),
    ("kappa-array", "[membrane]\nkappa = [90]\n", "membrane.kappa"),
    ("nodes-too-few", MEMBRANE + "[mesh]\nnodes = 10\n", "mesh.nodes"),
    ("nodes-too-many", MEMBRANE + "[mesh]\nnodes = 5001\n", "mesh.nodes"),
    ("nodes-float", MEMBRANE + "[mesh]\nnodes = 200.5\n", "mesh.nodes"),
    ("nodes-integral-float", MEMBRANE + "[mesh]\nnodes = 200.0\n", "mesh.nodes"),
    ("nodes-bool", MEMBRANE + "[mesh]\nnodes = true\n", "mesh.nodes"),
    ("distribution-unknown", MEMBRANE + '[mesh]\ndistribution = "random"\n', "mesh.distribution"),
    ("distribution-not-string", MEMBRANE + "[mesh]\ndistribution = 1\n", "mesh.distribution"),
    ("force-and-pole", MEMBRANE + "[force]\nvalue = 18.0\n[pole]\nheight = 3000.0\n", "pole"),
    ("force-missing-value", MEMBRANE + "[force]\n", "force.value"),
    ("force-nan", MEMBRANE + "[force]\nvalue = nan\n", "force.value"),
    ("pole-zero", MEMBRANE + "[pole]\nheight = 0.0\n", "pole.height"),
    ("pressure-nan", MEMBRANE + "[pressure]\nvalue = nan\n", "pressure.value"),
    ("pressure-string", MEMBRANE + '[pressure]\nvalue = "5e-5"\n', "pressure.value"),
    (
        "coat-larger-than-patch",
        MEMBRANE + "area = 4e4\n[curvature]\nvalue = 0.016\narea = 50265\n",
        "curvature.area",
    ),
    ("coat-area-zero", MEMBRANE + "[curvature]\nvalue = 0.016\narea = 0\n", "curvature.area"),
    ("curvature-too-large", MEMBRANE + "[curvature]\nvalue = 2.0\narea = 50265\n", "curvature.value"),
    (
        "edge-width-zero",
        MEMBRANE + "[curvature]\nvalue = 0.016\narea = 50265\nedge_width = 0\n",
        "curvature.edge_width",
    ),
    (
        "edge-width-negative",
        MEMBRANE + "[curvature]\nvalue = 0.016\narea = 50265\nedge_width = -10\n",
        "curvature.edge_width",
    ),
    (
        "edge-width-wider-than-coat",
        MEMBRANE + "[curvature]\nvalue = 0.016\narea = 50265\nedge_width = 60000\n",
        "curvature.edge_width",
    ),
    ("linkers-stiffness-missing", MEMBRANE + "[linkers]\ndensity = 4e-4\n", "linkers.stiffness"),
    ("linkers-density-zero", MEMBRANE + "[linkers]\nstiffness = 0.1\ndensity = 0\n", "linkers.density"),
    ("linkers-bond-negative", MEMBRANE + "[linkers]\nstiffness = 0.1\nbond_length = -0.5\n", "linkers.bond_length"),
    ("linkers-phi-too-large", MEMBRANE + "[linkers]\nstiffness = 0.1\nphi = 1.5\n", "linkers.phi"),
    ("linkers-zeta-inf", MEMBRANE + "[linkers]\nstiffness = 0.1\nzeta = inf\n", "linkers.zeta"),
    ("solver-gtol-zero", MEMBRANE + "[solver]\ngtol = 0.0\n", "solver.gtol"),
    ("solver-gtol-large", MEMBRANE + "[solver]\ngtol = 0.1\n", "solver.gtol"),
    ("solver-maxiter-zero", MEMBRANE + "[solver]\nmaxiter = 0\n", "solver.maxiter"),
    ("solver-history-small", MEMBRANE + "[solver]\nhistory = 2\n", "solver.history"),
    ("membrane-not-table", "membrane = 370.26\n", "membrane"),
    ("mesh-not-table", MEMBRANE.replace("[membrane]\n", "mesh = 200\n[membrane]\n"), "mesh"),
    ("missing-membrane", "[mesh]\nnodes = 200\n", "membrane"),
    ("name-not-string", "name = 5\n" + MEMBRANE, "name"),
    ("toml-syntax-error", "[membrane\nkappa = 370.26\n", None),
    ("toml-duplicate-key", "[membrane]\nkappa = 370.26\nkappa = 1.0\n", None),
]


@pytest.mark.parametrize("text,key", [c[1:] for c in BAD_SCENES], ids=[c[0] for c in BAD_SCENES])
def test_malformed_scene_rejected(tmp_path, text, key):
    path = tmp_path / "bad_scene.toml"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    err = info.value
    msg = str(err)
    assert "bad_scene.toml" in msg
    assert err.source == str(path)
    assert err.key == key
    if key is not None:
        assert key in msg
    assert err.allowed and err.allowed in msg
    assert isinstance(err, ValueError)


def test_bad_scene_table_is_large_enough():
    assert len(BAD_SCENES) >= 24


def test_message_format(tmp_path):
    path = tmp_path / "tether.toml"
    path.write_text("[membrane]\nkappa = -1.0\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value).endswith("tether.toml: membrane.kappa = -1.0: must be a number > 0 (pN nm)")
    assert info.value.allowed == "a number > 0 (pN nm)"


def test_coat_larger_than_patch_names_both(tmp_path):
    path = tmp_path / "coat.toml"
    path.write_text(MEMBRANE + "area = 4e4\n[curvature]\nvalue = 0.016\narea = 50265\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    msg = str(info.value)
    assert "curvature.area" in msg and "membrane.area" in msg and "40000.0" in msg


def test_file_not_found(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert "nowhere.toml" in str(info.value)
    assert info.value.key is None


def test_dict_errors_name_dict_source():
    with pytest.raises(SceneError) as info:
        scene_from_dict({"membrane": {"kappa": 1.0}, "mesh": {"nodes": 10}})
    assert info.value.source == "<dict>"
    assert str(info.value).startswith("<dict>: mesh.nodes = 10")


def test_first_error_is_deterministic():
    d = {"membrane": {"kappa": -1.0, "tension": -1.0}, "mesh": {"nodes": 1}}
    keys = set()
    for _ in range(3):
        with pytest.raises(SceneError) as info:
            scene_from_dict(d)
        keys.add(info.value.key)
    assert keys == {"membrane.kappa"}


# --------------------------------------------------------------------------
# valid scenes

TETHER = """\
name = "tether"
[membrane]
kappa_kBT = 90
tension = 0.01
[force]
value = 18.0
"""

FULL = """\
name = "full"
[membrane]
kappa = 370.26
tension = 0.001
area = 4.0e7
[mesh]
nodes = 400
distribution = "uniform"
[pressure]
value = 5e-5
[pole]
height = 3000.0
[curvature]
value = 0.016
area = 50265
edge_width = 2000
[linkers]
stiffness = 0.1
density = 5e-4
bond_length = 1.0
k_on = 0.05
zeta = 0.1
phi = 0.5
[solver]
gtol = 1e-7
maxiter = 5000
history = 30
"""


def test_kappa_kBT_converted(tmp_path):
    path = tmp_path / "tether.toml"
    path.write_text(TETHER)
    s = load_scene(path)
    assert s.membrane.kappa == pytest.approx(372.6)
    assert s.membrane.kappa == pytest.approx(90 * KBT)
    assert s.name == "tether"
    assert s.source == str(path)


def test_defaults_filled():
    s = scene_from_dict({"membrane": {"kappa": 370}})
    assert s.name == "scene"
    assert s.membrane == Membrane(kappa=370.0, tension=0.001, area=4.0e7)
    assert isinstance(s.membrane.kappa, float)
    assert s.mesh == Mesh(nodes=200, distribution="adaptive")
    assert s.solver == Solver(gtol=1e-6, maxiter=20000, history=20)
    assert s.force is s.pole is s.pressure is s.curvature is s.linkers is None

    s = scene_from_dict(
        {"membrane": {"kappa": 370}, "curvature": {"value": 0.016, "area": 50265}, "linkers": {"stiffness": 0.1}}
    )
    assert s.curvature == Curvature(value=0.016, area=50265.0, edge_width=50265.0 / 20)
    assert s.linkers == Linkers(stiffness=0.1, density=4.0e-4, bond_length=0.5, k_on=0.1, zeta=0.01, phi=None)


def test_name_defaults_to_file_stem(tmp_path):
    path = tmp_path / "my_bud.toml"
    path.write_text(MEMBRANE)
    assert load_scene(path).name == "my_bud"


def test_full_scene_without_force(tmp_path):
    path = tmp_path / "full.toml"
    path.write_text(FULL)
    s = load_scene(path)
    assert s.pole.height == 3000.0
    assert s.linkers.phi == 0.5
    assert s.mesh.nodes == 400 and isinstance(s.mesh.nodes, int)
    assert s.curvature.edge_width == 2000.0


def test_negative_force_and_pressure_allowed():
    s = scene_from_dict({"membrane": {"kappa": 370}, "force": {"value": -5}, "pressure": {"value": -1e-5}})
    assert s.force.value == -5.0 and s.pressure.value == -1e-5


@pytest.mark.parametrize("text", [TETHER, FULL, MEMBRANE])
def test_round_trip(tmp_path, text):
    path = tmp_path / "rt.toml"
    path.write_text(text)
    s = load_scene(path)
    d = scene_to_dict(s)
    assert scene_from_dict(d) == s
    assert "source" not in d
    assert "kappa_kBT" not in d["membrane"]
    json.dumps(d)  # serialisable for summary.json
    for tname in TABLES:
        assert (tname in d) == (getattr(s, tname) is not None)


def test_to_dict_omits_steady_state_phi():
    s = scene_from_dict({"membrane": {"kappa": 370}, "linkers": {"stiffness": 0.1}})
    d = scene_to_dict(s)
    assert "phi" not in d["linkers"]
    assert d["linkers"]["density"] == 4.0e-4


def test_describe_tether(tmp_path):
    path = tmp_path / "tether.toml"
    path.write_text(TETHER)
    text = describe(load_scene(path))
    low = text.lower()
    for word in ("bending", "tension reservoir", "point force", "18 pn", "90 kbt", "372.6"):
        assert word in low, word
    for word in ("linker", "pressure", "pole-height", "spontaneous curvature"):
        assert word not in low, word
    # derived scales: tether radius sqrt(kappa/4 lambda), force 2 pi sqrt(kappa lambda)
    kappa = 90 * KBT
    assert f"{math.sqrt(kappa / 0.04):.4g} nm" in text
    assert f"{2 * math.pi * math.sqrt(kappa * 0.01):.4g} pN" in text
    assert f"{math.sqrt(4e7 / math.pi):.4g} nm" in text
    assert f"{math.sqrt(kappa / 0.02):.4g} nm" in text
    assert "200 nodes" in text and "gtol" in text


def test_describe_full(tmp_path):
    path = tmp_path / "full.toml"
    path.write_text(FULL)
    s = load_scene(path)
    low = describe(s).lower()
    for word in ("bending", "tension reservoir", "pressure", "pole-height", "spontaneous curvature",
                 "linkers", "fixed uniform phi = 0.5", "uniform distribution", "400 nodes"):
        assert word in low, word
    assert "point force" not in low
    k = 5e-4 * 0.1 * 0.5
    assert f"{k:.4g}" in low


def test_describe_linkers_steady_state():
    s = scene_from_dict({"membrane": {"kappa": 370}, "linkers": {"stiffness": 0.1}})
    assert "steady state" in describe(s)


def test_with_changes_validates():
    s = scene_from_dict({"name": "t", "membrane": {"kappa_kBT": 90}, "force": {"value": 18.0}})
    s2 = with_changes(s, {"mesh.nodes": 400, "force.value": 5.0})
    assert s2.mesh.nodes == 400 and s2.force.value == 5.0
    assert s.mesh.nodes == 200  # original untouched
    with pytest.raises(SceneError) as info:
        with_changes(s, {"mesh.nodes": 5})
    assert info.value.key == "mesh.nodes"
    with pytest.raises(SceneError) as info:
        with_changes(s, {"pole.height": 3000.0})
    assert info.value.key == "pole"
    with pytest.raises(SceneError) as info:
        with_changes(s, {"mesh.knots": 5})
    assert info.value.key == "mesh.knots"


def test_with_changes_tables_and_aliases():
    s = scene_from_dict({"membrane": {"kappa": 370}, "force": {"value": 18.0}})
    s2 = with_changes(s, {"force": None, "pole.height": 3000.0})
    assert s2.force is None and s2.pole.height == 3000.0
    s3 = with_changes(s, {"membrane.kappa_kBT": 100})
    assert s3.membrane.kappa == pytest.approx(414.0)
    s4 = with_changes(s, mesh__nodes=300, name="renamed")
    assert s4.mesh.nodes == 300 and s4.name == "renamed"
    s5 = with_changes(s, {"pressure": {"value": 1e-5}})
    assert s5.pressure.value == 1e-5


def test_with_changes_derived_default_follows():
    s = scene_from_dict({"membrane": {"kappa": 370}, "curvature": {"value": 0.016, "area": 50265}})
    s2 = with_changes(s, {"curvature.area": 30000})
    assert s2.curvature.edge_width == pytest.approx(1500.0)
    s3 = scene_from_dict({"membrane": {"kappa": 370}, "curvature": {"value": 0.016, "area": 50265, "edge_width": 999}})
    assert with_changes(s3, {"curvature.area": 30000}).curvature.edge_width == 999.0


def test_with_changes_keeps_source(tmp_path):
    path = tmp_path / "tether.toml"
    path.write_text(TETHER)
    s = load_scene(path)
    assert with_changes(s, {"mesh.nodes": 300}).source == str(path)
    with pytest.raises(SceneError) as info:
        with_changes(s, {"mesh.nodes": 5})
    assert "tether.toml" in str(info.value)


def test_validate_scene_catches_hand_built():
    bad = Scene(name="x", membrane=Membrane(kappa=-1.0))
    with pytest.raises(SceneError):
        validate_scene(bad)
    good = Scene(name="x", membrane=Membrane(kappa=370.0))
    assert validate_scene(good) == good


def test_dataclasses_frozen():
    s = scene_from_dict({"membrane": {"kappa": 370}})
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.membrane.kappa = 1.0
    assert hash(s)  # usable as a dict key in sweeps


def test_docs_cover_schema():
    doc = (Path(__file__).resolve().parents[1] / "docs" / "scenes.md").read_text()
    for tname, tspec in TABLES.items():
        assert f"[{tname}]" in doc, tname
        for spec in tspec.keys:
            assert re.search(rf"`{spec.name}`", doc), f"{tname}.{spec.name}"
