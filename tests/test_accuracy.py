"""The --accuracy presets (energymin.scene.accuracy) reach their accuracy on the
reference problems whose closed forms or fine references energymin.verify.bench
uses (the measurements behind the table are in docs/accuracy.md)."""

import json

import numpy as np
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


def test_ten_thousandth_preset_small_force():
    """The cheapest closed-form check of the 0.01% preset (6-8 iterations at 1200 nodes).

    The small force is within 1e-4 already at the 0.1% preset's 400 nodes
    (-7.9e-5), so the promise alone would not tell the presets apart: the
    pole height must also be within 2e-5 (measured -8.4e-6 at the preset;
    the point force converges at order 1.6, docs/accuracy.md), which the
    0.1% preset's settings fail."""
    prob, scene, eq = solved("small_force", 1e-4)
    assert scene.mesh.nodes == 1200 and scene.solver.gtol == 1e-7
    values, exact = prob.measure(eq), prob.exact(scene, eq)
    for q, v in values.items():
        assert abs(v / exact[q] - 1.0) < 2e-5, (q, v, exact[q])


@pytest.mark.slow
@pytest.mark.parametrize("problem", ["tether", "confined_force"])
def test_ten_thousandth_preset_against_closed_forms(problem):
    """Tether radius and force, the confined force's pole height, within 1e-4 of their closed forms
    (measured -0.0049% on the confined force, +0.0033% on the tether force; docs/accuracy.md)."""
    prob, scene, eq = solved(problem, 1e-4)
    values, exact = prob.measure(eq), prob.exact(scene, eq)
    for q, v in values.items():
        assert abs(v / exact[q] - 1.0) < 1e-4, (q, v, exact[q])


@pytest.mark.slow
def test_ten_thousandth_preset_on_the_bud():
    """No closed form: against the Richardson value of 800/1600/3200 nodes at gtol 1e-9 (as in the
    preset's study, docs/accuracy.md), whose observed orders must be clean (between 1 and 3) for the
    reference to mean anything. At gtol 1e-8 they are not: the 3200-node pole height fell back
    below the 1600-node one (306.3240 against 306.3298 nm; above 1200 unknowns the solve has only
    the diagonal preconditioner)."""
    prob, scene, eq = solved("bud", 1e-4)
    levels = {n: prob.measure(solve(with_changes(prob.scene(n), {"solver.gtol": 1e-9}))) for n in (800, 1600, 3200)}
    for q, v in prob.measure(eq).items():
        a, b, c = (levels[n][q] for n in (800, 1600, 3200))
        order = np.log2((b - a) / (c - b))
        assert 1.0 < order < 3.0, (q, a, b, c)
        ref = c + (c - b) / (2.0**order - 1.0)
        assert abs(v / ref - 1.0) < 1e-4, (q, v, ref)


def test_targets_between_presets_get_the_finer_one():
    assert accuracy.settings_for(0.005) == accuracy.PRESETS[0.001]
    assert accuracy.settings_for(0.0005) == accuracy.PRESETS[0.0001]
    assert accuracy.settings_for(0.5) == accuracy.PRESETS[0.01]
    assert accuracy.settings_for(1e-4) == {"mesh.nodes": 1200, "solver.gtol": 1e-7}
    with pytest.raises(ValueError, match=r"\[0.0001, 1\)"):
        accuracy.settings_for(5e-5)


def test_cli_accuracy(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "examples/bleb/bleb.toml", "-o", str(out), "--accuracy", "0.01", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["nodes"] == 100 and summary["scene"]["solver"]["gtol"] == 1e-4
    assert main(["run", "examples/bleb/bleb.toml", "-o", str(tmp_path / "x"), "--accuracy", "1e-5"]) == 2
    assert "--accuracy" in capsys.readouterr().err and not (tmp_path / "x").exists()
