"""Every example runs, at low resolution, so the examples never rot.

Each example module has ``run(nodes, outdir)``; the assertions are the
physics the example demonstrates, loosened for the coarse mesh.
"""

import importlib.util
import json
from pathlib import Path

import numpy
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load_example(name):
    path = EXAMPLES / name / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"example_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_is_tested():
    scripts = sorted(p.parent.name for p in EXAMPLES.glob("*/*.py") if p.stem == p.parent.name)
    assert scripts == sorted(["tether", "bleb", "bud", "wt_bud"]), scripts


def test_tether_example(tmp_path):
    eq, rep = load_example("tether").run(nodes=60, outdir=tmp_path / "out")
    assert eq.converged
    assert rep["tube_radius"] == pytest.approx(rep["tube_radius_exact"], rel=0.01)
    assert rep["pole_force"] == pytest.approx(rep["pole_force_exact"], rel=0.01)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["pole_force"] == pytest.approx(eq.pole_force)
    assert (tmp_path / "out" / "profile.png").stat().st_size > 5000


def test_bleb_example(tmp_path):
    eq, rep = load_example("bleb").run(nodes=60, outdir=tmp_path / "out")
    assert eq.converged
    # Steady state: phi = phi_eq(z) on the final shape.
    assert rep["fixed_point_error"] < 1e-4
    # The linkers let go at the top of the bleb and stay bound far away.
    assert rep["phi_pole"] < 0.5 < rep["phi_far"]
    assert rep["phi_far"] == pytest.approx(rep["phi_unbound_value"], rel=1e-6)
    assert rep["pole_height"] > 100.0


def test_bud_example(tmp_path):
    eq, rep = load_example("bud").run(nodes=60, outdir=tmp_path / "out")
    assert eq.converged
    assert rep["overhang"] and rep["neck_radius"] is not None
    # A neck narrower than the closed-bud radius sqrt(a/(4 pi)) = 63 nm.
    assert 0.0 < rep["neck_radius"] < numpy.sqrt(50265.0 / (4 * numpy.pi)) * 1.2
    # The coat keeps its area on the deformed shape: int C dA = C0 a_coat.
    from energymin.model import coat_of
    from energymin.terms.bending import cell_bounds

    int_c, _ = coat_of(eq.scene).integrals(cell_bounds(eq.profile))
    assert numpy.sum(int_c) == pytest.approx(0.013 * 50265.0, rel=1e-9)


def test_wt_bud_example(tmp_path):
    """The documented Fig. 4 parameter set reaches an overhang within 16 min."""
    run, summary = load_example("wt_bud").run(nodes=60, outdir=tmp_path / "out", step=40.0)
    ev = summary["events"]
    assert ev["first_overhang_t"] is not None and ev["first_overhang_t"] <= 960.0
    ts = __import__("energymin.io", fromlist=["io"]).read_csv_table(tmp_path / "out" / "timeseries.csv")
    # C at the pole follows the WT preset upward; the linkers at the pole let go.
    assert numpy.all(numpy.diff(ts["C_pole"]) > 0)
    assert ts["phi_pole"][-1] < ts["phi_pole"][0]
    assert (tmp_path / "out" / "first_overhang.ply").exists()
    assert (tmp_path / "out" / "shapes.png").stat().st_size > 5000
