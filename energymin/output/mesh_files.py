"""Mesh files of a revolved profile: PLY, GLB and VTK with per-vertex fields.

The meshes are :func:`energymin.output.mesh.revolve`'s (layout and orientation in
:mod:`energymin.output.mesh`).

Files
    * ``write_ply``: binary PLY via trimesh's exporter, which writes every entry
      of ``mesh.vertex_attributes`` as a per-vertex scalar property (``double``).
      Note: VTK/ParaView's PLY reader only reads the standard properties
      (x y z, normals, colours, texture coordinates), so custom scalars in a
      PLY file are visible in e.g. MeshLab, CloudCompare, Blender, trimesh, but
      not necessarily in ParaView;
    * ``write_vtk``: legacy VTK polydata with every vertex attribute as point
      data (``SCALARS``), the format ParaView reads with its fields;
    * ``write_glb``: binary glTF via trimesh, optionally vertex-coloured by a
      field (viridis); glTF is y-up, so by default the mesh is rotated z -> y.
"""

from __future__ import annotations

import os
from typing import Dict, Mapping, Optional, Sequence

import meshio
import numpy as np
import trimesh

from energymin.output.mesh import revolve

__all__ = ["write_ply", "write_vtk", "write_glb", "write_mesh_files"]


def _float_attributes(mesh: trimesh.Trimesh) -> Dict[str, np.ndarray]:
    out = {}
    nv = len(mesh.vertices)
    for name, v in mesh.vertex_attributes.items():
        a = np.asarray(v, dtype=float)
        if a.shape != (nv,):
            raise ValueError(f"vertex attribute {name!r} has shape {a.shape}, expected ({nv},)")
        if not name or any(ch.isspace() for ch in name):
            raise ValueError(f"vertex attribute name {name!r} must be non-empty without whitespace")
        out[str(name)] = a
    return out


def write_ply(path, mesh: trimesh.Trimesh) -> str:
    """Write a binary (little-endian) PLY with every vertex attribute as a property.

    Parameters
    ----------
    path : str or os.PathLike
        Output file.
    mesh : trimesh.Trimesh
        Mesh, e.g. from ``revolve(..., fields=...)``. Each entry of
        ``mesh.vertex_attributes`` must be a (n_vertices,) array; it is written
        as ``property double <name>`` (trimesh's PLY exporter, which skips, not
        rejects, attributes of the wrong length -- so lengths are checked here).

    Returns
    -------
    str
        ``path``. Read back with ``trimesh.load(path, process=False)``: trimesh
        puts the custom properties in ``metadata['_ply_raw']['vertex']['data']``,
        not in ``vertex_attributes``.
    """
    attrs = _float_attributes(mesh)
    out = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, vertex_attributes=attrs,
                          process=False, validate=False)
    data = trimesh.exchange.ply.export_ply(out, encoding="binary", vertex_normal=False,
                                           include_attributes=True)
    with open(path, "wb") as fh:
        fh.write(data)
    return os.fspath(path)


def write_vtk(path, mesh: trimesh.Trimesh) -> str:
    """Write legacy VTK (binary, an unstructured grid of triangles) with every vertex
    attribute as point data, through meshio.

    ParaView and VisIt read this with the fields (H, C, phi, ...) selectable for
    colouring, which they do not for custom PLY properties; meshio reads it back
    (it does not read legacy POLYDATA, which releases before 0.2 wrote).

    Parameters
    ----------
    path : str or os.PathLike
        Output file (``.vtk``).
    mesh : trimesh.Trimesh
        Triangle mesh; each vertex attribute a (n_vertices,) array.

    Returns
    -------
    str
        ``path``.
    """
    attrs = _float_attributes(mesh)
    grid = meshio.Mesh(np.asarray(mesh.vertices, dtype=float), [("triangle", np.asarray(mesh.faces, dtype=np.int64))],
                       point_data={name: np.asarray(a, dtype=float) for name, a in attrs.items()})
    meshio.write(os.fspath(path), grid, file_format="vtk", binary=True)
    return os.fspath(path)


def _viridis_colors(values: np.ndarray) -> np.ndarray:
    from matplotlib import colormaps  # lazy: matplotlib only when colours are asked for (start-up time)

    v = np.asarray(values, dtype=float)
    finite = np.isfinite(v)
    if np.any(finite):
        lo, hi = np.min(v[finite]), np.max(v[finite])
    else:
        lo = hi = 0.0
    t = (v - lo) / (hi - lo) if hi > lo else np.full_like(v, 0.5)
    t = np.where(finite, t, 0.0)
    return (np.asarray(colormaps["viridis"](t)) * 255).round().astype(np.uint8)


#: rotation taking z-up (energymin) to y-up (glTF): (x, y, z) -> (x, z, -y)
Z_UP_TO_Y_UP = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])


def write_glb(path, mesh: trimesh.Trimesh, color_by: Optional[str] = None,
              y_up: bool = True) -> str:
    """Write a binary glTF (GLB) via trimesh, optionally coloured by a field.

    Parameters
    ----------
    path : str or os.PathLike
        Output file (``.glb``).
    mesh : trimesh.Trimesh
        Mesh to export (not modified).
    color_by : str, optional
        Name of a vertex attribute; vertex colours from viridis normalised to
        the attribute's [min, max] (constant field -> mid colour).
    y_up : bool
        glTF viewers take +y as up: rotate (x, y, z) -> (x, z, -y) so the
        membrane's outward +z shows as up. False writes coordinates as they are.

    Returns
    -------
    str
        ``path``. trimesh also writes the vertex attributes as custom glTF
        attributes (``_H``, ``_C``, ...; float32).
    """
    out = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces,
                          vertex_attributes=_float_attributes(mesh),
                          process=False, validate=False)
    if color_by is not None:
        if color_by not in out.vertex_attributes:
            raise KeyError(f"color_by={color_by!r} is not a vertex attribute; "
                           f"have {sorted(out.vertex_attributes)}")
        out.visual = trimesh.visual.ColorVisuals(
            mesh=out, vertex_colors=_viridis_colors(out.vertex_attributes[color_by]))
    if y_up:
        out.apply_transform(Z_UP_TO_Y_UP)
    data = out.export(file_type="glb")
    with open(path, "wb") as fh:
        fh.write(data)
    return os.fspath(path)


def write_mesh_files(outdir, r, z, fields: Optional[Mapping[str, Sequence[float]]] = None,
                     n_theta: int = 64, stem: str = "shape",
                     formats: Sequence[str] = ("ply", "glb", "vtk"),
                     color_by: Optional[str] = None) -> Dict[str, str]:
    """Revolve a profile and write ``<stem>.ply``, ``<stem>.glb`` (and ``<stem>.vtk``).

    Parameters
    ----------
    outdir : str or os.PathLike
        Existing directory.
    r, z : (n,) float
        Profile, pole first.
    fields : dict of str -> (n,) float, optional
        Per-node fields stored per vertex (see ``revolve``).
    n_theta : int
        Vertices per ring.
    stem : str
        File name stem.
    formats : sequence of {"ply", "glb", "vtk"}
        Which files to write.
    color_by : str, optional
        Field colouring the GLB; default: ``"H"`` if present, else the first
        field, else none.

    Returns
    -------
    dict of str -> str
        Format -> written path, e.g. ``{"ply": ".../shape.ply", "glb": ...}``.
    """
    allowed = {"ply": write_ply, "glb": None, "vtk": write_vtk}
    bad = [f for f in formats if f not in allowed]
    if bad:
        raise ValueError(f"unknown mesh format(s) {bad}; allowed: {sorted(allowed)}")
    mesh = revolve(r, z, n_theta=n_theta, fields=fields)
    if color_by is None and fields:
        color_by = "H" if "H" in fields else next(iter(fields))
    paths = {}
    for fmt in formats:
        path = os.path.join(os.fspath(outdir), f"{stem}.{fmt}")
        if fmt == "glb":
            write_glb(path, mesh, color_by=color_by)
        else:
            allowed[fmt](path, mesh)
        paths[fmt] = path
    return paths
