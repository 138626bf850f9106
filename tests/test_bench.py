"""The benchmark machinery at small node counts (no wall-clock assertions)."""

import math
from pathlib import Path

import numpy as np

import pytest

from energymin.verify import bench, reference_problems, timing
from energymin.app import cli

NODES = (40, 60)


@pytest.fixture(scope="module")
def rows():
    return bench.run_bench(
        ("tether", "bleb", "small_force"), nodes=NODES, repeats=1, reference_nodes=80, progress=None
    )


def test_rows_have_keys_and_finite_errors(rows):
    assert [(r["problem"], r["nodes"]) for r in rows] == [
        (p, n) for p in ("tether", "bleb", "small_force") for n in NODES
    ]
    for r in rows:
        assert set(bench.ROW_KEYS) <= set(r)
        assert r["converged"] is True, (r["problem"], r["nodes"], r["message"])
        assert r["repeats"] == 1 and len(r["times_s"]) == 1
        assert r["min_s"] <= r["median_s"]
        assert r["iterations"] > 0 and r["evaluations"] >= r["iterations"]
        assert set(r["errors"]) == set(r["values"]) == set(r["reference"]) == set(r["reference_kind"])
        assert r["errors"] and all(math.isfinite(e) for e in r["errors"].values())
    assert set(rows[0]["values"]) == {"tube_radius", "pole_force"}
    bleb_row = next(r for r in rows if r["problem"] == "bleb")
    assert set(bleb_row["values"]) == {"pole_height", "energy"}
    assert [i["nodes"] for i in bleb_row["reference_info"]] == [20, 40, 80]
    assert all(i["gtol"] == bench.DEFAULT_REFERENCE_GTOL for i in bleb_row["reference_info"])


def test_tether_within_five_percent(rows):
    for r in rows:
        if r["problem"] == "tether":
            assert abs(r["errors"]["tube_radius"]) < 0.05
            assert abs(r["errors"]["pole_force"]) < 0.05
            assert r["reference"]["tube_radius"] == pytest.approx(math.sqrt(370.26 / 0.04))


def test_format_table_has_a_line_per_run(rows):
    text = bench.format_table(rows)
    lines = text.splitlines()
    for r in rows:
        assert sum(line.startswith(f"| {r['nodes']} |") for line in lines) == sum(
            q["nodes"] == r["nodes"] for q in rows
        )
    for name in ("tether", "bleb", "small_force"):
        assert f"### {name}" in text
    assert "median time ~ N^" in text


def test_plot_writes_png(rows, tmp_path):
    path = bench.plot_bench(rows, tmp_path / "bench.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_gives_every_error_series_its_own_look(rows):
    """No two plotted error series share colour, marker and line style (issue 13:
    the figure reused colours across series)."""
    looks = bench.plot_looks(rows)
    keys = [(v["color"], v["marker"], v["ls"]) for v in looks.values()]
    assert len(looks) >= 4 and len(set(keys)) == len(keys)
    two = [dict(r, label="gtol=0.0001") for r in rows] + rows
    looks2 = bench.plot_looks(two)
    assert len({(v["color"], v["marker"], v["ls"]) for v in looks2.values()}) == len(looks2)


def test_reference_values_richardson_only_when_clean():
    # q = 1 + 1/N^2: clean second order, extrapolates to 1.
    vals = {n: {"q": 1.0 + 1.0 / n**2} for n in (100, 200, 400)}
    ref, kinds = bench.reference_values(vals, 400)
    assert ref["q"] == pytest.approx(1.0, abs=1e-12)
    assert "Richardson" in kinds["q"]
    # Non-monotone: the finest value, and the table says so.
    vals = {100: {"q": 1.0}, 200: {"q": 1.1}, 400: {"q": 1.05}}
    ref, kinds = bench.reference_values(vals, 400)
    assert ref["q"] == 1.05 and "not clean" in kinds["q"]
    ref, kinds = bench.reference_values({400: {"q": 2.0}}, 400)
    assert ref["q"] == 2.0 and kinds["q"] == "400-node solution"


def test_machine_facts_and_header():
    facts = timing.machine_facts()
    for key in ("cpu", "cpus (nproc)", "numpy", "scipy", "autograd", "thread pools"):
        assert facts[key]
    text = timing.format_header(facts, "energymin bench --repeats 1")
    assert "energymin bench --repeats 1" in text and facts["numpy"] in text


def test_machine_facts_describe_the_whole_package():
    """The code state hashes and git-checks the whole package, not only the folder timing.py is in."""
    import energymin

    assert timing.PACKAGE_DIR == Path(energymin.__file__).resolve().parent
    assert (timing.PACKAGE_DIR / "solvers" / "equilibrium.py").is_file()


def test_cli_bench_rejects_bad_input(capsys):
    assert cli.main(["bench", "--problems", "nope"]) == cli.EXIT_BAD_INPUT
    assert cli.main(["bench", "--nodes", "10,x"]) == cli.EXIT_BAD_INPUT
    assert "--problems from tether,bleb,small_force" in capsys.readouterr().err


def test_cli_bench_runs(tmp_path, capsys):
    md = tmp_path / "perf.md"
    code = cli.main(["bench", "--problems", "small_force", "--nodes", "40", "--repeats", "1", "--markdown", str(md)])
    assert code == cli.EXIT_OK
    out = capsys.readouterr().out
    assert "### small_force" in out and "energymin bench --problems small_force --nodes 40" in out
    assert md.read_text() + "\n" == out


def test_bench_scenes_are_the_example_scenes():
    """reference_problems.tether and .bleb restate the example scene files (the
    examples are not installed with the package); they must not drift."""
    from pathlib import Path

    from energymin.scene import load_scene

    examples = Path(__file__).resolve().parents[1] / "examples"
    assert reference_problems.tether(200) == load_scene(examples / "tether" / "tether.toml")
    assert reference_problems.bleb(200) == load_scene(examples / "bleb" / "bleb.toml")


def test_sphere_problem_converges_second_order():
    """The discretisation problem: the sphere's discrete bending energy
    approaches 4 pi kappa at second order (no minimisation involved)."""
    rows = bench.run_bench(["sphere"], nodes=(40, 80, 160), repeats=1, progress=None)
    errs = [abs(r["errors"]["energy"]) for r in rows]
    order = -np.polyfit(np.log([40, 80, 160]), np.log(errs), 1)[0]
    assert 1.9 <= order <= 2.1, (order, errs)
    assert all(r["iterations"] == 0 and r["converged"] for r in rows)


def test_cylinder_problem_exact():
    (row,) = bench.run_bench(["cylinder"], nodes=(60,), repeats=1, progress=None)
    assert abs(row["errors"]["energy"]) < 1e-12


def test_settings_axis_makes_one_group_per_setting(tmp_path):
    settings = [{"solver.gtol": 1e-4}, {"solver.gtol": 1e-6, "solver.history": 5}]
    rows = bench.run_bench(["confined_force"], nodes=(40,), repeats=1, progress=None, settings=settings)
    assert [r["label"] for r in rows] == ["gtol=0.0001", "gtol=1e-06, history=5"]
    # same closed form, both within the 40-node discretisation error of it
    for r in rows:
        assert r["converged"]
        assert abs(r["errors"]["pole_height"]) < 0.01
    text = bench.format_table(rows)
    assert "confined_force, gtol=0.0001" in text and "history=5" in text
    bench.plot_bench(rows, tmp_path / "b.png")
    assert (tmp_path / "b.png").stat().st_size > 0


def test_cli_bench_rejects_bad_setting(capsys):
    from energymin.app.cli import main

    assert main(["bench", "--problems", "sphere", "--nodes", "40", "--gtol", "0"]) == 2
    assert "solver.gtol" in capsys.readouterr().err
    assert main(["bench", "--problems", "sphere", "--nodes", "40", "--method", "bfgs"]) == 2
    assert "solver.method" in capsys.readouterr().err
    assert main(["bench", "--problems", "sphere", "--nodes", "40", "--precondition", "exact"]) == 2
    assert "solver.precondition" in capsys.readouterr().err
