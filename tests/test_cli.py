"""The command line end to end: run, check, plot, and the exit codes."""

import json
import subprocess
import sys
from pathlib import Path

import numpy
import pytest

from energymin.output import formats
from energymin.app.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

SMALL_FORCE = """
name = "small"
[membrane]
kappa = 370.26
tension = 0.01
[mesh]
nodes = 60
[force]
value = 0.05
"""


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_run_writes_the_output_folder(tmp_path, capsys):
    scene = write(tmp_path, SMALL_FORCE)
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "profile.csv", "shape.ply", "shape.glb"} <= names
    summary = json.loads((out / "summary.json").read_text())
    for key in ("converged", "nodes", "iterations", "wall_time_s", "energy", "pole_height", "z_max",
                "pole_force", "area", "volume", "mesh_area", "mesh_volume", "overhang",
                "neck_radius", "scene", "version"):
        assert key in summary, key
    assert summary["converged"] is True and summary["nodes"] == 60
    assert set(summary["energy"]) == {"bending", "tension", "force", "total"}
    # 0.05 pN is linear response: by Clapeyron's theorem the total is half the load's term
    work = 0.05 * summary["pole_height"]
    assert summary["energy"]["force"] == pytest.approx(-work, rel=1e-12)
    assert summary["energy"]["total"] == pytest.approx(-0.5 * work, rel=1e-4)
    assert summary["pole_force"] is None
    # The profile table: one row per node, pole to edge, the pole on the axis.
    prof = formats.read_profile(out / "profile.csv")
    assert prof["r"].size == 60 and prof["r"][0] == 0.0 and prof["z"][-1] == 0.0
    assert prof["z"][0] == pytest.approx(summary["pole_height"])
    assert numpy.all(numpy.isnan(prof["phi"]))
    # The mesh agrees with the profile to the polygon factors.
    lo, hi = summary["mesh_area_factor_bounds"]
    assert lo * summary["area"] <= summary["mesh_area"] <= hi * summary["area"]
    assert summary["mesh_volume"] == pytest.approx(summary["mesh_volume_factor"] * summary["volume"], rel=1e-9)


def test_nodes_override_and_plot(tmp_path):
    scene = write(tmp_path, SMALL_FORCE)
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out), "--nodes", "40", "--quiet"]) == 0
    assert json.loads((out / "summary.json").read_text())["nodes"] == 40
    assert main(["plot", str(out)]) == 0
    assert (out / "profile.png").stat().st_size > 5000
    assert (out / "curvature.png").stat().st_size > 5000


def _plot_with_a_number_for(out, where, capsys):
    """Make the summary.json table at ``where`` (a key path) a number, then plot:
    (exit code, stderr)."""
    summary = json.loads((out / "summary.json").read_text())
    table = summary
    for key in where[:-1]:
        table = table[key]
    table[where[-1]] = 5e-324
    (out / "summary.json").write_text(json.dumps(summary))
    capsys.readouterr()
    code = main(["plot", str(out)])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("where", [("kinetics",), ("energy",), ("scene", "force"), ("scene", "membrane")])
def test_plot_names_a_summary_table_that_is_not_one(tmp_path, capsys, where):
    """A summary.json whose table (or scene table) is a number, as the slow fuzz
    test made it: ``energymin plot`` says which and exits 2 (it raised an
    internal error on "kinetics" and the scene's tables), writing no figure."""
    scene = write(tmp_path, SMALL_FORCE)
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out), "--nodes", "40", "--quiet"]) == 0
    code, err = _plot_with_a_number_for(out, where, capsys)
    assert code == 2
    assert "summary.json" in err and where[-1] in err and "internal error" not in err
    assert not (out / "profile.png").exists()


@pytest.mark.parametrize("where", [("kinetics",), ("scene", "curvature")])
def test_plot_names_a_kinetics_summary_table_that_is_not_one(tmp_path, capsys, where):
    """The fuzz test's own case: a kinetics run's summary.json with "kinetics" or
    the scene's [curvature] made a number (an AttributeError before)."""
    text = (EXAMPLES / "wt_bud" / "wt_bud.toml").read_text()
    text = text.replace("nodes = 100", "nodes = 40").replace("duration = 960.0", "duration = 40.0")
    scene = write(tmp_path, text)
    out = tmp_path / "kin"
    assert main(["run", str(scene), "-o", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert "kinetics" in summary and "curvature" in summary["scene"]
    code, err = _plot_with_a_number_for(out, where, capsys)
    assert code == 2
    assert "summary.json" in err and where[-1] in err and "internal error" not in err


def test_check_prints_what_is_modelled(tmp_path, capsys):
    assert main(["check", str(EXAMPLES / "bleb" / "bleb.toml")]) == 0
    text = capsys.readouterr().out
    assert "pressure" in text and "linker" in text and "point force" not in text


@pytest.mark.parametrize(
    "text, key",
    [
        (SMALL_FORCE.replace("kappa = 370.26", "kappa = -1.0"), "membrane.kappa"),
        (SMALL_FORCE.replace("nodes = 60", "nodes = 5"), "mesh.nodes"),
        (SMALL_FORCE + "[pole]\nheight = 10.0\n", "pole"),
        (SMALL_FORCE.replace("[force]", "[forces]"), "forces"),
    ],
)
def test_bad_scene_exits_2_and_writes_nothing(tmp_path, capsys, text, key):
    scene = write(tmp_path, text, "bad.toml")
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and key in err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


def test_missing_scene_exits_2(tmp_path):
    assert main(["check", str(tmp_path / "nope.toml")]) == 2


def test_not_converged_exits_1(tmp_path):
    # A bud needs tens of iterations; two are not enough.
    bud = SMALL_FORCE.replace("[force]\nvalue = 0.05", "[curvature]\nvalue = 0.013\narea = 50265.0")
    scene = write(tmp_path, bud + "[solver]\nmaxiter = 2\n")
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out), "--quiet"]) == 1
    # The run finished: its folder is written and says so.
    assert json.loads((out / "summary.json").read_text())["converged"] is False


def test_console_script_runs_as_module(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "energymin", "check", str(EXAMPLES / "tether" / "tether.toml")],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "pole-height control" in proc.stdout
