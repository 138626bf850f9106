"""A kinetics run's shapes as a time series ParaView can animate.

Each saved shape is revolved (:func:`energymin.output.mesh.revolve`) and written
by meshio as one VTK XML unstructured grid, ``series/shape_<k>.vtu``, with the
per-vertex fields (H, C, phi) as point data; ``series.pvd`` lists them with their
times (ParaView opens it as one animated dataset). A series rather than one file
because the surface moves: each step has its own points.

meshio is the well-kept library for these formats (it reads them back too, which
is how the tests check the files); the PVD collection, a few lines of XML that
meshio does not write, is written here.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping, Sequence

import meshio
import numpy as np

from energymin.output.mesh import revolve
from energymin.output.names import SERIES_FILE, SERIES_FOLDER

__all__ = ["write_series", "read_series", "FRAME_NAME"]

#: File names of the frames in the series folder.
FRAME_NAME = re.compile(r"^shape_[0-9]{4,}\.vtu$")


def _frame_name(k):
    return f"shape_{k:04d}.vtu"


def write_series(outdir, frames: Sequence[Mapping], fields=("H", "C", "phi"), n_theta: int = 64) -> Path:
    """Write ``outdir/series.pvd`` and ``outdir/series/shape_<k>.vtu``.

    Parameters
    ----------
    outdir : str or os.PathLike
        An existing folder (a run folder being staged).
    frames : sequence of mapping
        One per saved shape: ``"t"`` (s) and ``"r"``, ``"z"`` ((n_k,) float, nm,
        pole first; n_k may differ from frame to frame), and any of ``fields``
        as (n_k,) float per node (a field that is absent or all NaN is left out).
    fields : sequence of str
        Per-node fields written as point data.
    n_theta : int
        Vertices per ring of the revolved surface.

    Returns
    -------
    Path
        The PVD file.
    """
    outdir = Path(outdir)
    folder = outdir / SERIES_FOLDER
    folder.mkdir()
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for k, frame in enumerate(frames):
        values = {}
        for name in fields:
            v = frame.get(name)
            if v is None:
                continue
            v = np.asarray(v, dtype=float)
            if v.size and np.all(np.isnan(v)):
                continue
            values[name] = v
        mesh = revolve(frame["r"], frame["z"], n_theta=n_theta, fields=values)
        grid = meshio.Mesh(np.asarray(mesh.vertices, dtype=float), [("triangle", np.asarray(mesh.faces))],
                           point_data={name: np.asarray(a) for name, a in mesh.vertex_attributes.items()})
        meshio.write(folder / _frame_name(k), grid, file_format="vtu", binary=True)
        ET.SubElement(collection, "DataSet", timestep=repr(float(frame["t"])), group="", part="0",
                      file=f"{SERIES_FOLDER}/{_frame_name(k)}")
    path = outdir / SERIES_FILE
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def read_series(path) -> list:
    """Read a PVD collection: a list of ``(t, meshio.Mesh)`` in the order written.

    Parameters
    ----------
    path : str or os.PathLike
        ``series.pvd`` (its frames are found relative to it).
    """
    path = Path(path)
    root = ET.parse(path).getroot()
    out = []
    for ds in root.iter("DataSet"):
        out.append((float(ds.get("timestep")), meshio.read(path.parent / ds.get("file"))))
    return out
