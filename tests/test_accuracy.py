"""The --accuracy presets (energymin.scene.accuracy) reach their accuracy on the
reference problems whose closed forms or fine references energymin.verify.bench
uses (the measurements behind the table are in docs/accuracy.md)."""

import json

import pytest

from energymin.scene import accuracy
from energymin.physics import closed_forms
from energymin.verify.reference_problems import PROBLEMS
from energymin.app.cli import main
from energymin.solvers.equilibrium import solve
from energymin.scene import with_changes


def solved(problem, target):
    prob = PROBLEMS[problem]
    scene = accuracy.apply(prob.scene(200), target)
    eq = solve(scene)
    assert eq.converged, eq.message
    return prob, scene, eq


@pytest.mark.parametrize("problem", ["tether", "small_force", "confined_force"])
def test_one_percent_preset_against_closed_forms(problem):
    prob, scene, eq = solved(problem, 0.01)
    assert scene.mesh.nodes == 100
    values, exact = prob.measure(eq), prob.exact(scene, eq)
    for q, v in values.items():
        assert abs(v / exact[q] - 1.0) < 0.01, (q, v, exact[q])


def test_one_percent_preset_on_the_bud():
    """No closed form: against the same bud at 400 nodes and gtol 1e-8 (0.03%
    from the Richardson value of 400/800/1600 nodes, docs/accuracy.md)."""
    prob, scene, eq = solved("bud", 0.01)
    ref = solve(with_changes(prob.scene(400), {"solver.gtol": 1e-8}))
    ref_values = prob.measure(ref)
    for q, v in prob.measure(eq).items():
        assert abs(v / ref_values[q] - 1.0) < 0.01, (q, v, ref_values[q])


def test_tenth_percent_preset_tether_force():
    prob, scene, eq = solved("tether", 0.001)
    assert scene.mesh.nodes == 400
    f0 = closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension)
    assert abs(eq.pole_force / f0 - 1.0) < 0.001


def test_targets_between_presets_get_the_finer_one():
    assert accuracy.settings_for(0.005) == accuracy.PRESETS[0.001]
    assert accuracy.settings_for(0.5) == accuracy.PRESETS[0.01]
    with pytest.raises(ValueError, match=r"\[0.001, 1\)"):
        accuracy.settings_for(1e-4)


def test_cli_accuracy(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "examples/bleb/bleb.toml", "-o", str(out), "--accuracy", "0.01", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["nodes"] == 100 and summary["scene"]["solver"]["gtol"] == 1e-4
    assert main(["run", "examples/bleb/bleb.toml", "-o", str(tmp_path / "x"), "--accuracy", "1e-5"]) == 2
    assert "--accuracy" in capsys.readouterr().err and not (tmp_path / "x").exists()
