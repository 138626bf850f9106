"""Physics checks of the revolved trimesh mesh (energymin.output.mesh) and its files
(energymin.output.mesh_files)."""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from energymin.output.mesh import (
    closed_mesh,
    polygon_factors,
    polyline_area_volume,
    revolve,
    revolved_area_volume,
)
from energymin.output.mesh_files import write_glb, write_mesh_files, write_ply, write_vtk

R = 100.0  # nm


def hemisphere(n_nodes=1001, radius=R):
    t = np.linspace(0.0, np.pi / 2, n_nodes)
    return radius * np.sin(t), radius * np.cos(t)


def sphere(n_nodes=1001, radius=R):
    t = np.linspace(0.0, np.pi, n_nodes)
    return radius * np.sin(t), radius * (1.0 + np.cos(t))


def bud(n_arc=801, a=60.0, theta_neck=np.deg2rad(140.0), r_edge=300.0, n_rim=50):
    """Sphere of radius a cut by z = 0 at polar angle theta_neck (> 90 deg: a neck),
    then a flat rim out to r_edge. Pole at the top."""
    zc = -a * np.cos(theta_neck)  # neck on z = 0
    t = np.linspace(0.0, theta_neck, n_arc)
    r_arc, z_arc = a * np.sin(t), zc + a * np.cos(t)
    z_arc[-1] = 0.0
    r_rim = np.linspace(r_arc[-1], r_edge, n_rim)[1:]
    return np.concatenate([r_arc, r_rim]), np.concatenate([z_arc, np.zeros(n_rim - 1)]), a, zc


# ---------------------------------------------------------------- factors
def test_polygon_factors_values_and_ordering():
    for n in (3, 8, 64, 1000):
        f = polygon_factors(n)
        (lo, hi), vf = f
        x = np.pi / n
        assert lo == pytest.approx(np.sin(2 * x) / (2 * x), rel=1e-15)
        assert hi == pytest.approx(np.sin(x) / x, rel=1e-15)
        assert vf == lo and f.area_lo == lo and f.area_hi == hi
        assert 0 < lo < hi < 1
    with pytest.raises(ValueError):
        polygon_factors(2)


# ---------------------------------------------------------------- hemisphere
def test_hemisphere_area_volume_within_polygon_bounds():
    r, z = hemisphere()
    exact_a, exact_v = 2 * np.pi * R**2, 2 / 3 * np.pi * R**3
    # the profile's own chord error is negligible against the polygon error
    pa, pv = polyline_area_volume(r, z)
    chord_a, chord_v = abs(pa / exact_a - 1), abs(pv / exact_v - 1)
    assert chord_a < 1e-6 and chord_v < 1e-6
    for n in (16, 48, 128):
        f = polygon_factors(n)
        a, v = revolved_area_volume(r, z, n)
        assert f.check_area(a, exact_a, rtol=2 * chord_a)
        assert f.check_area(a, pa)  # strictly within the bounds for the polyline
        assert v / exact_v == pytest.approx(f.volume, abs=2 * chord_v)
        assert f.check_volume(v, pv, rtol=1e-12)
        # the polyhedron closed forms agree with what trimesh measures
        ca, cv = polyline_area_volume(r, z, n)
        assert a == pytest.approx(ca, rel=1e-12) and v == pytest.approx(cv, rel=1e-12)


def test_hemisphere_error_second_order_in_n_theta():
    r, z = hemisphere()
    exact_a, exact_v = 2 * np.pi * R**2, 2 / 3 * np.pi * R**3
    err = {n: revolved_area_volume(r, z, n) for n in (32, 128)}
    ea = {n: abs(err[n].area / exact_a - 1) for n in err}
    ev = {n: abs(err[n].volume / exact_v - 1) for n in err}
    order_a = np.log(ea[32] / ea[128]) / np.log(4)
    order_v = np.log(ev[32] / ev[128]) / np.log(4)
    assert 1.8 < order_a < 2.2, order_a
    assert 1.8 < order_v < 2.2, order_v


def test_hemisphere_normals_outward_and_watertight_when_closed():
    r, z = hemisphere(201)
    m = revolve(r, z, 32)
    assert not m.is_watertight  # open patch
    centroid_dir = m.triangles_center / np.linalg.norm(m.triangles_center, axis=1)[:, None]
    assert np.all(np.einsum("ij,ij->i", m.face_normals, centroid_dir) > 0.99)
    c = closed_mesh(r, z, 32)
    assert c.is_watertight and c.is_winding_consistent and c.volume > 0


# ---------------------------------------------------------------- polylines: exact
def test_frustum_and_cylinder_volume_exact_factor():
    # pole -> flat cap at z = h -> cylinder wall down -> outward frustum to the rim
    h, rc, r_edge = 80.0, 40.0, 150.0
    r = np.array([0.0, rc, rc, r_edge])
    z = np.array([h, h, 20.0, 0.0])
    r1, r2, dz = r[:-1], r[1:], np.diff(z)
    pappus = -np.sum(np.pi * dz * (r1**2 + r1 * r2 + r2**2) / 3)
    assert pappus == pytest.approx(np.pi * rc**2 * (h - 20.0) + np.pi * 20.0 * (rc**2 + rc * r_edge + r_edge**2) / 3)
    for n in (5, 12, 64):
        a, v = revolved_area_volume(r, z, n)
        assert v == pytest.approx(polygon_factors(n).volume * pappus, rel=1e-12)
        assert polygon_factors(n).check_volume(v, pappus, rtol=1e-12)


def test_cylinder_band_area_exact_factor():
    # flat cap radius rc at z = h, then the wall straight down to z = 0
    h, rc = 70.0, 30.0
    r, z = np.array([0.0, rc, rc]), np.array([h, h, 0.0])
    for n in (6, 32, 128):
        f = polygon_factors(n)
        m = revolve(r, z, n)
        fan, band = m.area_faces[:n].sum(), m.area_faces[n:].sum()
        assert band == pytest.approx(f.area_hi * 2 * np.pi * rc * h, rel=1e-12)
        assert fan == pytest.approx(f.area_lo * np.pi * rc**2, rel=1e-12)  # flat: lo bound
        assert f.check_area(m.area, np.pi * rc**2 + 2 * np.pi * rc * h)
        a, v = revolved_area_volume(r, z, n)
        assert v == pytest.approx(f.volume * np.pi * rc**2 * h, rel=1e-12)


def test_flat_disc_normals_up_zero_volume_lo_area():
    r, z = np.linspace(0.0, 200.0, 11), np.zeros(11)
    n = 24
    f = polygon_factors(n)
    m = revolve(r, z, n)
    np.testing.assert_allclose(m.face_normals, np.tile([0.0, 0.0, 1.0], (len(m.faces), 1)), atol=1e-12)
    a, v = revolved_area_volume(r, z, n)
    assert abs(v) < 1e-9 * 200.0**3
    assert a == pytest.approx(f.area_lo * np.pi * 200.0**2, rel=1e-12)
    assert closed_mesh(r, z, n).is_watertight
    # a raised flat disc: volume down to z = 0 is the n-gon prism
    a2, v2 = revolved_area_volume(r, z + 15.0, n)
    assert v2 == pytest.approx(f.volume * np.pi * 200.0**2 * 15.0, rel=1e-12)
    assert v2 == pytest.approx(polyline_area_volume(r, z + 15.0, n).volume, rel=1e-12)
    # a dimple below the plane has negative volume
    assert revolved_area_volume(r, -np.cos(np.linspace(0, np.pi / 2, 11)), n).volume < 0


# ---------------------------------------------------------------- closed shapes
def test_closed_sphere_watertight_volume():
    r, z = sphere()
    m = revolve(r, z, 64)
    assert len(m.vertices) == 2 + 64 * (len(r) - 2)  # single vertex at each pole
    assert m.is_watertight and m.is_winding_consistent
    a, v = revolved_area_volume(r, z, 64)
    f = polygon_factors(64)
    pa, pv = polyline_area_volume(r, z)
    assert v == pytest.approx(f.volume * pv, rel=1e-12)
    assert v / (4 / 3 * np.pi * R**3) == pytest.approx(f.volume, rel=1e-5)
    assert f.check_area(a, 4 * np.pi * R**2, rtol=1e-5)
    assert v == pytest.approx(m.volume, rel=1e-12)
    # outward: normals point away from the centre (0, 0, R)
    d = m.triangles_center - [0.0, 0.0, R]
    assert np.all(np.einsum("ij,ij->i", m.face_normals, d / np.linalg.norm(d, axis=1)[:, None]) > 0.99)


def test_overhanging_bud_watertight_volume():
    r, z, a, zc = bud()
    assert np.any(np.diff(r) < 0)  # it overhangs
    for n in (16, 64):
        c = closed_mesh(r, z, n)
        assert c.is_watertight and c.is_winding_consistent
        f = polygon_factors(n)
        area, v = revolved_area_volume(r, z, n)
        pa, pv = polyline_area_volume(r, z)
        assert f.check_volume(v, pv, rtol=1e-12)
        assert f.check_area(area, pa)
    # and the polyline volume is the truncated sphere's
    hb = a - zc  # height of the cap cut off below z = 0
    v_exact = 4 / 3 * np.pi * a**3 - np.pi * hb**2 * (3 * a - hb) / 3
    assert pv == pytest.approx(v_exact, rel=1e-5)
    # normals: +z on the rim, away from the sphere centre on the bud
    m = revolve(r, z, 32)
    cen = m.triangles_center
    on_rim = np.abs(cen[:, 2]) < 1e-9  # the flat rim; every bud face has z > 0
    assert on_rim.sum() == 2 * 32 * 49
    assert np.allclose(m.face_normals[on_rim], [0, 0, 1], atol=1e-12)
    d = cen[~on_rim] - [0.0, 0.0, zc]
    d /= np.linalg.norm(d, axis=1)[:, None]
    assert np.all(np.einsum("ij,ij->i", m.face_normals[~on_rim], d) > 0.99)


# ---------------------------------------------------------------- layout, fields, errors
def test_layout_and_fields():
    r = np.array([0.0, 1.0, 2.0, 3.0])
    z = np.array([1.0, 0.8, 0.3, 0.0])
    H = np.array([10.0, 11.0, 12.0, 13.0])
    m = revolve(r, z, 8, fields={"H": H, "phi": np.arange(4)})
    assert len(m.vertices) == 1 + 3 * 8 and len(m.faces) == 8 + 2 * 8 * 2
    np.testing.assert_array_equal(m.vertices[0], [0, 0, 1.0])
    np.testing.assert_allclose(m.vertices[1 + 8 + 2], [2 * np.cos(np.pi / 2), 2 * np.sin(np.pi / 2), 0.3], atol=1e-15)
    np.testing.assert_array_equal(m.vertex_attributes["H"], np.r_[10.0, np.repeat([11.0, 12.0, 13.0], 8)])
    assert m.vertex_attributes["phi"].dtype == np.float64
    with pytest.raises(ValueError):
        revolve(r, z, 8, fields={"H": H[:3]})
    with pytest.raises(ValueError):
        revolve(np.array([0.0, 1.0, 0.0, 2.0]), z, 8)  # axis node inside the profile


def test_large_profile_fast():
    r = np.linspace(0.0, 1e4, 5000)
    m = revolve(r, np.zeros_like(r), 64, fields={"H": r})
    assert len(m.faces) == 64 + 2 * 64 * 4998


# ---------------------------------------------------------------- files
@pytest.fixture
def fielded_mesh():
    r, z = hemisphere(41)
    fields = {"H": 1 / R + 0 * r, "C": np.linspace(0.016, 0.0, 41), "phi": np.linspace(0.2, 0.9, 41)}
    return r, z, fields, revolve(r, z, 16, fields=fields)


def test_ply_round_trip_attributes(tmp_path, fielded_mesh):
    r, z, fields, m = fielded_mesh
    p = write_ply(tmp_path / "s.ply", m)
    head = Path(p).read_bytes()[:600].split(b"end_header")[0].decode()
    assert "binary_little_endian" in head
    for name in ("H", "C", "phi"):
        assert f"property double {name}\n" in head
    back = trimesh.load(p, process=False)
    assert len(back.vertices) == len(m.vertices) and len(back.faces) == len(m.faces)
    np.testing.assert_array_equal(back.faces, m.faces)
    np.testing.assert_allclose(back.vertices, m.vertices, rtol=1e-6, atol=1e-4)  # float32 xyz
    data = back.metadata["_ply_raw"]["vertex"]["data"]
    for name in ("H", "C", "phi"):
        np.testing.assert_array_equal(data[name], m.vertex_attributes[name])


def test_vtk_point_data(tmp_path, fielded_mesh):
    """shape.vtk read back by meshio (an independent reader): the same points, triangles
    and per-vertex fields, bit for bit."""
    import meshio

    r, z, fields, m = fielded_mesh
    back = meshio.read(write_vtk(tmp_path / "s.vtk", m))
    np.testing.assert_array_equal(back.points, m.vertices)
    np.testing.assert_array_equal(back.cells_dict["triangle"], m.faces)
    for name in ("H", "C", "phi"):
        np.testing.assert_array_equal(back.point_data[name], m.vertex_attributes[name])


def test_glb_round_trip_and_colours(tmp_path, fielded_mesh):
    r, z, fields, m = fielded_mesh
    p = write_glb(tmp_path / "s.glb", m, color_by="C")
    scene = trimesh.load(p, process=False)
    geoms = list(scene.geometry.values()) if isinstance(scene, trimesh.Scene) else [scene]
    assert sum(len(g.faces) for g in geoms) == len(m.faces)
    g = geoms[0]
    # y-up: the pole height R shows as +y
    assert g.vertices[:, 1].max() == pytest.approx(R, rel=1e-6)
    cols = g.visual.vertex_colors
    assert len(cols) == len(g.vertices) and len(np.unique(cols[:, :3], axis=0)) > 5
    assert write_glb(tmp_path / "plain.glb", m)  # no colours also works
    with pytest.raises(KeyError):
        write_glb(tmp_path / "bad.glb", m, color_by="nope")


def test_write_mesh_files(tmp_path):
    r, z = hemisphere(31)
    fields = {"H": np.full(31, 1 / R), "C": np.zeros(31), "phi": np.zeros(31)}
    paths = write_mesh_files(tmp_path, r, z, fields, n_theta=12, stem="final")
    assert set(paths) == {"ply", "glb", "vtk"}
    assert paths["ply"].endswith("final.ply") and paths["glb"].endswith("final.glb")
    for p in paths.values():
        assert (tmp_path / p.split("/")[-1]).stat().st_size > 0
    assert len(trimesh.load(paths["ply"], process=False).faces) == 12 + 2 * 12 * 29
    only = write_mesh_files(tmp_path, r, z, fields, n_theta=12, stem="x", formats=("ply",))
    assert set(only) == {"ply"}
