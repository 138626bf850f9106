"""Every example runs, at low resolution, so the examples never rot.

Each example module has ``run(nodes, outdir)``; the assertions are the
physics the example demonstrates, loosened for the coarse mesh.  The
examples are found on disk: a new one fails until it has a check here.
"""

import json
import tempfile

import numpy
import pytest

from energymin.solvers.equilibrium import solve
from energymin.output.formats import read_csv_table
from energymin.physics.model import coat_of
from energymin.scene import with_changes
from energymin.app.simulate import simulate
from energymin.physics.terms.bending import cell_bounds

from conftest import EXAMPLES, load_script

#: Every examples/<name>/<name>.py, found on disk.
FOUND = sorted(p.parent.name for p in EXAMPLES.glob("*/*.py") if p.stem == p.parent.name)


def load_example(name):
    return load_script(EXAMPLES / name / f"{name}.py", f"example_{name}")


def check_tether(module, tmp_path):
    eq, rep = module.run(nodes=60, outdir=tmp_path / "out")
    assert eq.converged
    assert rep["tube_radius"] == pytest.approx(rep["tube_radius_exact"], rel=0.01)
    assert rep["pole_force"] == pytest.approx(rep["pole_force_exact"], rel=0.01)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["pole_force"] == pytest.approx(eq.pole_force)
    assert (tmp_path / "out" / "profile.png").stat().st_size > 5000


def check_bleb(module, tmp_path):
    eq, rep = module.run(nodes=60, outdir=tmp_path / "out")
    assert eq.converged
    # The steady state is where the kinetics relax: 12 exact Bell steps of
    # 100 s from phi = 1/(1 + zeta), each followed by the mechanics, reach
    # the fixed-point solve's pole height (measured 2e-4 apart; 619 nm,
    # against 390 nm with phi held at 1/(1 + zeta)).
    kinetics = with_changes(eq.scene, {"time.duration": 1200.0, "time.steps": 12})
    with tempfile.TemporaryDirectory() as work:
        relaxed = simulate(kinetics, work, progress=False).final
    assert relaxed.pole_height == pytest.approx(eq.pole_height, rel=2e-3)
    assert relaxed.phi[0] == pytest.approx(eq.phi[0], abs=2e-3)
    held = solve(with_changes(eq.scene, {"linkers.phi": rep["phi_unbound_value"]}))
    assert eq.pole_height > 1.3 * held.pole_height  # unbinding is what makes the bleb
    # The linkers let go at the top of the bleb and stay bound far away.
    assert rep["phi_pole"] < 0.5 < rep["phi_far"]
    assert rep["phi_far"] == pytest.approx(rep["phi_unbound_value"], rel=1e-6)
    assert rep["pole_height"] > 100.0


def check_bud(module, tmp_path):
    eq, rep = module.run(nodes=60, outdir=tmp_path / "out")
    assert eq.converged
    assert rep["overhang"] and rep["neck_radius"] is not None
    # A neck narrower than the closed-bud radius sqrt(a/(4 pi)) = 63 nm.
    assert 0.0 < rep["neck_radius"] < numpy.sqrt(50265.0 / (4 * numpy.pi)) * 1.2
    # The coat keeps its area on the deformed shape: int C dA = C0 a_coat.
    int_c, _ = coat_of(eq.scene).integrals(cell_bounds(eq.profile))
    assert numpy.sum(int_c) == pytest.approx(0.013 * 50265.0, rel=1e-9)


def check_wt_bud(module, tmp_path):
    """The documented Fig. 4 parameter set reaches an overhang within 16 min."""
    run, summary = module.run(nodes=60, outdir=tmp_path / "out", step=40.0)
    ev = summary["events"]
    assert ev["first_overhang_t"] is not None and ev["first_overhang_t"] <= 960.0
    ts = read_csv_table(tmp_path / "out" / "timeseries.csv")
    # C at the pole follows the WT preset upward; the linkers at the pole let go.
    assert numpy.all(numpy.diff(ts["C_pole"]) > 0)
    assert ts["phi_pole"][-1] < ts["phi_pole"][0]
    assert (tmp_path / "out" / "first_overhang.ply").exists()
    assert (tmp_path / "out" / "shapes.png").stat().st_size > 5000


CHECKS = {"tether": check_tether, "bleb": check_bleb, "bud": check_bud, "wt_bud": check_wt_bud}


@pytest.mark.parametrize("name", FOUND)
def test_example(name, tmp_path):
    """Every example found on disk runs and shows its physics."""
    assert name in CHECKS, f"examples/{name}/{name}.py has no physics check in tests/test_examples.py"
    CHECKS[name](load_example(name), tmp_path)
