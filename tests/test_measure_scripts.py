"""The measuring scripts of issue 15 (benchmarks/size_scaling.py, bvp_ratio.py,
targets.py) in their --quick mode: each writes its markdown report, and the
report holds what the full run is for (a row per problem, finite fitted
exponents, errors within the stated accuracy). No time is asserted."""

import math
import re

import numpy as np
import pytest

from conftest import BENCHMARKS, load_script


@pytest.fixture(scope="module")
def measurement():
    return load_script(BENCHMARKS / "measurement.py", "measurement")


def _table(text, first_header):
    """The rows (lists of cells) of the markdown table whose header starts with ``first_header``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header} |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_fits_against_closed_forms(measurement):
    n = np.array([100, 200, 400, 800, 1600, 3200, 5000], float)
    assert measurement.fit_exponent(n, 3.0 * n**2) == pytest.approx(2.0)
    assert measurement.fit_exponent(n, 7.0 / np.sqrt(n)) == pytest.approx(-0.5)
    assert math.isnan(measurement.fit_exponent([100], [1.0]))
    # N log N: the local slope 1 + 1/ln N, 1.22 at 100 and 1.12 at 5000; the fit lies between
    slope = measurement.nlogn_exponent(n)
    assert 1 + 1 / math.log(5000) < slope < 1 + 1 / math.log(100)


def test_overrides_are_checked_against_the_schema(measurement):
    assert measurement.parse_overrides(["solver.gtol=1e-7", "solver.method=lbfgs"]) == {
        "solver.gtol": 1e-7, "solver.method": "lbfgs"}
    with pytest.raises(ValueError, match="solver.method"):
        measurement.parse_overrides(["solver.method=newton-raphson-magic"])
    with pytest.raises(ValueError, match="KEY=VALUE"):
        measurement.parse_overrides(["solver.gtol"])


def test_size_scaling_quick(tmp_path):
    script = load_script(BENCHMARKS / "size_scaling.py", "size_scaling")
    md, png = tmp_path / "scaling.md", tmp_path / "scaling.png"
    assert script.main(["--quick", "--markdown", str(md), "--figure", str(png)]) == 0
    text = md.read_text()
    assert "git " in text and "load average" in text  # the machine facts and the commit
    for problem in script.QUICK_PROBLEMS:
        assert f"### {problem}" in text
    rows = _table(text, "nodes")
    assert [r[0] for r in rows] == ["100", "200"] and all(r[1] == "yes" for r in rows)
    fits = _table(text, "quantity")
    assert len(fits) == len(script.TIMED) + 2  # and iterations, evaluations
    for row in fits:  # every exponent over 100-200 nodes is a finite number
        assert math.isfinite(float(row[1])), row
    verdict = _table(text, "piece")
    assert len(verdict) == len(script.PIECES)
    assert all(math.isfinite(float(r[1])) and r[3] in ("no", "**yes**") for r in verdict)
    assert png.stat().st_size > 10_000


def test_size_scaling_bad_option_writes_nothing(tmp_path):
    script = load_script(BENCHMARKS / "size_scaling.py", "size_scaling")
    md = tmp_path / "x.md"
    assert script.main(["--quick", "--set", "solver.precondition=cholesky", "--markdown", str(md)]) == 2
    assert script.main(["--quick", "--problems", "sphere", "--markdown", str(md)]) == 2
    assert not md.exists()


def test_bvp_ratio_quick(tmp_path):
    script = load_script(BENCHMARKS / "bvp_ratio.py", "bvp_ratio", add_folder_to_path=True)
    md = tmp_path / "ratio.md"
    assert script.main(["--quick", "--markdown", str(md)]) == 0
    rows = _table(md.read_text(), "scene")
    assert [r[0] for r in rows] == list(script.QUICK_SCENES)
    for r in rows:
        bvp_error = float(r[3].split()[0])
        em_error = float(r[7].split()[0])
        assert "not converged" not in r[3] and "not reached" not in r[5], r
        assert bvp_error < 1e-3 and em_error < 1e-3, r  # the quick mode's stated accuracy
        assert float(r[8]) > 0


def test_targets_quick(tmp_path):
    script = load_script(BENCHMARKS / "targets.py", "targets")
    md = tmp_path / "targets.md"
    assert script.main(["--quick", "--markdown", str(md)]) == 0
    rows = {r[0]: r for r in _table(md.read_text(), "target")}
    acc, problems, _ = script.STATIC_TARGETS[0]
    for p in problems:
        row = rows[f"{p} at 1%"]
        err = float(re.search(r"worst error ([-+0-9.]+)%", row[3]).group(1))
        assert abs(err) < 100 * acc, row  # the 1% preset holds on every problem
        assert row[4] in ("yes", "no (time)"), row
    wt = next(r for k, r in rows.items() if k.startswith("Fig. 4 WT"))
    assert float(re.search(r"solves ([0-9.]+) s", wt[3]).group(1)) > 0
    assert any(k.startswith("cold `energymin run") for k in rows)
    assert rows["the paper gallery (examples/paper/make_all.py)"][4] == "not measured"


def test_kkt_factor_keeps_the_band(capsys):
    """benchmarks/kkt_factor.py: the node-by-node LU of the KKT matrix keeps
    its band, so its entries grow as the segments do (not as their square)."""
    script = load_script(BENCHMARKS / "kkt_factor.py", "kkt_factor")
    assert script.main(["--problems", "small_force", "--nodes", "250,500", "--repeats", "1"]) == 0
    rows = _table(capsys.readouterr().out, "problem")
    assert [r[1] for r in rows] == ["250", "500"]
    lu = [int(r[4]) for r in rows]
    kkt_entries = [int(r[3]) for r in rows]
    assert lu[1] / lu[0] < 2.2 and all(f < 4 * k for f, k in zip(lu, kkt_entries))


def test_stage_tolerance_quick(tmp_path):
    """Both stage settings of each row solve the problem to the preset's accuracy."""
    script = load_script(BENCHMARKS / "stage_tolerance.py", "stage_tolerance")
    md = tmp_path / "stages.md"
    assert script.main(["--quick", "--markdown", str(md)]) == 0
    rows = _table(md.read_text(), "preset")
    assert [(r[1], r[2]) for r in rows] == [("small_force", "gtol 0.0001"), ("small_force", "0.01"),
                                           ("bud", "gtol 0.0001"), ("bud", "0.01")]
    for r in rows:
        assert r[-1].startswith("yes")
        assert abs(float(r[6].split("%")[0])) < 1.0  # the 1% preset's promise, in percent


def test_extremes_settings_reads_the_extremes_reports(tmp_path, capsys):
    """benchmarks/extremes_settings.py reads the tables the extremes tool writes:
    the small force on a tense membrane converges to the same pole height
    (the clamped disc's linear response) under L-BFGS and Newton."""
    from energymin.verify import extremes

    script = load_script(BENCHMARKS / "extremes_settings.py", "extremes_settings")
    case = next(c for c in extremes.FAST if c.name == "force F=0.01 lambda=0.1")
    files = []
    for label, overrides in (("default", None), ("newton", {"solver.method": "newton"})):
        path = tmp_path / f"{label}.md"
        path.write_text("- a header line\n\n" + extremes.format_table(extremes.run_grid([case], overrides=overrides)))
        files.append(f"{label}={path}")
    assert script.main(files) == 0
    out = capsys.readouterr().out
    summary = {r[0]: r for r in _table(out, "setting")}
    assert summary["default"][1] == summary["newton"][1] == "1"
    assert "Rows whose status differs (0" in out and "pole heights more than 0.0001 apart (0)" in out
    (grid,) = _table(out, "case")[-1:]
    assert grid[0] == case.name and grid[2].startswith("converged") and grid[3].startswith("converged")


def test_stalls_counts_converged_solves(capsys):
    """benchmarks/stalls.py: one row per perturbed solve and the count of those
    that converged (the 1% bud: every solve converges, no Hessian taken)."""
    script = load_script(BENCHMARKS / "stalls.py", "stalls")
    script.main(["--count", "2", "--problem", "bud", "--accuracy", "0.01"])
    out = capsys.readouterr().out
    rows = _table(out, "k")
    assert [r[0] for r in rows] == ["0", "1"] and all(r[1] == "True" for r in rows)
    assert all(r[4] == "0" for r in rows)  # no Newton finish: the bud's L-BFGS does not stall
    assert "2 of 2 converged" in out


def test_gauss_newton_radius_conditions_the_tether(capsys):
    """benchmarks/gauss_newton_radius.py: with d H / d r the tether's
    preconditioned Hessian is far better conditioned than with the package's
    estimate (measured 155 against 1.27e4 at 100 nodes; here 40 nodes)."""
    script = load_script(BENCHMARKS / "gauss_newton_radius.py", "gauss_newton_radius")
    script.main(["--problems", "tether", "--nodes", "40", "--accuracy", "0.01"])
    out = capsys.readouterr().out
    cond = {r[2]: float(r[4]) for r in _table(out, "problem") if len(r) == 5}
    assert cond["with d H / d r"] < cond["package"] / 5
    solves = [r for r in _table(out.split("\n\n", 1)[1], "problem")]
    assert [r[2] for r in solves] == ["package", "with d H / d r"] and all(r[3] == "True" for r in solves)
