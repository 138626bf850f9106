"""A kinetics run's files as other tools read them: result.npz as (saved shapes, nodes)
arrays with a loader, the VTU + PVD series through meshio, shape.vtk through meshio."""

import numpy
import pytest

from energymin.app.simulate import simulate
from energymin.output import folders
from energymin.output.run_writer import result_arrays, write_kinetics_run
from energymin.output.runs import read_run, read_shapes
from energymin.output.series import read_series
from energymin.scene import scene_from_dict

meshio = pytest.importorskip("meshio")

SCENE = {
    "name": "k", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
    "mesh": {"nodes": 30}, "curvature": {"value": 0.004, "area": 50265.0},
    "linkers": {"stiffness": 0.05, "density": 1e-5, "zeta": 0.1},
    "time": {"duration": 60.0, "step": 20.0, "save_every": 1},
}


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("kinetics")
    run = simulate(scene_from_dict(SCENE), tmp / "work", progress=False)
    write_kinetics_run(run, tmp / "out")
    return tmp / "out", run


def test_result_npz_arrays_hold_each_saved_shape(run_folder):
    out, run = run_folder
    shapes = read_shapes(out)
    saved = run.state.shapes
    assert len(shapes) == len(saved) >= 2
    assert shapes["r"].shape == (len(saved), int(shapes.nodes.max()))
    for k, s in enumerate(saved):
        got = shapes.shape(k)
        assert got["t"] == s["t"]
        for col in ("s", "r", "z", "phi"):
            assert numpy.array_equal(got[col], s[col])
    # the last saved shape is the final profile written to profile.csv
    final = read_run(out).profile
    assert numpy.allclose(shapes.shape(len(saved) - 1)["z"], final["z"], rtol=1e-12)


def test_shapes_of_different_node_counts_pad_with_nan_and_format_1_still_reads(tmp_path):
    a = {c: numpy.linspace(0, 1, 5) for c in ("s", "r", "z", "psi", "H", "C", "phi")}
    b = {c: numpy.linspace(0, 2, 8) for c in ("s", "r", "z", "psi", "H", "C", "phi")}
    arrays = result_arrays([{"t": 0.0, **a}, {"t": 20.0, **b}])
    assert arrays["r"].shape == (2, 8) and numpy.isnan(arrays["r"][0, 5:]).all()
    numpy.savez(tmp_path / "result.npz", **arrays)
    new = read_shapes(tmp_path / "result.npz")
    flat = {k: v for k, v in arrays.items() if "_" in k or k in ("t", "count")}  # format 1's keys
    numpy.savez(tmp_path / "old.npz", **flat)
    old = read_shapes(tmp_path / "old.npz")
    for shapes in (new, old):
        assert list(shapes.nodes) == [5, 8]
        assert numpy.array_equal(shapes.shape(1)["r"], b["r"])


def test_the_series_opens_in_meshio_with_its_fields(run_folder):
    out, run = run_folder
    series = read_series(out / "series.pvd")
    assert [t for t, _ in series] == [s["t"] for s in run.state.shapes]
    for (t, mesh), s in zip(series, run.state.shapes):
        assert {"H", "C", "phi"} <= set(mesh.point_data)
        # the revolved surface: every vertex at the radius and height of a profile node
        radius = numpy.hypot(mesh.points[:, 0], mesh.points[:, 1])
        assert radius.max() == pytest.approx(s["r"].max(), rel=1e-12)
        assert mesh.points[:, 2].max() == pytest.approx(s["z"].max(), rel=1e-12)
        assert mesh.point_data["phi"].min() >= 0 and mesh.point_data["phi"].max() <= 1


def test_shape_vtk_opens_in_meshio(run_folder):
    out, _ = run_folder
    mesh = meshio.read(out / "shape.vtk")
    assert {"H", "C", "phi"} <= set(mesh.point_data)
    assert "triangle" in mesh.cells_dict


def test_a_run_folder_with_its_series_is_replaced_with_overwrite_and_a_foreign_file_kept(run_folder, tmp_path):
    out, run = run_folder
    target = tmp_path / "again"
    write_kinetics_run(run, target)
    write_kinetics_run(run, target, overwrite=True)  # the series folder counts as energymin's
    (target / "series" / "notes.txt").write_text("mine")
    with pytest.raises(folders.OutputError):
        write_kinetics_run(run, target, overwrite=True)
    assert (target / "series" / "notes.txt").read_text() == "mine"


def test_a_user_folder_named_like_a_frame_is_never_deleted(run_folder, tmp_path):
    """Only regular frame files make series/ energymin's own: a user's folder named
    shape_0001.vtu inside it (with a file of theirs) makes --overwrite refuse."""
    out, run = run_folder
    target = tmp_path / "mine"
    write_kinetics_run(run, target)
    (target / "series" / "shape_9999.vtu").mkdir()
    (target / "series" / "shape_9999.vtu" / "notes.txt").write_text("mine")
    with pytest.raises(folders.OutputError):
        write_kinetics_run(run, target, overwrite=True)
    assert (target / "series" / "shape_9999.vtu" / "notes.txt").read_text() == "mine"
