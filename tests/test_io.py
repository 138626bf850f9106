import json
import math

import numpy as np
import pytest

from energymin.output import folders, formats, runs
from energymin.output.names import PROFILE_COLUMNS, TIMESERIES_COLUMNS, TIMESERIES_FILE


class Boom(RuntimeError):
    pass


def _leftovers(parent, name):
    return sorted(p.name for p in parent.iterdir() if p.name.startswith(f".{name}."))


# ----------------------------------------------------------------- atomic output dir
def test_atomic_dir_success_moves_into_place(tmp_path):
    out = tmp_path / "a" / "b" / "run"  # parents created
    with folders.atomic_output_dir(out) as tmp:
        assert tmp.parent == out.parent
        assert tmp.name.startswith(".run.tmp-")
        assert not out.exists()
        (tmp / "summary.json").write_text("{}")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "x.txt").write_text("x")
    assert out.is_dir()
    assert (out / "summary.json").read_text() == "{}"
    assert (out / "sub" / "x.txt").read_text() == "x"
    assert not tmp.exists()
    assert _leftovers(out.parent, "run") == []


def test_atomic_dir_exception_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(Boom):
        with folders.atomic_output_dir(out) as tmp:
            (tmp / "summary.json").write_text("{}")
            raise Boom("solver failed")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_atomic_dir_failed_rerun_keeps_old_run(tmp_path):
    out = tmp_path / "run"
    with folders.atomic_output_dir(out) as tmp:
        (tmp / "summary.json").write_text("old")
        (tmp / "old_only.txt").write_text("1")
    with pytest.raises(Boom):
        with folders.atomic_output_dir(out, overwrite=True) as tmp:
            (tmp / "summary.json").write_text("new")
            raise Boom
    assert (out / "summary.json").read_text() == "old"
    assert (out / "old_only.txt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_atomic_dir_rerun_replaces_old_run(tmp_path):
    out = tmp_path / "run"
    with folders.atomic_output_dir(out) as tmp:
        (tmp / "summary.json").write_text("old")
        (tmp / "old_only.txt").write_text("1")
    with folders.atomic_output_dir(out, overwrite=True) as tmp:
        (tmp / "summary.json").write_text("new")
        # the old run stays readable while the new one is being written
        assert (out / "summary.json").read_text() == "old"
    assert (out / "summary.json").read_text() == "new"
    assert not (out / "old_only.txt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_atomic_dir_refuses_a_file(tmp_path):
    out = tmp_path / "run"
    out.write_text("not a folder")
    with pytest.raises(folders.OutputError, match="not a folder"):
        with folders.atomic_output_dir(out, overwrite=True):
            pass
    assert out.read_text() == "not a folder"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


# ----------------------------------------------------------------------------- JSON
def test_json_numpy_and_nonfinite(tmp_path):
    obj = {
        "b": np.float64(1.5),
        "a": np.int64(3),
        "flag": np.bool_(True),
        "nan": float("nan"),
        "inf": np.inf,
        "arr": np.array([1.0, np.nan, -np.inf, 2.0]),
        "nested": {"t": (1, np.float32(0.5)), "none": None},
    }
    path = formats.write_json(tmp_path / "s.json", obj)
    text = path.read_text()
    assert text.startswith("{\n  ")  # indent 2
    assert text.index('"b"') < text.index('"a"')  # keys not sorted
    back = formats.read_json(path)
    assert back == {
        "b": 1.5,
        "a": 3,
        "flag": True,
        "nan": None,
        "inf": None,
        "arr": [1.0, None, None, 2.0],
        "nested": {"t": [1, 0.5], "none": None},
    }
    json.loads(text)  # strict JSON (no NaN tokens)
    assert "NaN" not in text and "Infinity" not in text


# ---------------------------------------------------------------------- profile CSV
def _profile(n=57, seed=0, phi=True):
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0, 1000, n))
    s[0] = 0.0
    cols = {
        "s": s,
        "r": np.abs(rng.normal(size=n)) * 1e3,
        "z": rng.normal(size=n) * 1e-7,
        "psi": -np.abs(rng.normal(size=n)) * np.pi,  # negative angles
        "H": rng.normal(size=n) / 3.0,
        "C": np.full(n, 0.016),
    }
    cols["r"][0] = 0.0
    cols["z"][3] = -0.0
    cols["H"][5] = 1e-300
    cols["H"][6] = np.nextafter(1.0, 2.0)
    if phi:
        cols["phi"] = rng.uniform(size=n)
    return cols


def test_profile_round_trip_exact(tmp_path):
    cols = _profile()
    path = formats.write_profile_csv(tmp_path / "profile.csv", cols)
    assert path.read_text().splitlines()[0] == "s,r,z,psi,H,C,phi"
    assert len(path.read_text().splitlines()) == 1 + len(cols["s"])
    back = formats.read_profile(path)
    assert list(back) == list(PROFILE_COLUMNS)
    for name in PROFILE_COLUMNS:
        assert back[name].dtype == float
        assert np.array_equal(back[name], cols[name]), name
        # bitwise, including the sign of -0.0
        assert back[name].tobytes() == np.asarray(cols[name], float).tobytes(), name
    assert (back["psi"] < 0).all()


def test_profile_without_phi(tmp_path):
    cols = _profile(phi=False)
    path = formats.write_profile_csv(tmp_path / "profile.csv", cols)
    lines = path.read_text().splitlines()
    assert lines[0] == "s,r,z,psi,H,C,phi"
    assert all(line.endswith(",") for line in lines[1:])  # empty phi field
    back = formats.read_profile(path)
    assert np.isnan(back["phi"]).all() and back["phi"].shape == cols["s"].shape
    for name in ("s", "r", "z", "psi", "H", "C"):
        assert np.array_equal(back[name], cols[name])


def test_profile_errors(tmp_path):
    cols = _profile()
    with pytest.raises(ValueError, match="z"):
        formats.write_profile_csv(tmp_path / "p.csv", {k: v for k, v in cols.items() if k != "z"})
    bad = dict(cols, H=cols["H"][:-1])
    with pytest.raises(ValueError, match="H"):
        formats.write_profile_csv(tmp_path / "p.csv", bad)
    (tmp_path / "q.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="q.csv"):
        formats.read_profile(tmp_path / "q.csv")


# ------------------------------------------------------------------- generic tables
def test_timeseries_round_trip(tmp_path):
    rows = [
        {"t": 0.0, "pole_height": np.float64(1.0 / 3.0), "z_max": 2.5, "phi_pole": 0.9,
         "C_pole": 0.0026, "energy": -1e-12, "overhang": False, "neck_radius": None,
         "converged": np.bool_(True), "step": 0},
        {"t": 30.0, "pole_height": 12.25, "z_max": 13.0, "phi_pole": float("nan"),
         "C_pole": 0.0125, "energy": 4.1e5, "overhang": True, "neck_radius": 41.0,
         "converged": True, "step": np.int64(1), "energy_bending": 3.5e5},
    ]
    path = formats.write_timeseries_csv(tmp_path / "timeseries.csv", rows)
    header = path.read_text().splitlines()[0].split(",")
    # the standard columns in order (absent keys empty), then the others as first seen
    assert header == list(TIMESERIES_COLUMNS) + ["energy_bending"]
    tab = formats.read_csv_table(path)
    assert list(tab) == header
    assert tab["pole_height"][0] == 1.0 / 3.0
    assert np.array_equal(tab["t"], [0.0, 30.0])
    assert tab["overhang"].dtype == bool and tab["overhang"].tolist() == [False, True]
    assert tab["converged"].tolist() == [True, True]
    assert tab["step"].dtype.kind == "i" and tab["step"].tolist() == [0, 1]
    assert math.isnan(tab["neck_radius"][0]) and tab["neck_radius"][1] == 41.0
    assert math.isnan(tab["phi_pole"][1])
    assert math.isnan(tab["energy_bending"][0]) and tab["energy_bending"][1] == 3.5e5
    assert np.isnan(tab["iterations"]).all()  # a standard column no row has: empty


def test_timeseries_columns_are_what_a_kinetics_run_writes(tmp_path):
    """timeseries.csv of a real (short) kinetics run: TIMESERIES_COLUMNS, then one
    energy_<term> column per modelled term, each agreeing with the run's summary."""
    from energymin.app.simulate import run_kinetics
    from energymin.scene import scene_from_dict

    scene = scene_from_dict({
        "name": "columns",
        "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6},
        "mesh": {"nodes": 30},
        "force": {"value": 5.0},
        "linkers": {"stiffness": 0.1, "density": 1e-5, "zeta": 0.1},
        "time": {"duration": 4.0, "step": 2.0},
    })
    run, summary = run_kinetics(scene, tmp_path / "out", progress=False)
    assert run.ok
    path = tmp_path / "out" / TIMESERIES_FILE
    header = path.read_text().splitlines()[0].split(",")
    terms = [k for k in summary["energy"] if k != "total"]
    assert set(terms) == {"bending", "tension", "force", "linkers"}
    assert header == list(TIMESERIES_COLUMNS) + [f"energy_{k}" for k in terms]
    tab = formats.read_csv_table(path)
    assert tab["step"].tolist() == [0, 1, 2] and tab["t"].tolist() == [0.0, 2.0, 4.0]
    last = {k: tab[k][-1] for k in header}
    assert last["pole_height"] == summary["pole_height"] and last["z_max"] == summary["z_max"]
    assert last["energy"] == summary["energy"]["total"]
    for k in terms:
        assert last[f"energy_{k}"] == summary["energy"][k]


def test_csv_table_strings_and_columns(tmp_path):
    rows = [{"scene": "tether, long", "F": 1.0}, {"scene": "bud", "F": 2.0, "x": 3}]
    path = formats.write_csv_table(tmp_path / "sweep.csv", rows)
    tab = formats.read_csv_table(path)
    assert tab["scene"].tolist() == ["tether, long", "bud"]
    assert np.isnan(tab["x"][0]) and tab["x"][1] == 3.0
    with pytest.raises(ValueError, match="x"):
        formats.write_csv_table(tmp_path / "s2.csv", rows, columns=["scene", "F"])


# ------------------------------------------------------------------------- read_run
def test_read_run(tmp_path):
    out = tmp_path / "run"
    with folders.atomic_output_dir(out) as tmp:
        formats.write_json(tmp / "summary.json", {"converged": True, "scene": {"name": "cap"}})
        formats.write_profile_csv(tmp / "profile.csv", _profile())
    run = runs.read_run(out)
    assert run.converged is True and run.name == "cap" and run.scene == {"name": "cap"}
    assert np.array_equal(run.profile["s"], _profile()["s"])
    assert run.timeseries is None


def test_read_run_errors_name_the_folder(tmp_path):
    missing = tmp_path / "no_such_run"
    with pytest.raises(FileNotFoundError, match="no_such_run"):
        runs.read_run(missing)
    empty = tmp_path / "not_a_run"
    empty.mkdir()
    (empty / "summary.json").write_text("{}")
    with pytest.raises(FileNotFoundError, match="not_a_run.*profile.csv"):
        runs.read_run(empty)
