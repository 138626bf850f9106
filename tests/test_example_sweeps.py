"""Every sweep file in examples/sweeps: validated, and run at tiny size.

Each file found on disk must load, expand to the product of its grid, and
give each point the values its grid names.  All three are run on a shrunken grid
(40 nodes, two points each, through the real base scenes) and must show
their physics: a larger spontaneous curvature buds higher and overhangs;
the constitutively active scramblase buds within the run where the slow
one does not; stiffer linkers let go more (measured: z_max 233 vs 304 nm,
overhang at 0.013 only; fast overhang at 240 s, z_max 117 vs 87 nm; phi at
the pole 0.84 at k_lin = 0.05 pN/nm, 0.006 at 0.5).
``python -m pytest tests/test_example_sweeps.py -q``
"""

import itertools
import math
import tomllib

import pytest

from energymin.output import formats
from energymin.scene import scene_to_dict
from energymin.app.sweep import load_sweep, run_sweep, sweep_from_dict

from conftest import EXAMPLES

SWEEPS = EXAMPLES / "sweeps"
FOUND = sorted(p.name for p in SWEEPS.glob("*.toml"))


def _value(scene_dict, dotted):
    table, key = dotted.split(".")
    return scene_dict[table][key]


@pytest.mark.parametrize("name", FOUND)
def test_sweep_file_validates_and_expands_its_grid(name):
    path = SWEEPS / name
    sweep = load_sweep(path)
    grid = tomllib.loads(path.read_text()).get("grid", {})
    assert grid, f"{name}: no [grid]"
    assert len(sweep.points) == math.prod(len(v) for v in grid.values())
    combos = {tuple(_value(scene_to_dict(p.scene), k) for k in grid) for p in sweep.points}
    assert combos == set(itertools.product(*grid.values()))


def tiny(name, grid, tmp_path):
    """Run examples/sweeps/<name> with its grid replaced; the sweep.csv table."""
    d = tomllib.loads((SWEEPS / name).read_text())
    d["grid"] = grid
    sweep = sweep_from_dict(d, source=name, base_dir=SWEEPS)
    out = tmp_path / "sweep"
    run_sweep(sweep, out, workers=1, progress=False)
    table = formats.read_csv_table(out / "sweep.csv")
    assert list(table["status"]) == ["done"] * len(sweep.points)
    return table


def test_bench_bud16_at_tiny_size(tmp_path):
    t = tiny("bench_bud16.toml", {"mesh.nodes": [40], "curvature.value": [0.008, 0.013]}, tmp_path)
    assert list(t["curvature.value"]) == [0.008, 0.013]
    assert all(t["converged"])
    assert t["z_max"][1] > t["z_max"][0]
    assert list(t["overhang"]) == [False, True]
    # the neck of the overhanging bud is narrower than the patch, wider than a pinch
    assert 3.0 < t["neck_radius"][1] < 200.0


def test_fig4_zeta_ps_at_tiny_size(tmp_path):
    t = tiny("fig4_zeta_ps.toml", {"mesh.nodes": [40], "time.step": [120.0], "linkers.zeta": [1.0],
                                   "lipids.preset": ["fast", "slow"]}, tmp_path)
    fast, slow = 0, 1
    assert list(t["lipids.preset"]) == ["fast", "slow"]
    assert t["overhang"][fast] and not t["overhang"][slow]
    assert t["first_overhang_t"][fast] <= 960.0 and math.isnan(t["first_overhang_t"][slow])
    assert t["z_max"][fast] > t["z_max"][slow]


def test_fig5_zeta_klin_at_tiny_size(tmp_path):
    """Stiffer linkers are pulled harder at the same height and let go more."""
    t = tiny("fig5_zeta_klin.toml", {"mesh.nodes": [40], "time.step": [120.0], "linkers.zeta": [0.1],
                                     "linkers.stiffness": [0.05, 0.5]}, tmp_path)
    soft, stiff = 0, 1
    assert list(t["linkers.stiffness"]) == [0.05, 0.5]
    assert all(t["converged"])
    assert t["phi_pole"][stiff] < t["phi_pole"][soft]
