"""Parameter sweeps: local pool, Dask, resume, failures, validation, phase map."""

import json
from pathlib import Path

import numpy as np
import pytest

from energymin.output import formats
from energymin.app.cli import main
from energymin.app.run import run_scene
from energymin.scene import SceneError, with_changes
from energymin.app.sweep import RESULT_COLUMNS, load_sweep, point_folder_name

SMALL = """
name = "small"
[base]
name = "pf"
[base.membrane]
kappa_kBT = 90.0
area = 4.0e7
[base.mesh]
nodes = 40
[base.force]
value = 5.0
[base.linkers]
stiffness = 0.05
density = 1.0e-5
[grid]
"force.value" = [5.0, 10.0]
"linkers.zeta" = [0.01, 0.1]
"""

# one point that stops at 2 iterations: not converged
FAILING = SMALL + """
[[points]]
"force.value" = 10.0
"linkers.zeta" = 0.01
"solver.maxiter" = 2
"solver.gtol" = 1e-9
"""

NUMERIC = ("z_max", "phi_pole", "neck_radius", "first_overhang_t")


def _write(tmp_path, text, name="small.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _sweep(path, outdir, *extra):
    return main(["sweep", str(path), "-o", str(outdir), "--quiet", *extra])


def _table(outdir):
    return formats.read_csv_table(Path(outdir) / "sweep.csv")


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    path = _write(tmp, SMALL)
    out = tmp / "local"
    assert _sweep(path, out, "--workers", "2") == 0
    return path, out


def test_local_pool_matches_direct_runs(local_run):
    path, out = local_run
    sweep = load_sweep(path)
    assert len(sweep.points) == 4
    t = _table(out)
    assert list(t)[:2] == ["force.value", "linkers.zeta"]
    assert list(t)[2:] == list(RESULT_COLUMNS)
    assert list(t["status"]) == ["done"] * 4
    for i, p in enumerate(sweep.points):
        folder = out / p.folder
        assert (folder / "summary.json").is_file() and (folder / "profile.csv").is_file()
        assert t["folder"][i] == p.folder == point_folder_name(p.changes)
        _, direct = run_scene(with_changes(sweep.base, p.changes))
        assert t["force.value"][i] == p.changes["force.value"]
        assert bool(t["converged"][i]) is direct["converged"] is True
        assert bool(t["overhang"][i]) is direct["overhang"]
        for col in ("z_max", "phi_pole"):
            np.testing.assert_allclose(t[col][i], direct[col], rtol=1e-9)
    assert sorted(p.folder for p in sweep.points) == sorted(
        d.name for d in out.iterdir() if d.is_dir())
    assert "force.value=5.0__linkers.zeta=0.01" in t["folder"]


def _same_tables(a, b):
    assert list(a) == list(b)
    for col in a:
        if col in ("wall_time_s", "folder"):
            continue
        if a[col].dtype.kind == "f":
            np.testing.assert_allclose(a[col], b[col], rtol=1e-9, equal_nan=True)
        else:
            assert list(a[col]) == list(b[col]), col


def test_dask_scheduler_gives_the_same_table(local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    path, out = local_run
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    try:
        code = _sweep(path, tmp_path / "dask", "--scheduler", cluster.scheduler_address)
    finally:
        cluster.close()
    assert code == 0
    _same_tables(_table(out), _table(tmp_path / "dask"))


def test_resume_recomputes_only_missing_and_failed(tmp_path):
    path = _write(tmp_path, SMALL)
    out = tmp_path / "out"
    assert _sweep(path, out, "--workers", "2") == 0
    sweep = load_sweep(path)
    folders = [out / p.folder for p in sweep.points]
    before = {f.name: (f / "summary.json").stat().st_mtime_ns for f in folders}
    # interrupted: one point lost, one failed, plus a half-written leftover
    lost, failed = folders[0], folders[1]
    import shutil

    shutil.rmtree(lost)
    summ = json.loads((failed / "summary.json").read_text())
    summ["converged"] = False
    (failed / "summary.json").write_text(json.dumps(summ))
    (out / f".{folders[2].name}.tmp-deadbeef").mkdir()
    assert _sweep(path, out, "--workers", "2") == 0
    after = {f.name: (f / "summary.json").stat().st_mtime_ns for f in folders}
    for f in folders[2:]:
        assert after[f.name] == before[f.name], f"{f.name} was recomputed"
    assert (lost / "summary.json").is_file()
    assert after[failed.name] != before[failed.name]
    assert json.loads((failed / "summary.json").read_text())["converged"] is True
    t = _table(out)
    assert list(t["status"]) == ["done"] * 4
    assert not list(out.glob(".*.tmp-*"))


def test_failing_point_is_recorded_and_others_complete(tmp_path):
    path = _write(tmp_path, FAILING)
    out = tmp_path / "out"
    assert _sweep(path, out, "--workers", "2") == 1
    t = _table(out)
    assert len(t["status"]) == 5
    assert list(t["status"]).count("done") == 4
    i = list(t["status"]).index("failed")
    assert t["solver.maxiter"][i] == 2
    assert "not converged" in t["reason"][i]
    assert (out / t["folder"][i] / "summary.json").is_file()  # the ordinary writer's folder


@pytest.mark.parametrize(
    "text, key",
    [
        (SMALL.replace('"linkers.zeta"', '"linkers.zetta"'), "linkers.zetta"),
        (SMALL.replace('"linkers.zeta" = [0.01, 0.1]', '"linkers.zeta" = [0.01, -1.0]'), "linkers.zeta"),
        (SMALL + '\n[[points]]\n"forces.value" = 3.0\n', "forces"),
        (SMALL.replace('name = "small"', 'name = "small"\nbogus = 1'), "bogus"),
    ],
)
def test_bad_sweep_file_exits_2_and_writes_nothing(tmp_path, capsys, text, key):
    path = _write(tmp_path, text, "bad.toml")
    out = tmp_path / "never"
    assert _sweep(path, out) == 2
    err = capsys.readouterr().err
    assert str(path) in err and key in err
    assert not out.exists()
    with pytest.raises(SceneError):
        load_sweep(path)


def test_base_file_relative_to_sweep_file(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "pf.toml").write_text(
        '[membrane]\nkappa_kBT = 90.0\n[mesh]\nnodes = 40\n[force]\nvalue = 5.0\n')
    path = _write(tmp_path, 'base = "scenes/pf.toml"\n[grid]\n"force.value" = [1.0, 2.0]\n', "rel.toml")
    sweep = load_sweep(path)
    assert [p.folder for p in sweep.points] == ["force.value=1.0", "force.value=2.0"]
    assert sweep.name == "rel"


def test_example_sweeps_validate():
    root = Path(__file__).resolve().parents[1] / "examples" / "sweeps"
    fig4 = load_sweep(root / "fig4_zeta_ps.toml")
    assert len(fig4.points) == 9 and all(p.scene.time is not None for p in fig4.points)
    fig5 = load_sweep(root / "fig5_zeta_klin.toml")
    assert len(fig5.points) == 9


def test_plot_sweep_writes_phase_map(local_run, capsys):
    from energymin.output.plot import plot_sweep

    _, out = local_run
    png = plot_sweep(out)
    assert png == out / "phase_map.png"
    assert png.stat().st_size > 10_000
    png.unlink()
    assert main(["plot", str(out), "--x", "linkers.zeta", "--y", "force.value"]) == 0
    assert str(png) in capsys.readouterr().out and png.stat().st_size > 10_000
    with pytest.raises(ValueError):
        plot_sweep(out, x="mesh.nodes")
