"""Reading a run folder back: :func:`read_run` and the :class:`SavedRun` it returns.

A run folder is what :mod:`energymin.output.run_writer` writes: summary.json,
profile.csv and, for a kinetics run, timeseries.csv.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from energymin.output.formats import read_csv_table, read_json, read_profile
from energymin.output.names import PROFILE_COLUMNS, PROFILE_FILE, RESULT_FILE, SUMMARY_FILE, TIMESERIES_FILE

__all__ = ["SavedRun", "read_run", "SavedShapes", "read_shapes"]


@dataclass(frozen=True)
class SavedRun:
    """A finished run folder as read back from disk by :func:`read_run`."""

    path: Path
    summary: dict
    profile: dict  # name -> (n,) float arrays, see read_profile
    timeseries: dict | None = None  # column -> array, when timeseries.csv exists

    @property
    def scene(self) -> dict:
        """The scene dict stored in summary.json (empty dict if absent)."""
        return self.summary.get("scene") or {}

    @property
    def name(self) -> str:
        """The scene's name, or the folder name."""
        return str(self.scene.get("name") or self.path.name)

    @property
    def converged(self) -> bool | None:
        return self.summary.get("converged")


def read_run(outdir: str | os.PathLike) -> SavedRun:
    """Load summary.json, profile.csv (and timeseries.csv if present) of a run folder.

    Raises FileNotFoundError naming the folder when it does not exist or is not a run
    folder (summary.json or profile.csv missing).
    """
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise FileNotFoundError(f"run folder {outdir} does not exist or is not a folder")
    missing = [f for f in (SUMMARY_FILE, PROFILE_FILE) if not (outdir / f).is_file()]
    if missing:
        raise FileNotFoundError(
            f"{outdir} is not an energymin run folder: missing {', '.join(missing)}"
        )
    summary = read_json(outdir / SUMMARY_FILE)
    if not isinstance(summary, dict):
        raise ValueError(f"{outdir / SUMMARY_FILE}: expected a JSON object")
    profile = read_profile(outdir / PROFILE_FILE)
    ts_path = outdir / TIMESERIES_FILE
    timeseries = read_csv_table(ts_path) if ts_path.is_file() else None
    return SavedRun(path=outdir, summary=summary, profile=profile, timeseries=timeseries)


@dataclass(frozen=True)
class SavedShapes:
    """A kinetics run's saved shapes, as read by :func:`read_shapes`.

    Attributes
    ----------
    t : (m,) float
        Time of each saved shape, s.
    nodes : (m,) int
        Nodes of each shape (the rows of the tables below are NaN past them).
    columns : dict of str -> (m, max nodes) float
        The profile columns s, r, z (nm), psi (rad), H, C (1/nm), phi: row k is
        shape k from the pole.
    """

    t: np.ndarray
    nodes: np.ndarray
    columns: dict

    def __len__(self):
        return int(self.t.size)

    def __getitem__(self, name):
        """A column as an (m, max nodes) array: ``shapes["z"]``."""
        return self.columns[name]

    def shape(self, k) -> dict:
        """Shape k as a dict of "t" and (nodes[k],) arrays, one per column."""
        n = int(self.nodes[k])
        return {"t": float(self.t[k]), **{c: a[k, :n] for c, a in self.columns.items()}}


def read_shapes(path: str | os.PathLike) -> SavedShapes:
    """The saved shapes of a kinetics run from its result.npz (or its run folder).

    Reads the (saved shapes, nodes) arrays of format 2 and the flat keys
    (``r_0``, ``r_1``, ...) of format 1 alike.

    Raises
    ------
    KeyError
        A result.npz without the arrays of either format.
    """
    path = Path(path)
    if path.is_dir():
        if not (path / RESULT_FILE).is_file():
            raise FileNotFoundError(f"{path} holds no {RESULT_FILE}: not the folder of a kinetics run")
        path = path / RESULT_FILE
    with np.load(path, allow_pickle=False) as f:
        t = np.asarray(f["t"], dtype=float)
        if "format" in f.files and int(f["format"]) >= 2:
            nodes = np.asarray(f["nodes"], dtype=int)
            columns = {c: np.asarray(f[c], dtype=float) for c in PROFILE_COLUMNS}
        else:
            count = int(f["count"])
            t = t[:count]
            rows = [{c: np.asarray(f[f"{c}_{k}"], dtype=float) for c in PROFILE_COLUMNS} for k in range(count)]
            nodes = np.array([row["r"].size for row in rows], dtype=int)
            width = int(nodes.max()) if count else 0
            columns = {}
            for c in PROFILE_COLUMNS:
                table = np.full((count, width), np.nan)
                for k, row in enumerate(rows):
                    table[k, : nodes[k]] = row[c]
                columns[c] = table
    return SavedShapes(t=t, nodes=nodes, columns=columns)
