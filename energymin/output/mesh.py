"""Revolved triangle meshes of axisymmetric profiles (via trimesh), and their area and volume.

The profile is a polyline ``(r[i], z[i])``, ``i = 0 .. n-1``, from the pole
(``r[0] == 0``) outward to the patch edge (``r[-1] > 0``, usually ``z[-1] == 0``);
``z`` is the height above the cortex plane ``z = 0``, ``+z`` outward. The profile
may overhang (``r`` not monotonic) but must not self-intersect. A closed profile
(pole to pole, ``r[-1] == 0``) is also accepted.

Mesh layout (``revolve``, ``process=False`` so it is predictable)
    * a node on the axis (``r == 0``, at either end of the profile) is a single
      pole vertex;
    * every other node ``i`` is a ring of ``n_theta`` vertices at angles
      ``theta_k = 2 pi k / n_theta``: ``(r_i cos theta_k, r_i sin theta_k, z_i)``;
    * vertices are stored node by node from the pole outward, ring vertices
      contiguous with ``k`` fastest: ``[pole0] + ring_0 + ring_1 + ... + [pole_end]``;
    * consecutive rings are joined by two triangles per angular sector, a pole by a
      fan.

Orientation: the face normal is ``t x e_theta`` with ``t`` the profile tangent in
the direction pole -> edge, i.e. ``n = (dr e_z - dz e_r) / |t|``. For a profile
drawn from the pole outward this is the outward normal of the physics convention:
``+z`` where the membrane is flat, away from the centre on a bud or a sphere.

Discretisation by the ring polygons
    Each ring is the regular ``n_theta``-gon inscribed in the circle. The two
    triangles between consecutive rings form a *planar* isosceles trapezoid
    (both parallel sides are chords with the same direction), so the revolved
    polyhedron is exactly a stack of n-gon frustums and has closed forms:

    * volume: exactly ``sin(2 pi/n)/(2 pi/n)`` times the volume of the polyline
      surface of revolution (Pappus) -- for any profile, overhangs included;
    * area of a segment (length L, rise dz, run dr):
      ``n (r1 + r2) sin(pi/n) sqrt(dz^2 + dr^2 cos^2(pi/n))`` versus the exact
      ``pi (r1 + r2) L``; the ratio lies between ``sin(2 pi/n)/(2 pi/n)`` (flat,
      dz = 0) and ``sin(pi/n)/(pi/n)`` (cylindrical, dr = 0).

    ``polygon_factors`` returns these factors; ``polyline_area_volume`` returns
    the exact polyline and polyhedron values, so a caller can check a mesh
    against a profile (see ``PolygonFactors.check_area``).

The files written from these meshes (PLY, GLB, VTK) are in
:mod:`energymin.output.mesh_files`.
"""

from __future__ import annotations

from typing import Dict, Mapping, NamedTuple, Optional, Sequence, Tuple

import numpy as np
import trimesh

__all__ = [
    "PolygonFactors",
    "AreaVolume",
    "revolve",
    "closed_mesh",
    "revolved_area_volume",
    "polygon_factors",
    "polyline_area_volume",
]

#: relative tolerance (to max |r|) under which a node counts as on the axis
AXIS_RTOL = 1e-12


# --------------------------------------------------------------------------
# factors and closed forms
# --------------------------------------------------------------------------
class PolygonFactors(NamedTuple):
    """Ratios of revolved-polygon (n_theta-gon rings) to exact revolved values.

    Attributes
    ----------
    area_bounds : (float, float)
        ``(lo, hi) = (sin(2 pi/n)/(2 pi/n), sin(pi/n)/(pi/n))``. For any polyline
        profile, mesh area / polyline surface-of-revolution area lies in
        ``[lo, hi]``: ``lo`` is exact for flat (annulus) segments, ``hi`` for
        cylindrical ones.
    volume : float
        ``sin(2 pi/n)/(2 pi/n)``: mesh volume / polyline revolved volume, exactly,
        for any polyline profile.

    Unpacks as ``(area_lo, area_hi), volume_factor = polygon_factors(n)``.
    """

    area_bounds: Tuple[float, float]
    volume: float

    @property
    def area_lo(self) -> float:
        """Lower area bound (flat segments), ``sin(2 pi/n)/(2 pi/n)``."""
        return self.area_bounds[0]

    @property
    def area_hi(self) -> float:
        """Upper area bound (cylindrical segments), ``sin(pi/n)/(pi/n)``."""
        return self.area_bounds[1]

    def check_area(self, mesh_area: float, profile_area: float, rtol: float = 0.0) -> bool:
        """True if ``mesh_area`` agrees with ``profile_area`` to the polygon factor.

        Parameters
        ----------
        mesh_area : float
            Area of the revolved mesh.
        profile_area : float
            Area of the surface of revolution computed from the profile.
        rtol : float
            Extra relative slack for the difference between ``profile_area`` and
            the polyline's own revolved area (the profile's quadrature); 0 for a
            polyline area.

        Returns
        -------
        bool
            ``lo (1 - rtol) A <= mesh_area <= hi (1 + rtol) A``.
        """
        lo, hi = self.area_bounds
        return bool(lo * (1.0 - rtol) * profile_area <= mesh_area
                    <= hi * (1.0 + rtol) * profile_area)

    def check_volume(self, mesh_volume: float, profile_volume: float,
                     rtol: float = 1e-9, atol: float = 0.0) -> bool:
        """True if ``mesh_volume == volume_factor * profile_volume`` to tolerance.

        Parameters
        ----------
        mesh_volume, profile_volume : float
            Volumes (signed, relative to the plane z = 0) from the mesh and from
            the profile.
        rtol, atol : float
            ``|mesh - f V| <= atol + rtol |f V|``. Exact (roundoff, ~1e-12) for a
            polyline profile volume; loosen ``rtol`` for a profile quadrature.
        """
        target = self.volume * profile_volume
        return bool(abs(mesh_volume - target) <= atol + rtol * abs(target))


class AreaVolume(NamedTuple):
    """Area of the open revolved surface and the signed volume under it."""

    area: float
    volume: float


def polygon_factors(n_theta: int) -> PolygonFactors:
    """Ratios of the revolved n_theta-gon mesh to the exact surface of revolution.

    Parameters
    ----------
    n_theta : int
        Number of vertices per ring (>= 3).

    Returns
    -------
    PolygonFactors
        ``area_bounds = (sin(2pi/n)/(2pi/n), sin(pi/n)/(pi/n))`` and
        ``volume = sin(2pi/n)/(2pi/n)``. Both tend to 1 like ``1 - c/n^2``.
    """
    n = int(n_theta)
    if n < 3:
        raise ValueError(f"n_theta must be >= 3, got {n_theta!r}")
    x = np.pi / n
    lo = float(np.sin(2 * x) / (2 * x))
    hi = float(np.sin(x) / x)
    return PolygonFactors(area_bounds=(lo, hi), volume=lo)


def _as_profile(r, z) -> Tuple[np.ndarray, np.ndarray]:
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    if r.ndim != 1 or r.shape != z.shape:
        raise ValueError(f"r and z must be 1-D of equal length, got {r.shape} and {z.shape}")
    if r.size < 2:
        raise ValueError("a profile needs at least 2 nodes")
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(z))):
        raise ValueError("r and z must be finite")
    if np.any(r < -AXIS_RTOL * np.max(np.abs(r))):
        raise ValueError("r must be >= 0")
    return r, z


def _on_axis(r: np.ndarray) -> np.ndarray:
    return np.abs(r) <= AXIS_RTOL * np.max(np.abs(r))


def polyline_area_volume(r, z, n_theta: Optional[int] = None) -> AreaVolume:
    """Closed-form area and volume of the revolved polyline profile.

    Parameters
    ----------
    r, z : (n,) float
        Profile nodes, pole first (see module docstring).
    n_theta : int or None
        None: the exact surface of revolution of the polyline (frustum sums,
        Pappus). An int: the exact values of the ``revolve`` polyhedron with
        ``n_theta``-gon rings (what ``revolved_area_volume`` measures, to
        roundoff).

    Returns
    -------
    AreaVolume
        ``area`` of the open surface, ``sum pi (r1 + r2) L`` (or its polygon
        version), and ``volume`` between the surface and the plane z = 0,
        ``-sum pi dz (r1^2 + r1 r2 + r2^2)/3 + pi r_end^2 z_end`` (signed:
        positive for a cap bulging to +z; the last term is the wall from the
        edge down to z = 0 when ``z[-1] != 0``); the polygon volume is
        ``volume_factor`` times it.
    """
    r, z = _as_profile(r, z)
    r = np.where(_on_axis(r), 0.0, r)
    r1, r2 = r[:-1], r[1:]
    dr, dz = np.diff(r), np.diff(z)
    vol = -np.sum(np.pi * dz * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0) + np.pi * r[-1] ** 2 * z[-1]
    if n_theta is None:
        area = np.sum(np.pi * (r1 + r2) * np.hypot(dr, dz))
        return AreaVolume(float(area), float(vol))
    n = int(n_theta)
    f = polygon_factors(n)
    x = np.pi / n
    area = np.sum(n * (r1 + r2) * np.sin(x) * np.hypot(dz, dr * np.cos(x)))
    return AreaVolume(float(area), float(f.volume * vol))


# --------------------------------------------------------------------------
# the mesh
# --------------------------------------------------------------------------
def _layout(r: np.ndarray):
    """Pole flags and ring-node indices; raise for an axis node inside the profile."""
    axis = _on_axis(r)
    pole0, pole1 = bool(axis[0]), bool(axis[-1])
    interior = axis[1:-1]
    if np.any(interior):
        i = int(np.flatnonzero(interior)[0]) + 1
        raise ValueError(f"profile node {i} lies on the axis (r = 0) but is not an end node")
    ring_nodes = np.arange(int(pole0), r.size - int(pole1))
    if ring_nodes.size == 0:
        raise ValueError("profile has no node off the axis")
    return pole0, pole1, ring_nodes


def _faces(n_rings: int, n_theta: int, pole0: bool, pole1: bool) -> np.ndarray:
    """Triangle indices for the layout described in the module docstring."""
    nt = n_theta
    off = int(pole0)
    k = np.arange(nt)
    kp = (k + 1) % nt
    parts = []
    if pole0:
        parts.append(np.column_stack([np.zeros(nt, dtype=np.int64), off + k, off + kp]))
    if n_rings > 1:
        base = off + nt * np.arange(n_rings - 1)[:, None]  # (m-1, 1)
        a = (base + k).ravel()
        b = (base + nt + k).ravel()
        c = (base + nt + kp).ravel()
        d = (base + kp).ravel()
        quads = np.stack([np.column_stack([a, b, c]), np.column_stack([a, c, d])], axis=1)
        parts.append(quads.reshape(-1, 3))  # per sector: (a b c), (a c d)
    if pole1:
        last = off + nt * (n_rings - 1)
        pe = off + nt * n_rings
        parts.append(np.column_stack([last + k, np.full(nt, pe, dtype=np.int64), last + kp]))
    return np.concatenate(parts, axis=0).astype(np.int64)


def revolve(r, z, n_theta: int = 64,
            fields: Optional[Mapping[str, Sequence[float]]] = None) -> trimesh.Trimesh:
    """Triangle mesh of the surface of revolution of a profile about the z axis.

    Parameters
    ----------
    r, z : (n,) float
        Profile nodes from the pole (``r[0] == 0``) to the edge; a closed profile
        may also end on the axis (``r[-1] == 0``). Only end nodes may lie on the
        axis. A profile with ``r[0] > 0`` gives an open tube-like band.
    n_theta : int
        Vertices per ring (>= 3).
    fields : dict of str -> (n,) float, optional
        Per-node values (e.g. ``H``, ``C``, ``phi``), stored per vertex in
        ``mesh.vertex_attributes[name]`` as float64: each ring vertex gets its
        node's value, a pole vertex its end node's value.

    Returns
    -------
    trimesh.Trimesh
        ``process=False``; ``n_poles + n_theta * n_rings`` vertices in the order
        pole, rings outward (``k`` fastest), end pole; ``2 n_theta`` triangles
        per pair of consecutive rings and ``n_theta`` per pole fan, oriented
        outward (``+z`` on a flat, outward-drawn membrane). Open (not watertight)
        unless the profile ends on the axis at both ends.
    """
    r, z = _as_profile(r, z)
    nt = int(n_theta)
    if nt < 3:
        raise ValueError(f"n_theta must be >= 3, got {n_theta!r}")
    pole0, pole1, ring_nodes = _layout(r)
    m = ring_nodes.size

    theta = 2.0 * np.pi * np.arange(nt) / nt
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    rr = r[ring_nodes][:, None]
    ring_xyz = np.stack(
        [rr * cos_t, rr * sin_t, np.broadcast_to(z[ring_nodes][:, None], (m, nt))], axis=-1
    ).reshape(-1, 3)
    blocks = []
    if pole0:
        blocks.append(np.array([[0.0, 0.0, z[0]]]))
    blocks.append(ring_xyz)
    if pole1:
        blocks.append(np.array([[0.0, 0.0, z[-1]]]))
    vertices = np.concatenate(blocks, axis=0)

    # per-vertex node index, to spread per-node fields
    node_of_vertex = np.concatenate(
        ([np.array([0])] if pole0 else [])
        + [np.repeat(ring_nodes, nt)]
        + ([np.array([r.size - 1])] if pole1 else [])
    ).astype(np.int64)

    attributes: Dict[str, np.ndarray] = {}
    for name, values in (fields or {}).items():
        v = np.asarray(values, dtype=float)
        if v.shape != r.shape:
            raise ValueError(f"field {name!r} has shape {v.shape}, expected {r.shape} (one value per node)")
        attributes[str(name)] = v[node_of_vertex]

    faces = _faces(m, nt, pole0, pole1)
    return trimesh.Trimesh(vertices=vertices, faces=faces, vertex_attributes=attributes,
                           process=False, validate=False)


def _close_with_base(mesh: trimesh.Trimesh, n_theta: int) -> trimesh.Trimesh:
    """Append a fan over the last ring (normal -z), at the ring's height."""
    nt = int(n_theta)
    nv = len(mesh.vertices)
    last = nv - nt  # the last ring is the last nt vertices (no end pole)
    k = np.arange(nt)
    kp = (k + 1) % nt
    z_end = mesh.vertices[last, 2]
    vertices = np.vstack([mesh.vertices, [[0.0, 0.0, z_end]]])
    base = np.column_stack([np.full(nt, nv), last + kp, last + k])
    faces = np.vstack([mesh.faces, base])
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False, validate=False)


def closed_mesh(r, z, n_theta: int = 64) -> trimesh.Trimesh:
    """Watertight mesh: ``revolve`` plus, for an open profile, the base disc.

    Parameters
    ----------
    r, z : (n,) float
        Profile with ``r[0] == 0`` (pole first).
    n_theta : int
        Vertices per ring.

    Returns
    -------
    trimesh.Trimesh
        The revolved surface (its faces first, same order as ``revolve``) closed
        by a fan at ``z = z[-1]`` over the last ring (normal ``-z``), unless the
        profile already ends on the axis. ``mesh.volume`` is then the volume
        enclosed between the surface and the plane ``z = z[-1]``.
    """
    r, z = _as_profile(r, z)
    if not _on_axis(r)[0]:
        raise ValueError("closing the mesh needs a profile starting on the axis (r[0] == 0)")
    mesh = revolve(r, z, n_theta)
    if _on_axis(r)[-1]:
        return mesh
    return _close_with_base(mesh, n_theta)


def revolved_area_volume(r, z, n_theta: int = 64) -> AreaVolume:
    """Area and volume measured on the revolved trimesh mesh.

    Parameters
    ----------
    r, z : (n,) float
        Profile with ``r[0] == 0``, pole first.
    n_theta : int
        Vertices per ring.

    Returns
    -------
    AreaVolume
        ``area``: area of the open revolved surface (base disc excluded).
        ``volume``: signed volume between the surface and the plane z = 0
        (positive for a cap bulging to +z), from ``mesh.volume`` of the
        watertight ``closed_mesh`` plus, if ``z[-1] != 0``, the n-gon prism
        ``A_base * z[-1]`` between the base disc and z = 0. Equal to
        ``polyline_area_volume(r, z, n_theta)`` to roundoff.
    """
    r, z = _as_profile(r, z)
    closed = closed_mesh(r, z, n_theta)
    m, nt, pole0, pole1 = _counts(r, n_theta)
    n_surface = nt * (2 * (m - 1) + int(pole0) + int(pole1))
    area = float(np.sum(closed.area_faces[:n_surface]))
    # trimesh's mass properties divide by the volume for the centre of mass: a
    # zero-volume (flat) mesh is valid here, so silence that warning
    with np.errstate(invalid="ignore", divide="ignore"):
        volume = float(closed.volume)
    if not _on_axis(r)[-1] and z[-1] != 0.0:
        base_area = polygon_factors(n_theta).volume * np.pi * r[-1] ** 2
        volume += float(base_area * z[-1])
    return AreaVolume(area, volume)


def _counts(r: np.ndarray, n_theta: int):
    pole0, pole1, ring_nodes = _layout(r)
    return ring_nodes.size, int(n_theta), pole0, pole1
