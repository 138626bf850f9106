"""Smoke run of benchmarks/discretisation_study.py at tiny sizes.

The full study (docs/discretisation.md) takes minutes; here each of its
functions runs on a few small grids, and the physics it measures is asserted
at a level those grids can show: second-order geometry, a pole height that
converges under a point force while H at the pole does not, adaptive nodes
beating uniform ones on a bud, the preconditioner lowering the condition
number, the Gauss-Newton preconditioner solving a linker-confined small force
in a few iterations, node coordinates being ill-conditioned.
"""

import numpy as np
import pytest

from conftest import BENCHMARKS, load_script

STUDY = BENCHMARKS / "discretisation_study.py"


@pytest.fixture(scope="module")
def study():
    return load_script(STUDY, "discretisation_study")


def test_fit_order_and_markdown(study):
    ns = [10, 20, 40]
    assert study.fit_order(ns, [1.0 / n**2 for n in ns]) == pytest.approx(2.0)
    table = study.markdown([{"a": 1.0, "b": "x"}, {"a": 2.0, "b": None}], ["a", "b"], {"a": ".1f"})
    lines = table.splitlines()
    assert len(lines) == 4 and lines[2] == "| 1.0 | x |" and lines[3] == "| 2.0 | - |"


def test_sphere_catenoid_cylinder(study):
    ns = (16, 32, 64, 128)
    rows, orders = study.sphere_study(ns)
    assert len(rows) == 3 * len(ns)
    for sp in ("uniform", "graded", "smooth"):
        assert np.isfinite(list(orders[sp].values())).all()
        assert orders[sp]["energy_error"] >= 1.9, orders
        assert orders[sp]["pole_H_error"] >= 1.9, orders
    assert orders["uniform"]["max_H_error"] >= 1.9
    # the package's graded spacing keeps a neighbour ratio up to 1.3 at its
    # core edge: H there is only first order (the energy is not affected)
    assert 0.8 <= orders["graded"]["max_H_error"] < 1.9
    c_rows, c_orders = study.catenoid_study(ns)
    assert len(c_rows) == len(ns)
    assert c_orders["max_Hc"] >= 1.9 and c_orders["energy"] >= 3.8
    cyl = study.cylinder_study()
    assert cyl["energy_relative_error"] < 1e-13 and cyl["H_error"] < 1e-13


def test_point_force_pole(study):
    rows, orders, info = study.point_force_study(nodes=(40, 80), ref_nodes=160)
    assert len(rows) == 4
    assert all(np.isfinite(v) for d in orders.values() for v in d.values())
    for dist in ("uniform", "adaptive"):
        sub = [r for r in rows if r["distribution"] == dist]
        assert sub[1]["z_error"] < sub[0]["z_error"]  # the pole height converges
        assert sub[1]["H_pole"] > sub[0]["H_pole"] > 0  # H at the pole keeps growing
        assert orders[dist]["z_error"] > 1.0
    # near-flat response: the linear theory on the clamped disc holds to < 0.1 %
    assert info["z_ref"] == pytest.approx(info["linear_theory"], rel=1e-3)


def test_node_distribution_tables(study):
    t_rows, t_orders, t_info = study.tether_study(nodes=(40, 80), ref_nodes=160)
    assert len(t_rows) == 4 and set(t_orders) == {"uniform", "adaptive"}
    assert all(np.isfinite(v) for d in t_orders.values() for v in d.values())
    # within 1 % of the closed forms of an infinite tube already
    assert t_info["R_ref"] == pytest.approx(t_info["R0"], rel=1e-2)
    assert t_info["f_ref"] == pytest.approx(t_info["f0"], rel=1e-2)
    b_rows, b_orders, _ = study.bud_study(nodes=(40, 80), ref_nodes=160, check_nodes=160)
    assert len(b_rows) == 4
    assert all(np.isfinite(v) for d in b_orders.values() for v in d.values())
    by = {(r["distribution"], r["nodes"]): r for r in b_rows}
    # the main justification: adaptive nodes are several times more accurate on a bud
    assert by[("adaptive", 80)]["z_error"] < 0.5 * by[("uniform", 80)]["z_error"]
    assert by[("adaptive", 80)]["bending_error"] < 0.5 * by[("uniform", 80)]["bending_error"]


def test_coat_variants(study):
    rows, orders, refs = study.coat_study(nodes=(60, 120), ref_nodes=160, widths=(None,))
    assert len(rows) == 2 * 3 and len(refs) == 1
    assert all(np.isfinite(v) for d in orders.values() for v in d.values())
    by = {(r["variant"], r["nodes"]): r for r in rows}
    # integrating (H - C)^2 exactly (the package's form before cc8fb32) pays the
    # variance of C inside each cell; the package's cell average does not
    integ = by[("integrated", 120)]
    assert integ["variance_penalty"] > 0
    assert by[("averaged", 120)]["total_error"] < integ["total_error"]
    assert by[("point", 120)]["total_error"] < integ["total_error"]


def test_conditioning_and_unknowns(study):
    rows, spectra = study.conditioning_study(nodes=40, scenes=("point force",), distributions=("adaptive",))
    assert len(rows) == 1 and len(spectra) == 1
    r = rows[0]
    assert r["lambda_min"] > 0  # a minimum
    assert r["cond_pre"] < r["cond_raw"]
    assert r["ok_pre"] and r["iter_pre"] <= r["iter_raw"]
    info = study.unknowns_study(nodes=40, maxiter=100)
    assert info["angle_converged"]
    assert info["node_negative_eigenvalues"] > 0  # tangential sliding: not even a minimum
    assert info["node_cond"] > 1e3 * info["angle_cond_raw"]
    assert info["node_z_error"] > 100 * info["angle_z_error"]


def test_gauss_newton_preconditioner(study):
    """On a linker-confined small force (dense coupling of all the angles) the
    package's Gauss-Newton preconditioner converges in a Newton-like step; the
    diagonal one needs hundreds of iterations."""
    (row,) = study.preconditioner_study(nodes=40, runs=(("confined force", 1e-6),))
    assert row["kind_gn"] == "gauss-newton"
    assert row["ok_gn"] and row["ok_diag"]
    assert row["iter_gn"] <= 5 and row["iter_diag"] > 20 * row["iter_gn"]
    assert abs(row["dE_gn"]) < 1e-9 and abs(row["dE_diag"]) < 1e-9


def test_tether_tension_in_a_finite_patch(study):
    """The fixed-area patch balances the meridional stress at its clamped edge:
    the tube's tension is lambda0 + kappa c1(S)^2 / 4, not lambda0 (a 1e7 nm^2
    patch puts the tube 0.5 % inside R0)."""
    (row,) = study.edge_stress_study(areas=(1.0e7,), nodes=100, height=6000.0)
    assert row["R_spread"] < 1e-2  # a clean cylinder in the middle of the tether
    assert row["R_over_R0_m1"] < -3e-3 and row["F_over_f0_m1"] > 3e-3
    assert row["sigma_over_lambda0_m1"] == pytest.approx(row["edge_stress_over_lambda0"], rel=0.15)
    # The seed's edge condition lambda(S) = lambda0 on the same patch: the tube's
    # tension is lambda0 (measured R/R0 - 1 = -2.2e-8 at 100 nodes).
    (paper,) = study.edge_stress_study(areas=(1.0e7,), nodes=100, height=6000.0, edge="paper")
    assert paper["R_spread"] < 1e-2
    assert abs(paper["R_over_R0_m1"]) < 1e-4 and abs(paper["F_over_f0_m1"]) < 3e-3


# ------------------------------------------------------------------ benchmarks/accuracy_study.py
ACCURACY = BENCHMARKS / "accuracy_study.py"


@pytest.fixture(scope="module")
def accuracy_study():
    return load_script(ACCURACY, "accuracy_study")


def _row(nodes, t, err, label="default", converged=True):
    return {"problem": "p", "nodes": nodes, "median_s": t, "errors": {"q": err}, "label": label,
            "converged": converged}


def test_accuracy_study_order_pareto_cheapest(accuracy_study):
    rows = [_row(n, 0.01 * n, 3.0 / n**2) for n in (50, 100, 200, 400)]
    assert accuracy_study.order(rows)["q"] == pytest.approx(2.0)
    slow_bad = _row(100, 10.0, 1e-2, "slow")
    front = accuracy_study.pareto(rows + [slow_bad])
    assert slow_bad not in front and [r["nodes"] for r in front] == [50, 100, 200, 400]
    # cheapest within 1e-4: 3/n^2 < 1e-4 needs n > 173, so 200 nodes
    assert accuracy_study.cheapest(rows, 1e-4)["nodes"] == 200
    assert accuracy_study.cheapest([_row(400, 1.0, 1e-6, converged=False)], 1e-3) is None


# The study's figures, drawn from its data (rows.json) without solving (issue 13).


def _looks(ax):
    """(series id, colour, marker, fill) of every data line of an axes (lines carry their series in gid)."""
    from matplotlib.colors import to_rgba

    return [(ln.get_gid(), to_rgba(ln.get_color()), ln.get_marker(), ln.get_fillstyle())
            for ln in ax.get_lines() if ln.get_gid() and "|" in ln.get_gid()]


def _assert_distinct_looks(fig):
    """No two series share colour and marker (shape and fill), in any panel or across the figure."""
    series = {}
    for ax in fig.axes:
        looks = _looks(ax)
        assert len({look[1:] for look in looks}) == len(looks), [look[0] for look in looks]
        for gid, *look in looks:
            series.setdefault(tuple(look), set()).add(gid)
    return series


def _assert_legend_outside(fig):
    """One figure legend, outside every panel (tick labels and titles included); no legend on a panel."""
    renderer = fig.canvas.get_renderer()
    fig.canvas.draw()
    assert len(fig.legends) == 1 and all(ax.get_legend() is None for ax in fig.axes)
    box = fig.legends[0].get_window_extent(renderer)
    fig_box = fig.bbox
    assert box.x0 >= fig_box.x0 - 1 and box.x1 <= fig_box.x1 + 1 and box.y0 >= fig_box.y0 - 1
    for ax in fig.axes:
        assert not box.overlaps(ax.get_tightbbox(renderer)), ax.get_title()


def _synthetic_resolution_rows():
    """Rows shaped like the full study's resolution run (every problem, quantity and both settings), for the
    looks only: errors 1/N^2, times 1e-3 N."""
    from energymin.verify.reference_problems import PROBLEMS

    rows = []
    for name, prob in PROBLEMS.items():
        for label in (("default", "gtol=0.0001") if prob.solves else ("default",)):
            for n in (50, 100, 200):
                rows.append({"problem": name, "label": label, "nodes": n, "median_s": 1e-3 * n,
                             "iterations": 10 if prob.solves else 0, "evaluations": 12 if prob.solves else 0,
                             "converged": True, "errors": {q: 1.0 / n**2 for q in prob.labels}})
    return rows


def test_accuracy_study_full_size_figures_have_distinct_looks(accuracy_study):
    rows = _synthetic_resolution_rows()
    n_error_series = sum(len(r["errors"]) for r in rows if r["nodes"] == 50)
    assert n_error_series == 18  # the 18 series of issue 13
    fig = accuracy_study.plot_resolution(rows)
    series = _assert_distinct_looks(fig)
    # the same series looks the same in every panel, and two series never share a look
    assert all(len(gids) == 1 for gids in series.values()), [g for g in series.values() if len(g) > 1]
    ids = {gid for gids in series.values() for gid in gids}
    assert sum(1 for gid in ids if gid.split("|")[1] != "runs") == n_error_series
    _assert_legend_outside(fig)
    # the settings figure: one panel per problem, the seven settings of the study told apart in each
    set_rows = [dict(r, label=accuracy_study.bench.settings_label(st), settings=st)
                for st in accuracy_study.SETTINGS
                for r in rows if r["problem"] in accuracy_study.SOLVING and r["label"] == "default"]
    fig = accuracy_study.plot_settings(set_rows)
    _assert_distinct_looks(fig)
    for ax in fig.axes:
        assert len(_looks(ax)) == len(accuracy_study.SETTINGS)
    _assert_legend_outside(fig)


@pytest.fixture(scope="module")
def tiny_rows_json(accuracy_study, tmp_path_factory):
    """A rows.json of a tiny study: the small force (closed form) and the sphere at 30 and 60 nodes."""
    bench = accuracy_study.bench
    res = bench.run_bench(("small_force", "sphere"), (30, 60), 1, progress=None,
                          settings=({}, {"solver.gtol": 1e-4}))
    sets = bench.run_bench(("small_force",), (30, 60), 1, progress=None, settings=accuracy_study.SETTINGS)
    folder = tmp_path_factory.mktemp("accuracy_rows")
    path = folder / "rows.json"
    import json

    facts = {"date": "2026-12-16 18:00:00 UTC", "load average (1, 5, 15 min) at start": "6.10, 5.00, 4.00"}
    path.write_text(json.dumps({"command": "test", "facts": facts, "resolution": res, "settings": sets}, default=str))
    return path


def test_accuracy_study_replot_draws_from_the_data_without_solving(accuracy_study, tiny_rows_json, monkeypatch):
    from matplotlib.image import imread

    def no_solving(*args, **kwargs):
        raise AssertionError("--replot solved")

    monkeypatch.setattr(accuracy_study.bench, "run_bench", no_solving)
    out = tiny_rows_json.parent / "replotted"
    accuracy_study.main(["--replot", str(tiny_rows_json), "--figures", str(out)])
    assert sorted(p.name for p in out.iterdir()) == ["resolution.png", "settings.png"]
    for name in ("resolution.png", "settings.png"):
        image = imread(out / name)
        assert image.ndim == 3 and min(image.shape[:2]) > 500 and image.std() > 0  # a drawn picture
    data = accuracy_study.load_rows(tiny_rows_json)
    for fig in (accuracy_study.plot_resolution(data["resolution"]), accuracy_study.plot_settings(data["settings"])):
        _assert_distinct_looks(fig)
        _assert_legend_outside(fig)
        for ax in fig.axes:  # log scales throughout, the x axes with symbol and unit
            assert ax.get_xscale() == ax.get_yscale() == "log"
            assert "$N$" in ax.get_xlabel() or ax.get_xlabel() == "median wall time $t$ (s)"
        assert "|q/q_\\mathrm{ref} - 1|" in fig.axes[0].get_ylabel()
    # when and under which load the times were measured, on the figure
    note = accuracy_study.provenance(data["facts"])
    assert "2026-12-16 18:00:00 UTC" in note and "6.10, 5.00, 4.00 at the start" in note
    # the error panel: the small force at both settings and the sphere
    res = accuracy_study.plot_resolution(data["resolution"], note)
    assert res.get_supxlabel() == note
    drawn = {look[0] for look in _looks(res.axes[0])}
    assert drawn == {"small_force|pole_height|default", "small_force|pole_height|gtol=0.0001", "sphere|energy|default"}


def test_accuracy_study_bad_rows_json_leaves_figures_untouched(accuracy_study, tiny_rows_json, tmp_path):
    good = tmp_path / "figs"
    accuracy_study.main(["--replot", str(tiny_rows_json), "--figures", str(good)])
    before = {p.name: p.read_bytes() for p in good.iterdir()}
    bad = tmp_path / "rows.json"
    bad.write_text('{"resolution": [{"problem": "tether"}], "settings": []}')
    with pytest.raises(SystemExit, match=r"rows\.json: resolution\[0\] lacks nodes"):
        accuracy_study.main(["--replot", str(bad), "--figures", str(good)])
    bad.write_text("{not json")
    with pytest.raises(SystemExit, match=r"rows\.json: not a readable JSON file"):
        accuracy_study.main(["--replot", str(bad), "--figures", str(good)])
    with pytest.raises(SystemExit, match=r"missing\.json: no such file"):
        accuracy_study.main(["--replot", str(tmp_path / "missing.json"), "--figures", str(good)])
    assert {p.name: p.read_bytes() for p in good.iterdir()} == before  # nothing replaced, no temporary left
