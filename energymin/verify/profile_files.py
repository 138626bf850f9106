"""Reading profiles: energymin run folders and other codes' profile files.

:func:`read_profile` reads an energymin output folder (``summary.json`` and
``profile.csv``) or a CSV / whitespace-separated text file written by another
code (with or without a header; ``#`` and ``%`` comment lines), applies the
declared conventions (length unit, ``--flip-z``, ``--psi-sign``,
``--H-sign``, ``--order``) and returns a :class:`ProfileData` in nm, pole
first.  docs/compare.md has the rules on columns, order and units.
"""

from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy

from energymin.output.runs import read_run
from energymin.output.names import PROFILE_FILE, SUMMARY_FILE

__all__ = [
    "CompareInputError",
    "ProfileData",
    "read_profile",
    "parse_columns",
    "node_angles",
    "KNOWN_COLUMNS",
    "DEFAULT_COLUMNS",
    "ORDERS",
    "SKIP_NAMES",
]

#: Column names :func:`read_profile` uses (case-insensitive); others are ignored.
#: H is read only to check its sign convention against r, z (never used in a number).
KNOWN_COLUMNS = ("s", "r", "z", "psi", "phi", "C", "H")
#: Other codes' names for energymin's columns: used only to suggest --columns
#: in an error message, never to read a file (the lab's codes write x, y for r, z).
_ALIASES = {"x": "r", "rho": "r", "radius": "r", "y": "z", "height": "z", "h": "H", "c": "C",
            "s": "s", "r": "r", "z": "z", "psi": "psi", "phi": "phi"}
#: Orders a profile file may be declared in (``--order``).
ORDERS = ("auto", "pole-first", "edge-first")
#: Column order of a header-less file when ``columns`` is not given.
DEFAULT_COLUMNS = ("r", "z")
#: Names in ``columns`` that mark a column to skip.
SKIP_NAMES = ("_", "-", "")


class CompareInputError(ValueError):
    """Bad input to a comparison: an unreadable file, a missing column, a bad option.

    The message names the file (or option) and what was wrong.
    """


@dataclass(frozen=True)
class ProfileData:
    """A profile read from a run folder or a foreign file, in nm, pole first.

    Attributes
    ----------
    s : (n,) float
        Arclength from the pole, nm (the file's column, or the cumulative
        polyline length when absent).
    r, z : (n,) float
        Node coordinates, nm; z outward (+z away from the cortex).
    psi : (n,) float
        Tangent angle at the nodes, rad (the file's column, or recomputed
        from r, z as energymin defines it: the mean of the two adjacent
        segment angles, 0 at the pole and at the edge).
    phi : (n,) float or None
        Bound-linker fraction at the nodes, when the input has it.
    source : str
        The path read.
    C : (n,) float or None
        Spontaneous curvature at the nodes, 1/nm, when the input has it.
    scene : dict or None
        ``summary.json["scene"]`` of a run folder.
    summary : dict or None
        The whole ``summary.json`` of a run folder.
    notes : tuple of str
        What was done to the input (reversed, converted, ...).
    H : (n,) float or None
        Mean curvature at the nodes, 1/nm, when the input has it (read to
        check its sign against r, z; not used in any number).
    warnings : tuple of str
        What looks wrong in the input (a declared order the data contradict).
    columns : tuple of str
        The columns taken from the input (lower case; ``h`` and ``c`` for H and C).
    length_unit : float
        The nm per length unit applied.
    """

    s: numpy.ndarray
    r: numpy.ndarray
    z: numpy.ndarray
    psi: numpy.ndarray
    phi: numpy.ndarray | None
    source: str
    C: numpy.ndarray | None = None
    scene: dict | None = None
    summary: dict | None = None
    notes: tuple = field(default_factory=tuple)
    H: numpy.ndarray | None = None
    warnings: tuple = field(default_factory=tuple)
    columns: tuple = field(default_factory=tuple)
    length_unit: float = 1.0

    @property
    def n(self):
        """Number of nodes."""
        return self.r.size


def parse_columns(columns, where="--columns"):
    """Normalise a column list ("r,z" or a sequence) to lower-case names."""
    if columns is None:
        return None
    if isinstance(columns, str):
        names = [c.strip() for c in columns.split(",")]
    else:
        names = [str(c).strip() for c in columns]
    names = [c if c in SKIP_NAMES else c.lower() for c in names]
    known = {k.lower() for k in KNOWN_COLUMNS}
    used = [c for c in names if c not in SKIP_NAMES]
    bad = [c for c in used if c not in known]
    if bad:
        raise CompareInputError(
            f"{where}: unknown column name(s) {bad}; allowed: {', '.join(KNOWN_COLUMNS)} "
            f"or _ to skip a column"
        )
    if len(set(used)) != len(used):
        raise CompareInputError(f"{where}: a column is named twice in {columns!r}")
    for need in ("r", "z"):
        if need not in used:
            raise CompareInputError(f"{where}: must name the {need} column (got {columns!r})")
    return names


def _is_number(token):
    try:
        float(token)
    except ValueError:
        return False
    return True


_UNIT = re.compile(r"\s*[\(\[][^\)\]]*[\)\]]")


def _header_names(line, comma):
    """Lower-case column names of a header line; unit suffixes "(nm)", "[nm]" dropped."""
    line = _UNIT.sub("", line)
    tokens = _split(line, comma) if comma else line.split()
    return [t.strip().strip('"').strip("'").lower() for t in tokens]


def _split(line, comma):
    if comma:
        return [t.strip() for t in line.split(",")]
    return line.split()


def _read_table(path, columns):
    """Read a text/CSV table: dict of lower-case column name -> (n,) float."""
    try:
        with open(path, encoding="utf-8-sig") as fh:
            lines = fh.read().splitlines()
    except FileNotFoundError:
        raise CompareInputError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise CompareInputError(f"{path}: is a folder but not an energymin run folder "
                                f"(no summary.json and profile.csv)") from None
    except UnicodeDecodeError:
        raise CompareInputError(f"{path}: not a text file (not UTF-8)") from None
    except OSError as exc:
        raise CompareInputError(f"{path}: cannot read: {exc.strerror}") from None

    comments = []  # (lineno, text) of comment lines before the first data line
    data = []  # (lineno, text)
    for lineno, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text:
            continue
        if text[0] in "#%":
            if not data:
                comments.append((lineno, text))
            continue
        data.append((lineno, text))
    if not data:
        raise CompareInputError(f"{path}: no data rows")
    comma = "," in data[0][1]

    header = None
    header_line = None  # (lineno, text as written)
    first = _split(data[0][1], comma)
    if not all(_is_number(t) for t in first if t != ""):
        header = _header_names(data[0][1], comma)
        header_line = data[0]
        data = data[1:]
    elif comments:
        # numpy.savetxt(header=...) and MATLAB scripts write '# r z' / '% r,z'.
        lineno, raw = comments[-1]
        body = raw.lstrip("#%").strip()
        cand = [t for t in _header_names(body, "," in body) if t]
        # One word per column (unit suffixes removed): a header; else prose.
        if cand and not any(_is_number(t) or len(t.split()) > 1 for t in cand):
            if "r" in cand and "z" in cand:
                header, header_line = cand, (lineno, raw)
            elif len(cand) == len(first) and columns is None:
                # One name per column: a header that does not name r and z.
                # Reading the file as r, z in order would be a guess.
                _header_error(path, lineno, raw, cand)
    if not data:
        raise CompareInputError(f"{path}: a header but no data rows")

    rows = []
    width = None
    for lineno, text in data:
        fields = _split(text, comma)
        if width is None:
            width = len(fields)
        elif len(fields) != width:
            raise CompareInputError(f"{path}, line {lineno}: {len(fields)} fields, expected {width}")
        try:
            rows.append([math.nan if t == "" else float(t) for t in fields])
        except ValueError:
            raise CompareInputError(f"{path}, line {lineno}: a field is not a number: {text!r}") from None
    table = numpy.array(rows, dtype=float)

    if columns is not None:
        names = columns
        if len(names) > width:
            raise CompareInputError(
                f"{path}: --columns names {len(names)} columns, the file has {width}"
            )
    elif header is not None:
        names = header
        if len(names) != width:
            raise CompareInputError(f"{path}: the header names {len(names)} columns, the rows have {width}")
        if "r" not in names or "z" not in names:
            _header_error(path, header_line[0], header_line[1], names)
    else:
        names = list(DEFAULT_COLUMNS)
        if width < len(names):
            raise CompareInputError(
                f"{path}: {width} column(s) and no header; need at least r and z "
                f"(default order {','.join(DEFAULT_COLUMNS)}, or give --columns)"
            )
    out = {}
    for j, name in enumerate(names):
        if name in SKIP_NAMES or name in out:
            continue
        out[name] = table[:, j]
    return out


def _header_error(path, lineno, text, names):
    """Raise the error of a header line that does not name both r and z."""
    missing = [c for c in ("r", "z") if c not in names]
    what = "neither r nor z" if len(missing) == 2 else f"no {missing[0]} column"
    guess = [_ALIASES.get(n, "_") for n in names]
    hint = ""
    if "r" in guess and "z" in guess and len(set(g for g in guess if g != "_")) == len([g for g in guess if g != "_"]):
        hint = f" (from the names: --columns {','.join(guess)}; check it, and the signs: docs/compare.md)"
    raise CompareInputError(
        f"{path}, line {lineno}: the header {text!r} names {what}; compare needs r and z "
        f"(also reads s, psi, H, C, phi): name the file's columns in order with --columns, "
        f"e.g. --columns r,z or --columns s,_,r,z{hint}"
    )


def node_angles(psi_seg):
    """energymin's node angles from segment angles: (m,) -> (m+1,), 0 at both ends."""
    mid = 0.5 * (psi_seg[:-1] + psi_seg[1:])
    return numpy.concatenate([[0.0], mid, [0.0]])


def read_profile(path, length_unit=1.0, columns=None, flip_z=False, psi_sign=1, H_sign=1, order="auto"):
    """Read a profile from a run folder or a profile file.

    Parameters
    ----------
    path : str or os.PathLike
        An energymin output folder (``profile.csv`` and ``summary.json``),
        or a CSV / whitespace-separated text file.  Lines starting with '#'
        or '%' are comments; the header is the first non-comment line when
        it is not numeric, else the last comment line before the data when
        it names r and z (numpy.savetxt, MATLAB).  Names are
        case-insensitive; s, r, z, psi, phi and C are used, r and z are
        required, other columns are ignored.
    length_unit : float
        nm per unit of length in the input: r, z and s are multiplied by it
        (e.g. a non-dimensional BVP solution in units of R = 200 nm:
        ``length_unit=200``).  psi and phi are untouched; C is divided by it.
    columns : str or sequence of str, optional
        Names of the file's columns in order ("s,r,z" or ["r", "z"]; "_"
        skips a column).  Overrides any header.  A file with no header and
        no ``columns`` is read as r, z (then ignored columns).  Not used for
        run folders.
    flip_z : bool
        The file's z points into the cell: z -> -z (profile files only).
    psi_sign : {1, -1}
        -1: the file's psi is measured the other way: psi -> -psi.
    H_sign : {1, -1}
        -1: the file's H and C have the opposite sign to energymin's (e.g.
        H = +(psi' + sin psi / r)/2): H, C -> -H, -C.
    order : {"auto", "pole-first", "edge-first"}
        "auto": the end with the smaller r is the pole.  Declared otherwise,
        the file is taken in that order, and a warning says so when its r
        contradicts it.  The declarations apply to profile files, not to
        run folders (energymin's own convention); docs/compare.md has the
        conventions of the seed's and the lab's codes.

    Returns
    -------
    ProfileData
        Arrays (n,) from the pole (the end with the smaller r) to the edge;
        a profile given edge first is reversed (and its s re-measured from
        the pole).

    Raises
    ------
    CompareInputError
        Unreadable file, missing r or z column, too few rows, NaN in r or z,
        negative r, a bad ``length_unit`` or ``columns``.
    """
    source = os.fspath(path)
    try:
        length_unit = float(length_unit)
    except (TypeError, ValueError):
        raise CompareInputError(f"{source}: length unit {length_unit!r} is not a number") from None
    if not (math.isfinite(length_unit) and length_unit > 0):
        raise CompareInputError(f"{source}: length unit must be a finite number > 0 (got {length_unit})")
    names = parse_columns(columns)
    if order not in ORDERS:
        raise CompareInputError(f"--order {order!r}: one of {', '.join(ORDERS)}")
    for option, v in (("--psi-sign", psi_sign), ("--H-sign", H_sign)):
        if v not in (1, -1):
            raise CompareInputError(f"{option} {v!r}: 1 or -1")
    notes = []
    warnings = []
    scene = summary = None
    p = Path(source)
    folder = p.is_dir()
    if folder:
        try:
            run = read_run(p)
        except (FileNotFoundError, ValueError, RecursionError, csv.Error) as exc:
            # JSONDecodeError and UnicodeDecodeError are ValueErrors; name the file when
            # the reader's message does not
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            if str(p) not in text:
                text = f"{p}: a file of the run folder is not readable ({text})"
            raise CompareInputError(text) from None
        if run.summary.get("scene") is not None and not isinstance(run.summary["scene"], dict):
            raise CompareInputError(f"{p / SUMMARY_FILE}: 'scene' is not a JSON object")
        scene = run.scene or None
        summary = run.summary
        cols = {k.lower(): numpy.asarray(v, float) for k, v in run.profile.items()}
        for need in ("r", "z"):
            if need not in cols:
                raise CompareInputError(f"{p / PROFILE_FILE}: missing column {need!r}")
    else:
        cols = _read_table(source, names)
    r = numpy.asarray(cols["r"], float)
    z = numpy.asarray(cols["z"], float)
    if r.size < 3:
        raise CompareInputError(f"{source}: {r.size} rows; a profile needs at least 3 nodes")
    if not (numpy.all(numpy.isfinite(r)) and numpy.all(numpy.isfinite(z))):
        raise CompareInputError(f"{source}: r and z must be finite numbers on every row")
    if numpy.any(r < 0):
        raise CompareInputError(f"{source}: negative r (min {r.min():g}); r is the distance from the axis")

    def col(name):
        v = cols.get(name)
        if v is None:
            return None
        v = numpy.asarray(v, float)
        return None if numpy.all(numpy.isnan(v)) else v

    s, psi, phi, C, H = col("s"), col("psi"), col("phi"), col("c"), col("h")
    taken = tuple(k for k in ("s", "r", "z", "psi", "phi", "c", "h") if col(k) is not None or k in ("r", "z"))
    if folder:
        order = "auto"  # energymin's folders are pole first; declarations are for other codes' files
    if order == "pole-first" and r[-1] < r[0]:
        warnings.append(f"{source}: declared pole first (--order pole-first) but r decreases from the first row "
                        f"({r[0]:.4g}) to the last ({r[-1]:.4g}): the file looks edge first (--order edge-first)")
    if order == "edge-first" and r[0] < r[-1]:
        warnings.append(f"{source}: declared edge first (--order edge-first) but r increases from the first row "
                        f"({r[0]:.4g}) to the last ({r[-1]:.4g}): the file looks pole first (--order pole-first)")
    if (order == "auto" and r[-1] < r[0]) or order == "edge-first":
        r, z = r[::-1], z[::-1]
        s = None if s is None else s[::-1]
        psi = None if psi is None else psi[::-1]
        phi = None if phi is None else phi[::-1]
        C = None if C is None else C[::-1]
        H = None if H is None else H[::-1]
        notes.append("given edge to pole: reversed" + (" (declared)" if order == "edge-first" else ""))
    if folder and (flip_z or psi_sign == -1 or H_sign == -1):
        notes.append("declared conventions (--flip-z, --psi-sign, --H-sign) not applied: an energymin run folder")
    if not folder:
        if flip_z:
            z = -z
            notes.append("z flipped (--flip-z): the file's z points into the cell")
        if psi_sign == -1 and psi is not None:
            psi = -psi
            notes.append("psi negated (--psi-sign -1)")
        if H_sign == -1:
            H = None if H is None else -H
            C = None if C is None else -C
            notes.append("H and C negated (--H-sign -1)")
    if length_unit != 1.0:
        r, z = r * length_unit, z * length_unit
        s = None if s is None else s * length_unit
        C = None if C is None else C / length_unit
        H = None if H is None else H / length_unit
        notes.append(f"lengths multiplied by {length_unit:g} nm")
    seg = numpy.hypot(numpy.diff(r), numpy.diff(z))
    if s is None:
        s = numpy.concatenate([[0.0], numpy.cumsum(seg)])
    else:
        s = numpy.abs(s - s[0])
    if psi is None:
        # Node angles of the distinct nodes; a repeated node takes its twin's.
        distinct = numpy.flatnonzero(numpy.concatenate([[True], seg > 0]))
        seg_psi = numpy.unwrap(numpy.arctan2(numpy.diff(z[distinct]), numpy.diff(r[distinct])))
        owner = numpy.cumsum(numpy.concatenate([[True], seg > 0])) - 1
        psi = node_angles(seg_psi)[owner] if distinct.size > 1 else numpy.zeros(r.shape)
        notes.append("psi recomputed from r, z")
    return ProfileData(
        s=numpy.ascontiguousarray(s), r=numpy.ascontiguousarray(r), z=numpy.ascontiguousarray(z),
        psi=numpy.ascontiguousarray(psi), phi=None if phi is None else numpy.ascontiguousarray(phi),
        source=source, C=None if C is None else numpy.ascontiguousarray(C),
        scene=scene, summary=summary, notes=tuple(notes),
        H=None if H is None else numpy.ascontiguousarray(H), warnings=tuple(warnings), columns=taken,
        length_unit=length_unit,
    )
