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
    KeySpec,
    Linkers,
    Membrane,
    Mesh,
    Scene,
    SceneError,
    Solver,
    TableSpec,
    describe,
    load_scene,
    scene_from_dict,
    scene_to_dict,
    validate_scene,
    with_changes,
)
from energymin.physics.units import KBT
from energymin.scene.spec import REQUIRED

MEMBRANE = "[membrane]\nkappa = 370.26\n"
TIME = "[time]\nduration = 960.0\nstep = 1.0\n"
COAT = "[curvature]\narea = 50265\n"
LINKERS = "[linkers]\nstiffness = 0.05\n"
KIN = MEMBRANE + TIME + COAT  # a scene [lipids] may be added to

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
    # kinetics tables
    ("time-without-duration", MEMBRANE + "[time]\nstep = 1.0\n", "time.duration"),
    ("time-step-and-steps", MEMBRANE + "[time]\nduration = 960\nstep = 1.0\nsteps = 960\n", "time.step"),
    ("time-neither-step", MEMBRANE + "[time]\nduration = 960\n", "time.step"),
    ("time-step-longer-than-run", MEMBRANE + "[time]\nduration = 60\nstep = 120\n", "time.step"),
    ("time-steps-zero", MEMBRANE + "[time]\nduration = 960\nsteps = 0\n", "time.steps"),
    ("time-steps-float", MEMBRANE + "[time]\nduration = 960\nsteps = 96.0\n", "time.steps"),
    ("time-duration-zero", MEMBRANE + "[time]\nduration = 0\nstep = 1.0\n", "time.duration"),
    ("time-step-negative", MEMBRANE + "[time]\nduration = 960\nstep = -1.0\n", "time.step"),
    ("time-halvings-too-many", MEMBRANE + TIME + "max_halvings = 13\n", "time.max_halvings"),
    ("time-save-every-zero", MEMBRANE + TIME + "save_every = 0\n", "time.save_every"),
    ("time-pinch-zero", MEMBRANE + TIME + "pinch_radius = 0\n", "time.pinch_radius"),
    ("time-unknown-key", MEMBRANE + TIME + "dt = 1.0\n", "time.dt"),
    ("lipids-without-time", MEMBRANE + COAT + "[lipids]\n", "time"),
    ("lipids-without-curvature", MEMBRANE + TIME + "[lipids]\n", "curvature"),
    (
        "lipids-with-curvature-value",
        MEMBRANE + TIME + "[curvature]\nvalue = 0.016\narea = 50265\n[lipids]\n",
        "curvature.value",
    ),
    ("curvature-without-value", MEMBRANE + COAT, "curvature.value"),
    ("lipids-preset-medium", KIN + '[lipids]\npreset = "medium"\n', "lipids.preset"),
    ("lipids-k_P4-zero", KIN + "[lipids]\nk_P4 = 0\n", "lipids.k_P4"),
    ("lipids-k_scr-negative", KIN + "[lipids]\nk_scr = -0.01\n", "lipids.k_scr"),
    ("lipids-gamma-string", KIN + '[lipids]\ngamma = "0.0026"\n', "lipids.gamma"),
    ("lipids-alpha-nan", KIN + "[lipids]\nalpha = nan\n", "lipids.alpha"),
    ("lipids-custom-incomplete", KIN + '[lipids]\npreset = "custom"\nk_scr = 0.04\n', "lipids.K_m"),
    ("lipids-custom-empty", KIN + '[lipids]\npreset = "custom"\n', "lipids.k_scr"),
    ("noise-without-linkers", MEMBRANE + TIME + "[noise]\namplitude = 0.01\n", "linkers"),
    ("noise-without-time", MEMBRANE + LINKERS + "[noise]\namplitude = 0.01\n", "time"),
    ("noise-amplitude-negative", MEMBRANE + TIME + LINKERS + "[noise]\namplitude = -1\n", "noise.amplitude"),
    ("noise-initial-negative", MEMBRANE + TIME + LINKERS + "[noise]\ninitial = -0.1\n", "noise.initial"),
    ("noise-seed-float", MEMBRANE + TIME + LINKERS + "[noise]\nseed = 1.5\n", "noise.seed"),
    ("noise-seed-negative", MEMBRANE + TIME + LINKERS + "[noise]\nseed = -1\n", "noise.seed"),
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


def test_every_scene_table_has_a_rejected_case():
    """Each table of the schema (energymin.scene.TABLES) has at least one bad
    value in BAD_SCENES, so a new table cannot arrive without its errors tested."""
    named = {key.split(".")[0] for _, _, key in BAD_SCENES if key}
    assert not set(TABLES) - named, sorted(set(TABLES) - named)


def test_message_format(tmp_path):
    path = tmp_path / "tether.toml"
    path.write_text("[membrane]\nkappa = -1.0\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value).endswith("tether.toml: membrane.kappa = -1.0: must be a number in [0.1, 1e+06] (pN nm)")
    assert info.value.allowed == "a number in [0.1, 1e+06] (pN nm)"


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


KINETICS = """\
name = "ps_bud"
[membrane]
kappa_kBT = 90
[curvature]
area = 50265
[linkers]
stiffness = 0.05
zeta = 0.1
phi = 0.9
[time]
duration = 960
step = 7.0
[lipids]
preset = "slow"
k_P4 = 0.001
alpha = 50.0
[noise]
initial = 0.05
amplitude = 0.002
seed = 3
"""

CUSTOM = """\
[membrane]
kappa = 370.26
[curvature]
area = 30000
edge_width = 1000
[time]
duration = 600
steps = 60
save_every = 5
checkpoint_every = 7
max_halvings = 0
regrid_every = 3
pinch_radius = 5
[lipids]
preset = "custom"
k_scr = 0.05
K_m = 2.0
k_P4 = 0.01
gamma = 0.002
ps0 = 1.5
beta = -20
"""

LINKER_KINETICS = MEMBRANE + "[linkers]\nstiffness = 0.1\n[time]\nduration = 100\nsteps = 1\n"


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
    assert s.solver == Solver(gtol=1e-6, maxiter=20000, history=40)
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


@pytest.mark.parametrize("text", [TETHER, FULL, MEMBRANE, KINETICS, CUSTOM, LINKER_KINETICS])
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


# --------------------------------------------------------------------------
# kinetics tables


def test_time_normalised_from_step():
    from energymin.scene import Time

    s = scene_from_dict({"membrane": {"kappa": 370}, "time": {"duration": 960, "step": 7.0}})
    t = s.time
    assert isinstance(t, Time)
    assert t.steps == 137 and isinstance(t.steps, int)  # round(960 / 7)
    assert t.step == 960 / 137
    assert t.steps * t.step == pytest.approx(960, rel=1e-15)
    assert t.save_every == 137 // 50
    assert (t.checkpoint_every, t.max_halvings, t.regrid_every, t.pinch_radius) == (10, 5, 10, 3.0)
    d = scene_to_dict(s)
    assert "steps" not in d["time"] and d["time"]["step"] == t.step
    assert scene_from_dict(d) == s


def test_time_normalised_from_steps():
    s = scene_from_dict({"membrane": {"kappa": 370}, "time": {"duration": 960, "steps": 20}})
    assert s.time.steps == 20 and s.time.step == 48.0
    assert s.time.save_every == 1  # max(1, 20 // 50)
    s = scene_from_dict({"membrane": {"kappa": 370}, "time": {"duration": 960, "step": 960}})
    assert s.time.steps == 1 and s.time.step == 960.0


def test_time_with_changes_step_and_steps():
    s = scene_from_dict({"membrane": {"kappa": 370}, "time": {"duration": 960, "step": 1.0}})
    assert s.time.save_every == 19
    s2 = with_changes(s, {"time.steps": 100})
    assert s2.time.steps == 100 and s2.time.step == 9.6
    assert s2.time.save_every == 2  # a defaulted save_every follows steps
    s3 = with_changes(s, {"time.duration": 1920})
    assert s3.time.steps == 1920 and s3.time.step == 1.0
    s4 = with_changes(s2, {"time.step": 2.0})
    assert s4.time.steps == 480


def test_lipids_preset_defaults_and_override():
    from energymin.kinetics.lipids import PRESETS
    from energymin.scene import Lipids

    base = {"membrane": {"kappa": 370}, "curvature": {"area": 50265}, "time": {"duration": 960, "step": 5}}
    s = scene_from_dict({**base, "lipids": {}})
    assert s.curvature.value is None
    assert s.lipids == Lipids(preset="wt", **PRESETS["wt"], alpha=0.0, beta=0.0)
    assert s.lipids == Lipids()  # the dataclass defaults are the wt preset
    s = scene_from_dict({**base, "lipids": {"preset": "fast", "k_P4": 0.03}})
    assert s.lipids.k_P4 == 0.03 and s.lipids.k_scr == PRESETS["fast"]["k_scr"]
    # changing the preset moves the defaulted rates along, not the overridden one
    s2 = with_changes(s, {"lipids.preset": "slow"})
    assert s2.lipids.k_scr == PRESETS["slow"]["k_scr"] and s2.lipids.k_P4 == 0.03
    s3 = with_changes(s, {"lipids": None, "time": None, "curvature.value": 0.016})
    assert s3.lipids is None and s3.curvature.value == 0.016


def test_custom_lipids_need_all_rates():
    base = {"membrane": {"kappa": 370}, "curvature": {"area": 50265}, "time": {"duration": 960, "step": 5}}
    rates = {"k_scr": 0.05, "K_m": 2.0, "k_P4": 0.01, "gamma": 0.002, "ps0": 1.5}
    s = scene_from_dict({**base, "lipids": {"preset": "custom", **rates}})
    assert s.lipids.K_m == 2.0
    for key in rates:
        partial = {k: v for k, v in rates.items() if k != key}
        with pytest.raises(SceneError) as info:
            scene_from_dict({**base, "lipids": {"preset": "custom", **partial}})
        assert info.value.key == f"lipids.{key}"
        assert "custom" in str(info.value)


def test_lipids_curvature_value_message():
    d = {
        "membrane": {"kappa": 370}, "curvature": {"value": 0.016, "area": 50265},
        "time": {"duration": 960, "step": 5}, "lipids": {},
    }
    with pytest.raises(SceneError) as info:
        scene_from_dict(d)
    assert info.value.key == "curvature.value"
    assert "gamma" in info.value.allowed and "[lipids]" in str(info.value)


def test_missing_curvature_value_without_lipids_message():
    with pytest.raises(SceneError) as info:
        scene_from_dict({"membrane": {"kappa": 370}, "curvature": {"area": 50265}})
    assert info.value.key == "curvature.value"
    assert "missing" in str(info.value)
    assert info.value.allowed == "a number with |value| <= 1 (1/nm)"


def test_noise_defaults():
    from energymin.scene import Noise

    s = scene_from_dict(
        {"membrane": {"kappa": 370}, "linkers": {"stiffness": 0.1},
         "time": {"duration": 60, "step": 1}, "noise": {}}
    )
    assert s.noise == Noise(initial=0.0, amplitude=0.0, seed=0)
    assert isinstance(s.noise.seed, int)


def test_describe_kinetics():
    s = scene_from_dict(_toml(KINETICS))
    text = describe(s)
    low = text.lower()
    for word in ("ps kinetics", 'preset "slow"', "k_p4 = 0.001 1/s", "alpha = 50 nm",
                 "960 s (16 min)", "137 steps", "noise on phi", "seed 3",
                 "bell kinetics from initial uniform phi = 0.9", "c = gamma [ps]"):
        assert word in low, word
    assert "fixed uniform phi" not in low
    s = scene_from_dict(
        {"membrane": {"kappa": 370}, "curvature": {"area": 50265},
         "time": {"duration": 960, "step": 5}, "lipids": {}}
    )
    low = describe(s).lower()
    assert 'preset "wt"' in low and "feedback off" in low
    assert "99% of the way after 915 s (15.3 min)" in low
    assert "192 steps of 5 s" in low


def _toml(text):
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    return tomllib.loads(text)


# --------------------------------------------------------------------------
# docs/scenes.md against the schema: defaults, units and ranges cannot drift

_NUM = r"10\^\d+|10\*\*\d+|[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"


def _number(text):
    text = text.replace("10^", "10**")
    return 10.0 ** int(text[4:]) if text.startswith("10**") else float(text)


def _doc_tables():
    """{table: {key: (unit, default, allowed)}} from the key tables of docs/scenes.md."""
    doc = (Path(__file__).resolve().parents[1] / "docs" / "scenes.md").read_text()
    found, table = {}, None
    for line in doc.splitlines():
        head = re.match(r"^#{1,3} (\[(\w+)\])?", line)
        if head:
            table = head.group(2)
            continue
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if table and len(cells) >= 4 and re.fullmatch(r"`\w+`", cells[0]):
            found.setdefault(table, {})[cells[0].strip("`")] = tuple(cells[1:4])
    return found


def _doc_literal(cell):
    """The default cell as a value, or None when it is words (required, derived, absent)."""
    text = cell.strip("`").strip()
    if len(text) > 1 and text[0] == text[-1] == '"':
        return text[1:-1]
    try:
        return _number(text)
    except ValueError:
        return None


def _range_checks(cell, integer):
    """(value, accepted) pairs the doc's "allowed" cell implies, and the numbers it names."""
    def beyond(x, direction):
        return x + direction if integer else math.nextafter(x, direction * math.inf)

    checks, numbers = [], []
    for left, a, b, right in re.findall(rf"in ([\[(])\s*({_NUM}),\s*({_NUM})\s*([\])])", cell):
        a, b = _number(a), _number(b)
        numbers += [a, b]
        checks += [(a, left == "["), (beyond(a, -1), False), (beyond(a, +1), True),
                   (b, right == "]"), (beyond(b, +1), False), (beyond(b, -1), True)]
    for a in re.findall(rf"\|\w+\|\s*<=\s*({_NUM})", cell):
        a = _number(a)
        numbers.append(a)
        checks += [(a, True), (-a, True), (beyond(a, +1), False), (beyond(-a, -1), False)]
    for op, a in re.findall(rf"(>=|>|!=)\s*({_NUM})", cell):
        a = _number(a)
        numbers.append(a)
        checks += {">=": [(a, True), (beyond(a, -1), False)],
                   ">": [(a, False), (beyond(a, +1), True)],
                   "!=": [(a, False)]}[op]
    for a in re.findall(rf"({_NUM}) \(off\)", cell):
        numbers.append(_number(a))
        checks.append((_number(a), True))
    if integer:
        checks = [(int(v), ok) for v, ok in checks]
    return checks, numbers


def test_docs_key_tables_match_the_schema():
    """Every key table of docs/scenes.md lists exactly the schema's keys, with
    its unit, its default (TableSpec.default: the dataclass field's, or words
    for a required, derived or absent one) and a range the parser really
    enforces: each bound the page states is probed at and just beyond its
    ends, and every number of the schema's bound is one the page states."""
    doc = _doc_tables()
    assert set(doc) == set(TABLES), sorted(set(doc) ^ set(TABLES))
    for tname, tspec in TABLES.items():
        assert set(doc[tname]) == {k.name for k in tspec.keys}, tname
        for spec in tspec.keys:
            where = f"docs/scenes.md [{tname}] {spec.name}"
            unit, default_cell, allowed = doc[tname][spec.name]
            assert {"-": "", "k_BT": "kBT"}.get(unit, unit) == spec.unit, where

            default, literal = tspec.default(spec.name), _doc_literal(default_cell)
            if default is REQUIRED:
                assert default_cell.startswith("(") and literal is None, where
            elif default is None or callable(default):
                assert literal is None, f"{where}: the page gives {default_cell}, the schema no fixed value"
            else:
                assert literal == default, f"{where}: the page gives {default_cell}, the schema {default!r}"

            if spec.kind == "str":
                choices = set(re.findall(r'"([^"]+)"', spec.bound.text))
                assert set(re.findall(r'"([^"]+)"', allowed)) == choices, where
                continue
            checks, numbers = _range_checks(allowed, spec.kind == "int")
            assert checks, f"{where}: no range read from {allowed!r}"
            for value, accepted in checks:
                assert spec.bound.check(value) == accepted, f"{where}: {value!r} {'refused' if accepted else 'accepted'}"
            for x in re.findall(_NUM, spec.bound.text.replace("e+", "e")):
                assert _number(x) in numbers, f"{where}: the schema's bound {spec.bound.text!r} names {x}"


def test_docs_check_can_fail():
    """The range reader above catches a page that widens a bound."""
    spec = TABLES["mesh"].key("nodes")
    checks, _ = _range_checks("integer in [20, 6000]", integer=True)
    assert any(spec.bound.check(v) != ok for v, ok in checks)
    assert _doc_literal("`area`/20") is None and _doc_literal("4.0e7") == 4.0e7


def test_table_spec_refuses_keys_that_miss_a_field():
    """A key table and its dataclass must agree field for field (checked at import),
    so a default cannot hide in a field that no key fills."""
    keys = TABLES["mesh"].keys
    with pytest.raises(TypeError, match="distribution"):
        TableSpec("mesh", Mesh, keys[:1])
    with pytest.raises(TypeError, match="knots"):
        TableSpec("mesh", Mesh, keys + (KeySpec("knots", "int"),))


EXAMPLE_SCENES = sorted(
    p for p in (Path(__file__).resolve().parents[1] / "examples").rglob("*.toml")
    if "sweeps" not in p.parts  # sweep files, not scenes (tests/test_example_sweeps.py)
)


@pytest.mark.parametrize("path", EXAMPLE_SCENES, ids=lambda p: p.stem)
def test_describe_every_example_scene(path):
    """describe() on each example scene lists exactly its modelled terms and
    prints the closed-form scales of its membrane: R0 = sqrt(kappa/(4 lambda0)),
    f0 = 2 pi sqrt(kappa lambda0), xi = sqrt(kappa/(2 lambda0)), to 4 digits."""
    s = load_scene(path)
    text = describe(s)
    kappa, lam = s.membrane.kappa, s.membrane.tension
    scales = {
        "patch flat radius": math.sqrt(s.membrane.area / math.pi),
        "tether radius": math.sqrt(kappa / (4 * lam)),
        "tether force": 2 * math.pi * math.sqrt(kappa * lam),
        "bending-tension length": math.sqrt(kappa / (2 * lam)),
    }
    for label, value in scales.items():
        printed = re.search(rf"^  {label} .*?  ({_NUM}) (nm|pN)$", text, re.M)
        assert printed, label
        assert float(printed.group(1)) == pytest.approx(value, rel=5e-4), label
    labels = {"force": "point force", "pole": "pole-height control", "pressure": "pressure",
              "curvature": "spontaneous curvature", "linkers": "linkers", "lipids": "PS kinetics",
              "noise": "noise on phi"}
    for tname, label in labels.items():
        assert (re.search(rf"^  {label} ", text, re.M) is not None) == (getattr(s, tname) is not None), tname
    assert text.startswith(f'scene "{s.name}" ({path})')
