"""Reading a run folder back: :func:`read_run` and the :class:`SavedRun` it returns.

A run folder is what :mod:`energymin.output.run_writer` writes: summary.json,
profile.csv and, for a kinetics run, timeseries.csv.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from energymin.output.formats import read_csv_table, read_json, read_profile
from energymin.output.names import PROFILE_FILE, SUMMARY_FILE, TIMESERIES_FILE

__all__ = ["SavedRun", "read_run"]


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
