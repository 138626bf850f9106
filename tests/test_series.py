"""The time series of a kinetics run's shapes (output/series.py), read back with meshio."""

import numpy
import pytest

from energymin.output.series import read_series, write_series


def _sphere_cap(radius, n):
    t = numpy.linspace(0.0, numpy.pi / 2, n)
    return radius * numpy.sin(t), radius * numpy.cos(t)


def test_frames_read_back_with_their_times_shapes_and_fields(tmp_path):
    frames = []
    for k, (radius, n) in enumerate([(50.0, 20), (60.0, 25), (70.0, 31)]):  # node counts differ
        r, z = _sphere_cap(radius, n)
        frames.append({"t": 20.0 * k, "r": r, "z": z, "H": numpy.full(n, 1 / radius),
                       "C": numpy.linspace(0.01, 0.0, n), "phi": numpy.full(n, numpy.nan)})
    path = write_series(tmp_path, frames, n_theta=16)
    series = read_series(path)
    assert [t for t, _ in series] == [0.0, 20.0, 40.0]
    for (t, mesh), frame in zip(series, frames):
        radius = 1 / frame["H"][0]
        # every vertex lies on the sphere the profile was drawn on
        assert numpy.allclose(numpy.linalg.norm(mesh.points, axis=1), radius, rtol=1e-12)
        assert set(mesh.point_data) == {"H", "C"}  # phi all NaN: no linkers, left out
        assert numpy.allclose(mesh.point_data["H"], 1 / radius)
        assert mesh.cells_dict["triangle"].shape[1] == 3
        c = mesh.point_data["C"]
        assert c.min() >= 0.0 and c.max() == pytest.approx(0.01)
