"""The public face, ``import energymin``: its quick start, its names, results as plain
values and frames, the kinetics and sweeps without folder bookkeeping, a cold start
that loads neither scipy nor matplotlib, and docs/api.md kept current."""

import gc
import importlib.util
import json
import os
import re
import subprocess
import sys
import tempfile

import numpy
import pytest

import energymin
from energymin.app.run import write_run
from energymin.output import formats
from energymin.output.names import PROFILE_FILE, TIMESERIES_FILE
from energymin.scene import accuracy
from energymin.solvers.edge import EDGE_TOL

from conftest import ROOT, load_script

TETHER = ROOT / "examples" / "tether" / "tether.toml"
BUD = ROOT / "examples" / "bud" / "bud.toml"
#: The 1% preset's bound on every reference problem, the tether force included
#: (docs/accuracy.md, "The --accuracy presets"; energymin.scene.accuracy).
PRESET = 0.01
PROFILE_COLUMNS = ("s", "r", "z", "psi", "H", "C", "phi")
#: pandas is an optional extra (part of the test extra); without it the frame checks are skipped.
HAVE_PANDAS = importlib.util.find_spec("pandas") is not None


def _quick_start():
    """The code lines of the quick start in the package docstring."""
    doc = energymin.__doc__
    block = doc.split("::\n\n", 1)[1].split("\n\n", 1)[0]
    return "\n".join(line[4:] for line in block.splitlines())


def _low_resolution(load):
    """``load_scene`` with the 1% preset applied (100 nodes, gtol 1e-4)."""
    return lambda path: accuracy.apply(load(path), PRESET)


@pytest.fixture(scope="module")
def tether():
    """The quick start's tether at the 1% preset: (scene, equilibrium)."""
    scene = accuracy.apply(energymin.load_scene(TETHER), PRESET)
    return scene, energymin.solve(scene)


def test_quick_start_holds_the_tether_at_its_closed_form_force(monkeypatch, capsys):
    code = _quick_start()
    assert code.startswith("import energymin") and len(code.splitlines()) == 5
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(energymin, "load_scene", _low_resolution(energymin.load_scene))
    exec(compile(code, "energymin quick start", "exec"), {})
    converged, force, f0 = capsys.readouterr().out.split()
    assert converged == "True"
    # f0 = 2 pi sqrt(kappa lambda0) = 12.09 pN for kappa 370.26 pN nm, lambda0 0.01 pN/nm
    assert float(f0) == pytest.approx(2 * numpy.pi * numpy.sqrt(370.26 * 0.01), rel=1e-12)
    assert abs(float(force) / float(f0) - 1.0) < PRESET


def test_every_public_name_resolves_and_has_a_docstring():
    assert re.fullmatch(r"\d+\.\d+\.\d+", energymin.__version__)
    for name in energymin.__all__:
        if name == "__version__":
            continue
        obj = getattr(energymin, name)
        doc = obj.__doc__  # its own, not one inherited from a base class
        assert doc and len(doc.split()) >= 4, f"energymin.{name} has no docstring"
        assert name in dir(energymin)
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        energymin.no_such_name


COLD = """
import json, runpy, sys
heavy = ("numpy", "scipy", "matplotlib", "autograd", "trimesh", "pandas")
loaded = lambda: sorted({m.split(".")[0] for m in sys.modules} & set(heavy))
import energymin
after_import = loaded()
sys.argv = ["energymin", "check", sys.argv[1]]
try:
    runpy.run_module("energymin", run_name="__main__")
except SystemExit as exc:
    code = exc.code
print(json.dumps({"import": after_import, "check": loaded(), "code": code}))
"""


def test_a_cold_start_loads_neither_scipy_nor_matplotlib():
    """``import energymin`` loads no numpy; ``energymin check`` loads numpy only."""
    proc = subprocess.run([sys.executable, "-c", COLD, str(TETHER)], cwd=ROOT, capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["code"] == 0
    assert report["import"] == []
    assert report["check"] == ["numpy"]


#: Runs ``energymin ARGS`` (or, with ``solve`` first, the quick start's solve) as a new
#: process does and prints its exit code and the heavy packages it loaded.
LOADED = """
import contextlib, io, json, runpy, sys
heavy = ("scipy", "autograd", "matplotlib", "trimesh", "meshio", "pandas", "dask")
code = None
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    if sys.argv[1] == "solve":
        import energymin
        from energymin.scene import accuracy
        eq = energymin.solve(accuracy.apply(energymin.load_scene(sys.argv[2]), 0.01))
        eq.to_dict()
        code = 0 if eq.converged else 1
    else:
        sys.argv = ["energymin", *sys.argv[1:]]
        try:
            runpy.run_module("energymin", run_name="__main__")
        except SystemExit as exc:
            code = exc.code
print(json.dumps({"code": code, "loaded": sorted({m.split(".")[0] for m in sys.modules} & set(heavy))}))
"""


def _loaded(*args):
    proc = subprocess.run([sys.executable, "-c", LOADED, *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    return report["code"], set(report["loaded"])


def test_each_command_loads_only_the_heavy_packages_it_uses(tether, tmp_path):
    """trimesh and meshio only where meshes are written; scipy and autograd only where a profile is solved or measured."""
    folder = tmp_path / "run"
    write_run(tether[1], folder)
    bad = tmp_path / "bad.toml"
    bad.write_text(TETHER.read_text().replace("kappa = 370.26", "kappa = -1.0"))
    code, loaded = _loaded("solve", TETHER)  # the quick start: a solve, no files
    assert code == 0 and not loaded & {"trimesh", "meshio", "matplotlib", "pandas", "dask"}
    # a scene or an output folder refused (exit 2) before the solver and the writers load
    assert _loaded("run", bad, "-o", tmp_path / "out") == (2, set())
    assert _loaded("run", TETHER, "-o", TETHER / "out") == (2, set())  # a parent that is a file
    code, loaded = _loaded("plot", folder)  # figures from files: matplotlib only
    assert code == 0 and loaded == {"matplotlib"}
    code, loaded = _loaded("compare", folder, folder)  # energies of profiles: no meshes
    assert code == 0 and not loaded & {"trimesh", "meshio"}


#: ``energymin run ARGS`` as a new process runs it, with the collector's state recorded at the solve.
COLLECTOR = """
import gc, json, runpy, sys
import energymin.app.run as run_module
seen = {}
solve = run_module.solve
def watched(*args, **kwargs):
    seen.update(enabled=gc.isenabled(), frozen=gc.get_freeze_count(), scanned=len(gc.get_objects()))
    return solve(*args, **kwargs)
run_module.solve = watched
sys.argv = ["energymin", "run", *sys.argv[1:]]
try:
    runpy.run_module("energymin", run_name="__main__")
except SystemExit as exc:
    seen["code"] = exc.code
print(json.dumps(seen))
"""


def test_the_command_line_process_solves_with_its_modules_frozen_and_writes_the_same_files(tmp_path):
    """energymin.app.collector: in a process of its own a run solves with the collector on, the objects
    of the modules it imported out of the collector's scans, and writes the files main() writes in-process."""
    from energymin.app import cli

    args = [TETHER, "--accuracy", "0.01", "--quiet", "-o"]
    proc = subprocess.run([sys.executable, "-c", COLLECTOR, *map(str, args), str(tmp_path / "process")], cwd=ROOT,
                          capture_output=True, text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    seen = json.loads(proc.stdout.strip().splitlines()[-1])
    assert seen["code"] == 0 and seen["enabled"]
    assert seen["frozen"] > 10 * seen["scanned"]  # numpy, scipy, autograd, trimesh, energymin: tens of thousands
    frozen_before = gc.get_freeze_count()
    assert cli.main(["run", *map(str, args), str(tmp_path / "in_process")]) == 0
    assert gc.isenabled() and gc.get_freeze_count() == frozen_before  # main() called from Python freezes nothing
    for name in ("profile.csv", "shape.ply", "shape.glb", "shape.vtk"):
        assert (tmp_path / "process" / name).read_bytes() == (tmp_path / "in_process" / name).read_bytes(), name
    summaries = [json.loads((tmp_path / where / "summary.json").read_text()) for where in ("process", "in_process")]
    for summary in summaries:
        assert summary.pop("wall_time_s") > 0
    assert summaries[0] == summaries[1]


def test_equilibrium_to_dict_carries_its_numbers_through_json(tether):
    scene, eq = tether
    d = eq.to_dict()
    back = json.loads(json.dumps(d, allow_nan=False))
    assert back == d  # plain values only, floats bit for bit
    p = eq.profile
    for name, values in (("s", p.s), ("r", p.r), ("z", p.z), ("psi", p.psi_node), ("H", p.H), ("C", eq.C)):
        numpy.testing.assert_array_equal(back["profile"][name], values)
    assert back["profile"]["phi"] is None and eq.phi is None
    assert back["energy"] == eq.energy and back["pole_force"] == eq.pole_force
    assert back["converged"] is eq.converged and back["nodes"] == p.r.size == eq.nodes
    assert back["pole_height"] == p.z[0] == back["profile"]["z"][0]
    # the profile in the dict is the shape: its revolved polyline (conical
    # frustums) holds the patch area, and its pole sits at the prescribed height
    r, z = (numpy.array(back["profile"][k]) for k in ("r", "z"))
    area = numpy.sum(numpy.pi * (r[:-1] + r[1:]) * numpy.hypot(numpy.diff(r), numpy.diff(z)))
    assert area == pytest.approx(p.area, rel=1e-12)
    # to the edge root find's tolerance (EdgeRadius.tolerance: gtol times the
    # excess area at the 1% preset, 4e-6 of the area here)
    assert abs(area - scene.membrane.area) <= max(EDGE_TOL * scene.membrane.area,
                                                  scene.solver.gtol * p.excess_area)
    assert z[0] == pytest.approx(scene.pole.height, rel=1e-4)
    # the scene it carries is the scene solved
    assert energymin.scene_from_dict(back["scene"]) == scene


def test_equilibrium_to_frame_is_profile_csv(tether, tmp_path):
    pytest.importorskip("pandas")
    _, eq = tether
    write_run(eq, tmp_path / "out")  # the command line's writer
    written = formats.read_profile(tmp_path / "out" / PROFILE_FILE)
    frame = eq.to_frame()
    assert tuple(frame.columns) == PROFILE_COLUMNS
    for name in PROFILE_COLUMNS:
        numpy.testing.assert_array_equal(frame[name].to_numpy(), written[name])


def test_to_frame_without_pandas_names_the_extra(tether, monkeypatch):
    _, eq = tether
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now fails
    with pytest.raises(ImportError, match=re.escape("pip install 'energymin[pandas]'")):
        eq.to_frame()
    assert eq.to_dict()["pole_force"] == eq.pole_force  # to_dict needs no pandas


KINETICS = {
    "name": "kinetics",
    "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6},
    "mesh": {"nodes": 40},
    "force": {"value": 5.0},
    "linkers": {"stiffness": 0.1, "density": 1e-5, "zeta": 0.1},
    "time": {"duration": 4.0, "step": 2.0},
}


def test_simulate_needs_no_work_folder_and_its_frame_is_timeseries_csv(tmp_path, monkeypatch):
    scene = energymin.scene_from_dict(KINETICS)
    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    run = energymin.simulate(scene, progress=False)
    assert run.ok and run.stop_reason == "completed" and len(run.state.rows) == 3
    assert list(temp.iterdir()) == []  # the temporary work folder is gone
    d = run.to_dict()
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    assert d["timeseries"]["step"] == [0, 1, 2] and d["timeseries"]["t"] == [0.0, 2.0, 4.0]
    assert d["final"]["pole_height"] == run.final.pole_height == d["timeseries"]["pole_height"][-1]
    # the same scene through the command line's writer: the same time series, to the bit
    energymin.run_kinetics(scene, tmp_path / "out", progress=False)
    written = formats.read_csv_table(tmp_path / "out" / TIMESERIES_FILE)
    for name in ("t", "pole_height", "z_max", "phi_pole", "energy"):
        numpy.testing.assert_array_equal(d["timeseries"][name], written[name])
    # the events: the keys and values of summary.json's, nulls included
    assert d["events"] == json.loads((tmp_path / "out" / "summary.json").read_text())["events"]
    assert len(repr(run)) < 200 and len(repr(run.final)) < 200  # a notebook shows one line
    # under a constant pull the linkers at the pole let go and the pole rises
    assert numpy.all(numpy.diff(d["timeseries"]["phi_pole"]) < 0)
    assert numpy.all(numpy.diff(d["timeseries"]["pole_height"]) > 0)
    if HAVE_PANDAS:
        frame = run.to_frame()
        assert list(frame["step"]) == [0, 1, 2]
        numpy.testing.assert_array_equal(frame["z_max"].to_numpy(), written["z_max"])


def test_simulate_refuses_what_it_cannot_run():
    static = energymin.load_scene(BUD)
    with pytest.raises(ValueError, match=r"no \[time\] table"):
        energymin.simulate(static)
    with pytest.raises(ValueError, match="needs workdir"):
        energymin.simulate(energymin.scene_from_dict(KINETICS), resume=True)


def test_bvp_result_to_dict_and_frame():
    scene = energymin.with_changes(energymin.load_scene(BUD), {"mesh.nodes": 60})
    res = energymin.solve_bvp(scene)
    d = res.to_dict()
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    assert d["converged"] is True and d["nodes"] == res.r.size
    for name in PROFILE_COLUMNS[:-1]:
        numpy.testing.assert_array_equal(d["profile"][name], getattr(res, name))
    # the seed's edge condition: the tension at the edge is the reservoir's lambda0
    assert d["edge_condition"] == "paper"
    assert d["edge_tension"] == pytest.approx(scene.membrane.tension, rel=1e-6)
    assert d["energy"]["total"] == pytest.approx(sum(v for k, v in d["energy"].items() if k != "total"), rel=1e-12)
    if HAVE_PANDAS:
        frame = res.to_frame()
        assert tuple(frame.columns) == PROFILE_COLUMNS and len(frame) == res.r.size
        numpy.testing.assert_array_equal(frame["z"].to_numpy(), res.z)


SWEEP = """
name = "pull"
[base]
name = "pull"
[base.membrane]
kappa_kBT = 90.0
tension = 0.001
area = 4.0e6
[base.mesh]
nodes = 40
[grid]
"force.value" = [1.0, 2.0]
"""


def test_sweep_from_a_file_or_a_sweep(tmp_path):
    path = tmp_path / "pull.toml"
    path.write_text(SWEEP)
    out = tmp_path / "pull"
    rows = energymin.sweep(path, out, workers=1, progress=False)
    assert [r["status"] for r in rows] == ["done", "done"]
    assert [r["force.value"] for r in rows] == [1.0, 2.0]
    sweep = energymin.load_sweep(path)
    for row, point in zip(rows, sweep.points):
        direct = energymin.solve(point.scene)
        assert row["z_max"] == pytest.approx(direct.z_max, rel=1e-9)
    assert rows[1]["z_max"] > rows[0]["z_max"] > 0  # a harder pull lifts the pole higher
    # a Sweep already read continues the same folder: nothing left to run
    said = []
    again = energymin.sweep(sweep, out, workers=1, progress=False, say=said.append)
    assert [r["z_max"] for r in again] == [r["z_max"] for r in rows]
    assert any("2 already done, 0 to run" in s for s in said)
    with pytest.raises(energymin.SceneError, match="sweep file not found"):
        energymin.sweep(tmp_path / "missing.toml", tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_docs_api_md_is_what_make_api_writes_now():
    make_api = load_script(ROOT / "docs" / "make_api.py", name="make_api")
    current = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    assert current == make_api.render(), "docs/api.md is out of date: run python docs/make_api.py"
    for name in energymin.__all__[1:]:
        assert f"### `energymin.{name}`" in current


def test_docs_architecture_md_names_every_module_as_make_api_writes_it():
    make_api = load_script(ROOT / "docs" / "make_api.py", name="make_api_modules")
    current = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    assert current == make_api.render_architecture(), "docs/architecture.md is out of date: run python docs/make_api.py"
    for path in (ROOT / "energymin").rglob("*.py"):
        assert f"`{path.relative_to(ROOT / 'energymin').as_posix()}`" in current


def test_make_api_refuses_a_public_name_in_no_group(monkeypatch):
    make_api = load_script(ROOT / "docs" / "make_api.py", name="make_api_groups")
    groups = tuple((h, tuple(n for n in names if n != "sweep")) for h, names in make_api.GROUPS)
    monkeypatch.setattr(make_api, "GROUPS", groups)
    with pytest.raises(ValueError, match="not in a group: sweep"):
        make_api.render()
