"""The file formats of an output folder: JSON and CSV, exact to the bit.

* JSON: indent 2, keys in insertion order, numpy scalars and arrays converted to
  Python, non-finite floats (NaN, +-inf) written as ``null`` (strict JSON).
* CSV: comma separated, one header line. Floats are written with ``repr``, the
  shortest string that reads back to the same double, so a write/read round trip is
  exact to the bit. NaN and ``None`` are written as an empty field and read back as
  NaN; infinities as ``inf`` / ``-inf``. Booleans are written ``true`` / ``false``.

The two tables of a run folder have their columns in :mod:`energymin.output.names`
(:data:`~energymin.output.names.PROFILE_COLUMNS`,
:data:`~energymin.output.names.TIMESERIES_COLUMNS`); sweep.csv is a generic table
(:func:`write_csv_table`).
"""

from __future__ import annotations

import csv
import json
import math
import os
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from energymin.solvers.records import plain
from energymin.output.names import PROFILE_COLUMNS, PROFILE_REQUIRED, TIMESERIES_COLUMNS

#: What reading a damaged .npz (a zip archive of .npy arrays) raises: besides
#: a bad or truncated archive, zipfile reads a flipped compression-method byte
#: as an unsupported method (NotImplementedError) and a flipped flag bit as an
#: encrypted member (RuntimeError); a damaged deflate stream raises zlib.error.
NPZ_ERRORS = (OSError, EOFError, ValueError, TypeError, IndexError, zipfile.BadZipFile, NotImplementedError,
              RuntimeError, zlib.error, struct.error)

__all__ = [
    "to_jsonable",
    "write_json",
    "read_json",
    "write_profile_csv",
    "read_profile",
    "write_csv_table",
    "write_timeseries_csv",
    "read_csv_table",
]


# --------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------
#: numpy scalars and arrays -> Python numbers and lists, tuples and sets -> lists,
#: paths -> str, non-finite floats -> None, mapping keys -> str (one conversion for
#: the JSON files and for the results' to_dict()).
to_jsonable = plain


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as pretty JSON (indent 2, keys in insertion order) to ``path``."""
    path = Path(path)
    text = json.dumps(to_jsonable(obj), indent=2, sort_keys=False, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")
    return path


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file (``null`` stays ``None``)."""
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


# --------------------------------------------------------------------------------------
# CSV cells
# --------------------------------------------------------------------------------------
def _format_cell(value: Any) -> str:
    """One CSV cell: exact floats (repr), empty for None/NaN, true/false for bools."""
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return ""
        return repr(x)  # shortest round-trip repr: 'inf', '-inf', '-0.0', '1e-05', ...
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return _format_cell(value.item())
    return str(value)


_TRUE = {"true"}
_FALSE = {"false"}


def _parse_column(values: Sequence[str]) -> np.ndarray:
    """Type a column of CSV strings.

    All cells int literals (no empty cells) -> int array; all true/false -> bool
    array (float 1/0/NaN if some cells are empty); all numeric or empty -> float
    array with NaN for empty cells; anything else -> str array.
    """
    stripped = [v.strip() for v in values]
    nonempty = [v for v in stripped if v != ""]
    has_empty = len(nonempty) != len(stripped)
    if not nonempty:
        return np.full(len(stripped), np.nan)
    low = [v.lower() for v in nonempty]
    if all(v in _TRUE or v in _FALSE for v in low):
        if not has_empty:
            return np.array([v.lower() in _TRUE for v in stripped], dtype=bool)
        return np.array(
            [np.nan if v == "" else (1.0 if v.lower() in _TRUE else 0.0) for v in stripped]
        )
    if not has_empty:
        try:
            return np.array([int(v) for v in stripped], dtype=np.int64)
        except (ValueError, OverflowError):
            pass
    try:
        return np.array([np.nan if v == "" else float(v) for v in stripped], dtype=float)
    except ValueError:
        return np.array(values, dtype=str)


def _read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise ValueError(f"{path}: empty CSV file (no header)") from None
        header = [h.strip() for h in header]
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if not row:
                continue  # tolerate a trailing blank line
            if len(row) != len(header):
                raise ValueError(
                    f"{path}, line {lineno}: {len(row)} fields, header has {len(header)}"
                )
            rows.append(row)
    if len(set(header)) != len(header):
        raise ValueError(f"{path}: duplicate column names in header {header}")
    return header, rows


# --------------------------------------------------------------------------------------
# Profile table
# --------------------------------------------------------------------------------------
def write_profile_csv(
    path: str | os.PathLike, columns: Mapping[str, Any]
) -> Path:
    """Write profile.csv: header ``s,r,z,psi,H,C,phi``, one row per node pole -> edge.

    ``columns`` maps names to (n,) arrays. ``s``, ``r`` and ``z`` are required; any other
    column of :data:`PROFILE_COLUMNS` that is missing or ``None`` (typically ``phi``
    without linkers) is written as empty fields. Columns not in PROFILE_COLUMNS are
    appended after the standard ones, in the order given. Values are written exactly
    (shortest round-trip repr); NaN is written as an empty field.
    """
    path = Path(path)
    missing = [c for c in PROFILE_REQUIRED if columns.get(c) is None]
    if missing:
        raise ValueError(f"profile for {path}: missing required column(s) {missing}")
    names = list(PROFILE_COLUMNS) + [c for c in columns if c not in PROFILE_COLUMNS]
    n = None
    data: dict[str, np.ndarray | None] = {}
    for name in names:
        col = columns.get(name)
        if col is None:
            data[name] = None
            continue
        arr = np.asarray(col, dtype=float)
        if arr.ndim != 1:
            raise ValueError(f"profile column {name!r} must be 1-D, got shape {arr.shape}")
        if n is None:
            n = arr.shape[0]
        elif arr.shape[0] != n:
            raise ValueError(
                f"profile column {name!r} has {arr.shape[0]} values, expected {n}"
            )
        data[name] = arr
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(names)
        for i in range(n or 0):
            writer.writerow(
                ["" if data[c] is None else _format_cell(data[c][i]) for c in names]
            )
    return path


def read_profile(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read profile.csv into a dict of name -> (n,) float arrays.

    Every column of the file is returned (so all of PROFILE_COLUMNS for a file written
    by :func:`write_profile_csv`). Empty fields read as NaN: a profile without linkers
    has ``phi`` present as an all-NaN array (test with ``np.isnan(p["phi"]).all()``).
    Raises ValueError if ``s``, ``r`` or ``z`` is missing or a value is not a number.
    """
    path = Path(path)
    header, rows = _read_csv(path)
    missing = [c for c in PROFILE_REQUIRED if c not in header]
    if missing:
        raise ValueError(f"{path}: not a profile table, missing column(s) {missing}")
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        try:
            out[name] = np.array(
                [np.nan if row[j].strip() == "" else float(row[j]) for row in rows],
                dtype=float,
            )
        except ValueError as exc:
            raise ValueError(f"{path}: column {name!r}: {exc}") from None
    return out


# --------------------------------------------------------------------------------------
# Generic tables (timeseries.csv, sweep.csv)
# --------------------------------------------------------------------------------------
def write_csv_table(
    path: str | os.PathLike,
    rows: Iterable[Mapping[str, Any]],
    columns: Sequence[str] | None = None,
) -> Path:
    """Write a list of row dicts as CSV.

    ``columns`` fixes the column order; a row key not in ``columns`` is an error, a
    missing key (or None/NaN) is an empty field. With ``columns=None`` the columns are
    the union of the rows' keys in first-seen order. Cells are formatted as described
    in the module docstring (exact floats, true/false, empty for missing).
    """
    path = Path(path)
    rows = list(rows)
    if columns is None:
        cols: list[str] = []
        for row in rows:
            cols.extend(k for k in row if k not in cols)
    else:
        cols = list(columns)
        known = set(cols)
        for i, row in enumerate(rows):
            extra = [k for k in row if k not in known]
            if extra:
                raise ValueError(
                    f"{path}: row {i} has keys {extra} not among the columns {cols}"
                )
    if len(set(cols)) != len(cols):
        raise ValueError(f"{path}: duplicate column names {cols}")
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(cols)
        for row in rows:
            writer.writerow([_format_cell(row.get(c)) for c in cols])
    return path


def write_timeseries_csv(
    path: str | os.PathLike,
    rows: Iterable[Mapping[str, Any]],
    columns: Sequence[str] | None = None,
) -> Path:
    """Write timeseries.csv (one row dict per step).

    ``columns=None`` means :data:`TIMESERIES_COLUMNS` followed by any other keys the
    rows carry (first-seen order). See :func:`write_csv_table`.
    """
    rows = list(rows)
    if columns is None:
        cols = list(TIMESERIES_COLUMNS)
        for row in rows:
            cols.extend(k for k in row if k not in cols)
        columns = cols
    return write_csv_table(path, rows, columns)


def read_csv_table(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a CSV table into a dict of column name -> array (header order).

    Column types are inferred: int (all cells int literals), bool (all true/false;
    float 1/0/NaN if some cells are empty), float (numbers, empty -> NaN), else str.
    """
    path = Path(path)
    header, rows = _read_csv(path)
    return {name: _parse_column([row[j] for row in rows]) for j, name in enumerate(header)}
