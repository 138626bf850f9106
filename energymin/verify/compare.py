"""Compare two axisymmetric profiles: ``energymin compare A B``.

A and B are energymin output folders (``energymin run`` or ``energymin bvp``:
``summary.json`` and ``profile.csv``) or profile files written by other codes
(CSV or whitespace-separated text, with or without a header).  The
comparison reports

* the pole height of each and their difference (absolute and relative),
* the maximum normal distance between the two profiles (the symmetric
  distance between the polylines) and the same relative to z_max,
* the neck radius of each (None without an overhang) and the difference,
* the energy of each profile evaluated by energymin's discrete energy for
  one scene, term by term, and the patch area of each.

See docs/compare.md for the formats, the rules on columns, order and units,
and exactly how the energy of a foreign profile is evaluated.

Python API (used by :mod:`energymin.verify.bvp` too): :func:`read_profile`,
:func:`max_normal_distance`, :func:`discrete_energy`, :func:`compare_runs`,
:func:`format_table`, :func:`plot_compare`.
"""

from __future__ import annotations

import csv
import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy
from scipy.spatial import cKDTree

from energymin.physics import closed_forms
from energymin.physics import model
from energymin.output.folders import output_file_problem
from energymin.output.formats import write_json
from energymin.output.names import PROFILE_FILE, SUMMARY_FILE
from energymin.output.runs import read_run
from energymin.output.plot import zoom_radius
from energymin.scene import Scene, SceneError, load_scene, scene_from_dict
from energymin.solvers.equilibrium import neck_radius
from energymin.physics.fields import CoatStep, MaterialField, ScaledCoat, UniformField
from energymin.physics.profile import angles_from_points, build_profile
from energymin.physics.units import KBT

__all__ = [
    "CompareInputError",
    "ProfileData",
    "read_profile",
    "max_normal_distance",
    "discrete_energy",
    "compare_runs",
    "exceeded",
    "format_table",
    "plot_compare",
    "convention_warnings",
    "unit_warnings",
    "KNOWN_COLUMNS",
    "DEFAULT_COLUMNS",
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
#: Pairs (points x segments) per chunk of the brute-force distance.
_CHUNK_PAIRS = 2_000_000
#: Above this many pairs the distance uses a k-d tree on subdivided segments.
_BRUTE_MAX_PAIRS = 40_000_000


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


# --------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------
def _parse_columns_option(columns, where="--columns"):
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


def _node_angles(psi_seg):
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
    names = _parse_columns_option(columns)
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
        psi = _node_angles(seg_psi)[owner] if distinct.size > 1 else numpy.zeros(r.shape)
        notes.append("psi recomputed from r, z")
    return ProfileData(
        s=numpy.ascontiguousarray(s), r=numpy.ascontiguousarray(r), z=numpy.ascontiguousarray(z),
        psi=numpy.ascontiguousarray(psi), phi=None if phi is None else numpy.ascontiguousarray(phi),
        source=source, C=None if C is None else numpy.ascontiguousarray(C),
        scene=scene, summary=summary, notes=tuple(notes),
        H=None if H is None else numpy.ascontiguousarray(H), warnings=tuple(warnings), columns=taken,
        length_unit=length_unit,
    )


# --------------------------------------------------------------------------------------
# Distance between polylines
# --------------------------------------------------------------------------------------
def _points_to_segments_brute(px, py, ax, ay):
    """Distance of each point to the nearest segment of a polyline, chunked: (m,)."""
    x0, y0 = ax[:-1], ay[:-1]
    dx, dy = numpy.diff(ax), numpy.diff(ay)
    len2 = dx * dx + dy * dy
    len2 = numpy.where(len2 > 0, len2, 1.0)  # a zero-length segment: t = 0, its endpoint
    out = numpy.empty(px.size)
    rows = max(1, _CHUNK_PAIRS // max(1, dx.size))
    for i in range(0, px.size, rows):
        qx = px[i:i + rows, None] - x0
        qy = py[i:i + rows, None] - y0
        t = numpy.clip((qx * dx + qy * dy) / len2, 0.0, 1.0)
        ex, ey = qx - t * dx, qy - t * dy
        out[i:i + rows] = numpy.sqrt(numpy.min(ex * ex + ey * ey, axis=1))
    return out


def _points_to_segments_tree(px, py, ax, ay):
    """The same as :func:`_points_to_segments_brute`, with a k-d tree: (m,).

    Segments are split into collinear pieces no longer than ``L0`` (which
    leaves the polyline unchanged); a piece within distance d of a point has
    its midpoint within d + L0/2, and the nearest piece midpoint bounds d
    from above, so the pieces in that ball are exactly the candidates.
    """

    dx, dy = numpy.diff(ax), numpy.diff(ay)
    L = numpy.hypot(dx, dy)
    positive = L[L > 0]
    if positive.size == 0:
        return numpy.hypot(px - ax[0], py - ay[0])
    L0 = max(float(numpy.median(positive)), float(L.sum()) / (8.0 * L.size))
    pieces = numpy.maximum(1, numpy.ceil(L / L0).astype(int))
    seg = numpy.repeat(numpy.arange(L.size), pieces)
    first = numpy.concatenate([[0], numpy.cumsum(pieces)[:-1]])
    k = numpy.arange(seg.size) - numpy.repeat(first, pieces)
    f0 = k / pieces[seg]
    f1 = (k + 1) / pieces[seg]
    x0 = ax[seg] + f0 * dx[seg]
    y0 = ay[seg] + f0 * dy[seg]
    sx = (f1 - f0) * dx[seg]
    sy = (f1 - f0) * dy[seg]
    half = 0.5 * numpy.hypot(sx, sy)
    tree = cKDTree(numpy.column_stack([x0 + 0.5 * sx, y0 + 0.5 * sy]))
    pts = numpy.column_stack([px, py])
    d_mid, _ = tree.query(pts)
    radius = d_mid + half.max() * (1.0 + 1e-12) + 1e-300
    balls = tree.query_ball_point(pts, radius)
    counts = numpy.fromiter((len(b) for b in balls), int, count=len(balls))
    j = numpy.fromiter((i for b in balls for i in b), int, count=int(counts.sum()))
    owner = numpy.repeat(numpy.arange(px.size), counts)
    len2 = sx[j] ** 2 + sy[j] ** 2
    len2 = numpy.where(len2 > 0, len2, 1.0)
    qx, qy = px[owner] - x0[j], py[owner] - y0[j]
    t = numpy.clip((qx * sx[j] + qy * sy[j]) / len2, 0.0, 1.0)
    d2 = (qx - t * sx[j]) ** 2 + (qy - t * sy[j]) ** 2
    best = numpy.full(px.size, numpy.inf)
    numpy.minimum.at(best, owner, d2)
    return numpy.sqrt(best)


def _points_to_polyline(px, py, ax, ay, method="auto"):
    if method == "brute" or (method == "auto" and px.size * (ax.size - 1) <= _BRUTE_MAX_PAIRS):
        return _points_to_segments_brute(px, py, ax, ay)
    return _points_to_segments_tree(px, py, ax, ay)


def max_normal_distance(ra, za, rb, zb, method="auto"):
    """Symmetric distance between two polylines (the Hausdorff distance), nm.

    For each vertex of one profile, the distance to the nearest point on the
    other's segments; the largest over the vertices of both.  It is the
    largest gap normal to either profile (at a vertex, the nearest point on
    the other curve is reached along that curve's normal, or at its end).

    Parameters
    ----------
    ra, za : (m,) float
        Nodes of profile A, nm.
    rb, zb : (k,) float
        Nodes of profile B, nm.
    method : {"auto", "brute", "tree"}
        "brute": all vertex-segment pairs, vectorised in chunks of about
        2e6 pairs; "tree": a k-d tree on subdivided segments (exact as
        well), for large inputs; "auto" takes the tree above 4e7 pairs.

    Returns
    -------
    float
    """
    ra, za, rb, zb = (numpy.asarray(v, float).ravel() for v in (ra, za, rb, zb))
    if ra.size != za.size or rb.size != zb.size:
        raise ValueError("r and z of a profile must have the same length")
    if ra.size < 2 or rb.size < 2:
        raise ValueError("each profile needs at least two nodes")
    d_ab = _points_to_polyline(ra, za, rb, zb, method)
    d_ba = _points_to_polyline(rb, zb, ra, za, method)
    return float(max(d_ab.max(), d_ba.max()))


# --------------------------------------------------------------------------------------
# Discrete energy
# --------------------------------------------------------------------------------------
def _as_scene(scene):

    if scene is None or isinstance(scene, Scene):
        return scene
    if isinstance(scene, Mapping):
        return scene_from_dict(scene)
    return load_scene(scene)


def _polyline(r, z):
    """The nodes energymin evaluates: pole on the axis, no repeated nodes.

    Returns ``idx`` ((m,) indices of the input nodes used, -1 for an added
    pole node), the node arrays r, z ((m,)), and notes (list of str).
    """
    r = numpy.asarray(r, float)
    z = numpy.asarray(z, float)
    notes = []
    idx = numpy.arange(r.size)
    seg = numpy.hypot(numpy.diff(r), numpy.diff(z))
    if numpy.any(seg <= 0):
        keep = numpy.concatenate([[True], seg > 0])
        notes.append(f"{int((~keep).sum())} repeated node(s) dropped")
        idx, r, z = idx[keep], r[keep], z[keep]
    if r[0] > 0:
        notes.append(f"pole node (0, z[0]) added: the profile starts at r = {r[0]:.3g} nm")
        idx = numpy.concatenate([[-1], idx])
        r = numpy.concatenate([[0.0], r])
        z = numpy.concatenate([[z[0]], z])
    return idx, r, z, notes


def _phi_field(scene, prof, phi_nodes):
    """The linker field on the area coordinate of ``prof``, and how it was chosen."""
    lk = scene.linkers
    if phi_nodes is not None:
        if hasattr(phi_nodes, "at"):
            return phi_nodes, "phi: given field"
        return _nodal_field(prof, phi_nodes), "phi: the profile's phi column on the area coordinate"
    if lk.phi is not None and scene.time is None:
        return UniformField(lk.phi), "phi: the scene's fixed phi"
    values = closed_forms.phi_eq(numpy.asarray(prof.z, float), lk.stiffness, lk.bond_length, lk.zeta, KBT, lk.bell)
    return _nodal_field(prof, values), "phi: the scene's steady state phi_eq(z) at the nodes"


def _nodal_field(prof, values):
    """A field on the area coordinate equal to ``values`` ((n,)) at the nodes.

    Nodes that share an area coordinate (a segment along the axis) keep the
    first value.
    """
    a = numpy.asarray(prof.a_node, float)
    first = numpy.concatenate([[True], numpy.diff(a) > 0])
    return MaterialField(a[first], numpy.asarray(values, float)[first])


def _coat(scene, prof, C_nodes):
    """The spontaneous-curvature field for ``scene``, and a note."""
    coat = model.coat_of(scene)
    if coat is not None or scene.curvature is None:
        return coat, None
    # Kinetics: C = g(a) sigma(a) on the coat, g = gamma [PS] from the run.
    if C_nodes is None:
        return None, "C: the scene's C follows the PS kinetics and the profile has no C column: C = 0"
    c = scene.curvature
    step = CoatStep(1.0, c.area, c.edge_width)
    sigma = numpy.asarray(step.at(prof.a_node), float)
    with numpy.errstate(divide="ignore", invalid="ignore"):
        g = numpy.where(sigma > 1e-300, numpy.asarray(C_nodes, float) / sigma, 0.0)
    g = numpy.nan_to_num(g)
    return ScaledCoat(step, _nodal_field(prof, g)), "C: the profile's C column (g = C / coat step)"


def _energy_and_profile(scene, r, z, phi=None, C=None):
    idx, rr, zz, notes = _polyline(r, z)
    psi, lengths = angles_from_points(rr, zz)
    prof = build_profile(psi, lengths)
    if abs(zz[-1]) > 1e-9 * max(float(numpy.max(numpy.abs(zz))), float(rr[-1]), 1e-300):
        notes.append(f"edge at z = {zz[-1]:.4g} nm, not on the cortex plane: heights taken relative to the edge")

    def on_nodes(v):
        if v is None or hasattr(v, "at"):
            return v
        v = numpy.asarray(v, float)
        if v.shape != numpy.asarray(r).shape:
            raise ValueError(f"field has shape {v.shape}, the profile has {numpy.asarray(r).shape}")
        v = v[numpy.maximum(idx, 0)]
        return None if numpy.any(numpy.isnan(v)) else v

    terms = {}
    term_notes = []
    if scene is not None:
        coat, note = _coat(scene, prof, on_nodes(C))
        if note:
            term_notes.append(note)
        phi_field = None
        if scene.linkers is not None:
            phi_field, note = _phi_field(scene, prof, on_nodes(phi))
            term_notes.append(note)
        terms = model.build_terms(scene, phi=phi_field, coat=coat)
        terms.pop("pole", None)  # pole-height control: a constraint, not physical energy
    parts = {name: float(fn(prof)) for name, fn in terms.items()}
    parts["total"] = float(sum(parts.values()))
    return parts, prof, notes + term_notes


def discrete_energy(scene, r, z, phi=None, C=None):
    """energymin's discrete energy of a polyline profile, term by term.

    The polyline is evaluated as it is: its segment angles and lengths
    (:func:`~energymin.physics.profile.angles_from_points`) make the
    :class:`~energymin.physics.profile.Profile` (:func:`~energymin.physics.profile.build_profile`,
    edge on z = 0), and each physical term of the scene
    (:func:`energymin.physics.model.build_terms`: bending, tension, pressure,
    force, linkers; never the pole-height constraint) is evaluated on it.
    The segment lengths are the polyline's own, not rescaled to the scene's
    area, so a profile whose patch area differs from ``membrane.area`` is
    evaluated faithfully (report the area next to it).  A pole node
    (0, z[0]) is added when the profile does not start on the axis, and
    repeated nodes are dropped.

    Parameters
    ----------
    scene : Scene, scene dict, or path to a scene file
    r, z : (n,) float
        Nodes from the pole to the edge, nm.
    phi : (n,) float, field with ``at(a)``, or None
        Bound-linker fraction at the nodes (interpolated on the area
        coordinate).  None: the scene's fixed phi, else its steady state
        phi_eq(z) at the nodes.  Unused without linkers.
    C : (n,) float or None
        Spontaneous curvature at the nodes, 1/nm, used only when the scene's
        C follows the PS kinetics (``curvature.value`` unset); otherwise the
        scene's coat step is used.

    Returns
    -------
    dict
        Energy of each term ("bending", "tension", and "pressure", "force",
        "linkers" when the scene has them) and "total", pN nm.
    """
    scene = _as_scene(scene)
    if scene is None:
        raise ValueError("discrete_energy needs a scene")
    parts, _, _ = _energy_and_profile(scene, r, z, phi, C)
    return parts


# --------------------------------------------------------------------------------------
# Conventions and units: what the data say about how a file was written
# --------------------------------------------------------------------------------------
#: Cosine similarity beyond which a column is taken to agree (or, negated, to
#: have the opposite sign); between -COS_AGREE and COS_AGREE it matches neither.
COS_AGREE = 0.5
#: Length factor (nm per file unit) beyond which an area is reported as a likely unit mistake.
UNIT_FACTOR = 3.0
#: Named length units, nm per unit.
_UNITS = ((0.1, "angstrom"), (1.0e3, "um"), (1.0e6, "mm"), (1.0e7, "cm"), (1.0e9, "m"))


def _cosine(a, b):
    """sum(a b) / sqrt(sum(a^2) sum(b^2)); 0 when either is zero."""
    den = float(numpy.sqrt(numpy.sum(a * a) * numpy.sum(b * b)))
    return 0.0 if den == 0 else float(numpy.sum(a * b)) / den


def _signal(v, frac=0.05):
    """Where |v| carries signal: above ``frac`` of its largest finite value."""
    v = numpy.asarray(v, float)
    ok = numpy.isfinite(v)
    top = float(numpy.max(numpy.abs(v[ok]))) if numpy.any(ok) else 0.0
    return ok & (numpy.abs(v) > frac * top) if top > 0 else numpy.zeros(v.shape, bool)


def _drive_sign(scene):
    """+1 or -1 when every load of the scene pushes one way along z; 0 otherwise."""
    signs = []
    if scene.curvature is not None and scene.curvature.value:
        signs.append(numpy.sign(scene.curvature.value))
    for table, key in (("pressure", "value"), ("force", "value"), ("pole", "height")):
        obj = getattr(scene, table)
        if obj is not None and getattr(obj, key):
            signs.append(numpy.sign(getattr(obj, key)))
    return int(signs[0]) if signs and all(v == signs[0] for v in signs) else 0


def _bulge(p):
    """The height of the point farthest from the edge's height, relative to it, nm."""
    dz = p.z - p.z[-1]
    return float(dz[numpy.argmax(numpy.abs(dz))])


def z_points_inward(p, scene=None, other=None):
    """Whether the data say that the z of ``p`` points into the cell, and why (or None).

    With a scene whose loads all push one way along z (curvature.value,
    pressure, force, pole height): ``p`` bulges the other way.  Without such
    a scene, against ``other`` (an energymin run folder): the two bulge to
    opposite sides of their edges.
    """
    bulge = _bulge(p)
    scale = max(float(numpy.max(numpy.abs(p.r))), 1e-300)
    if abs(bulge) <= 1e-6 * scale:
        return None
    drive = _drive_sign(scene) if scene is not None else 0
    if drive:
        if bulge * drive < 0:
            return (f"it bulges toward {'-' if bulge < 0 else '+'}z ({bulge:+.4g} nm from its edge) while every load "
                    f"of scene {scene.name!r} pushes toward {'+' if drive > 0 else '-'}z")
        return None
    if other is not None and other.summary is not None:
        ob = _bulge(other)
        if ob * bulge < 0 and abs(ob) > 1e-3 * abs(bulge):
            return (f"it bulges toward {'-' if bulge < 0 else '+'}z ({bulge:+.4g} nm from its edge), the energymin "
                    f"run {other.source} toward {'-' if ob < 0 else '+'}z ({ob:+.4g} nm)")
    return None


def convention_warnings(p, scene=None, label="A", other=None):
    """What the data of one profile show about its sign conventions: list of str.

    Checked on the profile as read (after any declared ``--flip-z``,
    ``--psi-sign``, ``--H-sign``), and in the frame where z points outward
    when the data say it does not (:func:`z_points_inward`: then ``--flip-z``
    is named, and the other checks are made as if it were given, so that the
    options named together are the ones that fix the file):

    - an H column against energymin's H of the polyline r, z (dual-cell
      curvatures, H > 0 for a cap toward +z): opposite sign (cosine
      similarity below -0.5 over the nodes where either is large) ->
      ``--H-sign -1``; twice energymin's (the sum of the principal
      curvatures) is reported; a column that matches neither is reported;
    - a psi column against the segment angles atan2(dz, dr) -> ``--psi-sign -1``;
    - a C column of the other sign than the scene's curvature.value on the
      coat -> ``--H-sign -1``.

    The last line names every option found together.
    """
    out, options = [], []
    who = f"{label} ({p.source})"
    inward = z_points_inward(p, scene, other)
    flip = -1.0 if inward else 1.0  # the frame of the checks below: z outward
    if inward:
        out.append(f"{who}: {inward}: its z appears to point into the cell; declare --flip-z")
        options.append("--flip-z")
    idx, rr, zz, _ = _polyline(p.r, p.z)
    used = idx >= 0
    if rr.size >= 4:
        psi_seg, lengths = angles_from_points(rr, zz)
        prof = build_profile(psi_seg, lengths)
        H_em = flip * numpy.asarray(prof.H, float)[used]
        nodes = idx[used]
        inner = numpy.zeros(nodes.size, bool)
        inner[3:-2] = True  # not the pole (a point force's ln r) nor the edge node
        after = " (with --flip-z)" if inward else ""
        if p.H is not None:
            H = p.H[nodes]
            sel = inner & (_signal(H) | _signal(H_em)) & numpy.isfinite(H)
            if numpy.count_nonzero(sel) >= 3:
                cos = _cosine(H[sel], H_em[sel])
                slope = float(numpy.sum(H[sel] * H_em[sel]) / max(numpy.sum(H_em[sel] ** 2), 1e-300))
                if cos < -COS_AGREE:
                    out.append(f"{who}: its H column has the opposite sign to energymin's H computed from its r, z"
                               f"{after} (cosine {cos:+.2f}): the file's H is +(psi' + sin psi / r)/2 or taken "
                               "with an inward normal (the lab's solve_bvp code); declare --H-sign -1 "
                               "(C is negated with it)")
                    options.append("--H-sign -1")
                elif cos > COS_AGREE and 1.7 < slope < 2.3:
                    out.append(f"{who}: its H column is {slope:.3g} x energymin's H from r, z: the sum of the "
                               "principal curvatures, not their mean (energymin: H = (c1 + c2)/2)")
                elif abs(cos) <= COS_AGREE:
                    out.append(f"{who}: its H column matches neither sign of energymin's H from r, z (cosine "
                               f"{cos:+.2f}): another definition, another length unit, or columns out of order "
                               "(--columns)")
        if "psi" in p.columns:
            psi_em = flip * _node_angles(psi_seg)[used]
            psi = p.psi[nodes]
            sel = inner & (_signal(psi_em) | _signal(psi))
            if numpy.count_nonzero(sel) >= 3:
                cos = _cosine(psi[sel], psi_em[sel])
                if cos < -COS_AGREE:
                    out.append(f"{who}: its psi column has the opposite sign to the tangent angle atan2(dz, dr) of "
                               f"its r, z{after} (cosine {cos:+.2f}): psi is measured the other way; declare "
                               "--psi-sign -1")
                    options.append("--psi-sign -1")
                elif abs(cos) <= COS_AGREE:
                    out.append(f"{who}: its psi column is not the tangent angle atan2(dz, dr) of its r, z (cosine "
                               f"{cos:+.2f}), nor its negative: another angle (from the z axis?) or columns out of "
                               "order (--columns)")
    c = scene.curvature if scene is not None else None
    if p.C is not None and c is not None and c.value and "--H-sign -1" not in options:
        on = _signal(p.C, 0.5)
        if numpy.any(on) and numpy.sign(numpy.mean(p.C[on])) == -numpy.sign(c.value):
            out.append(f"{who}: its C column has the other sign than the scene's curvature.value = {c.value:g} 1/nm "
                       "on the coat: declare --H-sign -1")
            options.append("--H-sign -1")
    if len(options) > 1:
        out.append(f"{who}: together: {' '.join(options)}")
    return out


def _unit_name(k):
    for nm, name in _UNITS:
        if 0.75 < k / nm < 1.33:
            return name
    return None


def unit_warnings(pa, pb, area_a, area_b, scene=None):
    """Areas and sizes that look like a unit mistake: list of str.

    - With a scene: a patch whose area is far from ``membrane.area`` (a
      length factor k = sqrt(scene area / area) beyond 3 either way): the
      factor, the unit it matches (angstrom, um, mm, cm, m) or the length a
      non-dimensional code would be scaled by, and the ``--length-unit``
      that would apply it.  A patch of another size gives the same
      warning; its wording says both.
    - A against B: all lengths of one k times the other's (the height
      of the bulge and the square root of the area agree on k, beyond 3):
      a unit mistake, with the option that fixes it.
    """
    out = []
    if scene is not None:
        A0 = float(scene.membrane.area)
        for label, p, area in (("A", pa, area_a), ("B", pb, area_b)):
            if not area > 0:
                continue
            k = float(numpy.sqrt(A0 / area))
            if k > UNIT_FACTOR or k < 1.0 / UNIT_FACTOR:
                name = _unit_name(k)
                unit = f"lengths in {name} instead of nm" if name else (
                    f"a non-dimensional profile in units of a length of {k:.4g} nm" if k > 1 else
                    f"lengths {1 / k:.4g} x too large")
                out.append(f"{label} ({p.source}): patch area {area:.4g} nm^2 is {area / A0:.3g} x the scene's "
                           f"membrane.area {A0:.4g} nm^2: a length factor {k:.4g} ({unit}?), or a patch of another "
                           f"size; if a unit, give --length-unit-{label.lower()} {k * p.length_unit:.6g}")
    za, zb = _bulge(pa), _bulge(pb)
    if za != 0 and zb != 0 and area_a > 0 and area_b > 0:
        kz = abs(za / zb)
        ka = float(numpy.sqrt(area_a / area_b))
        big, small, k = ("A", "B", kz) if kz > 1 else ("B", "A", 1.0 / kz)
        p = pb if small == "B" else pa
        told = any(w.startswith(f"{small} (") for w in out)
        if not told and k > UNIT_FACTOR and abs(numpy.log(kz / ka)) < numpy.log(1.3):
            name = _unit_name(k)
            out.append(f"{small}'s lengths are {k:.4g} x smaller than {big}'s (bulge height ratio {k:.4g}, "
                       f"sqrt of the area ratio {max(ka, 1 / ka):.4g})" + (f": {name} instead of nm?" if name else
                                                                         ": a unit or a length scale?")
                       + f" give --length-unit-{small.lower()} {k * p.length_unit:.6g}")
    return out


# --------------------------------------------------------------------------------------
# Comparison
# --------------------------------------------------------------------------------------
def _rel(a, b):
    """(b - a) / max(|a|, |b|); 0 when both are 0; None when either is None."""
    if a is None or b is None:
        return None
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else (b - a) / scale


def _segment_angles(p):
    _, rr, zz, _ = _polyline(p.r, p.z)
    psi, _ = angles_from_points(rr, zz)
    return rr, psi


def compare_runs(a, b, scene=None, length_unit_a=1.0, length_unit_b=1.0, columns=None):
    """Compare two profiles: heights, distance, neck radius, energy.

    Parameters
    ----------
    a, b : path or ProfileData
        Run folders or profile files (see :func:`read_profile`), or profiles
        already read.
    scene : Scene, scene dict, path to a scene file, or None
        The scene whose discrete energy both profiles are evaluated with.
        None: the scene of A's run folder, else B's; with neither, the
        energies are None and a note says so.
    length_unit_a, length_unit_b : float
        nm per length unit of each input (ignored for ProfileData inputs).
    columns : str or sequence, optional
        Column names of header-less (or mislabelled) files, for both inputs.

    Returns
    -------
    dict
        ``a``, ``b`` (sources); ``pole_height_a``, ``pole_height_b`` (z at the
        pole, nm), ``pole_height_diff`` (b - a, nm), ``pole_height_rel_diff``
        ((b - a) / max(|a|, |b|)); ``z_max_a``, ``z_max_b`` (nm);
        ``max_normal_distance`` (nm) and ``max_normal_distance_rel`` (over
        max(|z_max_a|, |z_max_b|)); ``neck_radius_a``, ``neck_radius_b``
        (nm or None without an overhang), ``neck_radius_diff`` (b - a or
        None); ``energy_a``, ``energy_b`` (dicts of pN nm per term and
        "total", or None), ``energy_diff`` (dict b - a per term),
        ``energy_rel_diff`` ((E_b - E_a) total over the larger of the two sums
        of |term|, or None); ``area_a``, ``area_b`` (nm^2, the polylines'
        revolved areas), ``scene_area`` and ``area_rel_mismatch_a`` /
        ``_b`` ((area - scene area) / scene area) when there is a scene;
        ``nodes_a``, ``nodes_b``; ``scene`` (its name or None) and
        ``notes`` (list of str).
    """
    pa = a if isinstance(a, ProfileData) else read_profile(a, length_unit_a, columns)
    pb = b if isinstance(b, ProfileData) else read_profile(b, length_unit_b, columns)
    notes = [f"A: {n}" for n in pa.notes] + [f"B: {n}" for n in pb.notes]
    sc = _as_scene(scene)
    scene_from = "--scene" if sc is not None else None
    if sc is None:

        for label, p in (("A", pa), ("B", pb)):
            if p.scene:
                sc = scene_from_dict(p.scene, source=f"{p.source}/summary.json[scene]")
                scene_from = f"the scene of {label} ({p.source})"
                break
    out: dict[str, Any] = {"a": pa.source, "b": pb.source, "scene": None if sc is None else sc.name}
    out["pole_height_a"] = float(pa.z[0])
    out["pole_height_b"] = float(pb.z[0])
    out["pole_height_diff"] = out["pole_height_b"] - out["pole_height_a"]
    out["pole_height_rel_diff"] = _rel(out["pole_height_a"], out["pole_height_b"])
    out["z_max_a"] = float(numpy.max(pa.z))
    out["z_max_b"] = float(numpy.max(pb.z))
    d = max_normal_distance(pa.r, pa.z, pb.r, pb.z)
    scale = max(abs(out["z_max_a"]), abs(out["z_max_b"]))
    out["max_normal_distance"] = d
    out["max_normal_distance_rel"] = d / scale if scale > 0 else None
    necks = []
    for p in (pa, pb):
        rr, psi = _segment_angles(p)
        necks.append(neck_radius(rr, psi))
    out["neck_radius_a"], out["neck_radius_b"] = necks
    out["neck_radius_diff"] = None if None in necks else necks[1] - necks[0]

    energies, areas = [], []
    for label, p in (("A", pa), ("B", pb)):
        parts, prof, enotes = _energy_and_profile(sc, p.r, p.z, p.phi, p.C)
        areas.append(float(prof.area))
        energies.append(parts if sc is not None else None)
        notes.extend(f"{label}: {n}" for n in enotes)
    out["energy_a"], out["energy_b"] = energies
    if sc is not None:
        ea, eb = energies
        out["energy_diff"] = {k: eb[k] - ea[k] for k in ea if k in eb}
        mag = max(sum(abs(v) for k, v in e.items() if k != "total") for e in energies)
        out["energy_rel_diff"] = 0.0 if mag == 0 else (eb["total"] - ea["total"]) / mag
        notes.insert(0, f"energies: energymin's discrete energy for scene {sc.name!r} ({scene_from})")
    else:
        out["energy_diff"] = None
        out["energy_rel_diff"] = None
        notes.insert(0, "energies omitted: no scene (give --scene, or compare a run folder)")
    out["area_a"], out["area_b"] = areas
    if sc is not None:
        A0 = float(sc.membrane.area)
        out["scene_area"] = A0
        out["area_rel_mismatch_a"] = (areas[0] - A0) / A0
        out["area_rel_mismatch_b"] = (areas[1] - A0) / A0
    else:
        out["scene_area"] = out["area_rel_mismatch_a"] = out["area_rel_mismatch_b"] = None
    out["nodes_a"], out["nodes_b"] = pa.n, pb.n
    out["notes"] = notes
    warnings = list(pa.warnings) + list(pb.warnings)
    warnings += convention_warnings(pa, sc, "A", pb) + convention_warnings(pb, sc, "B", pa)
    warnings += unit_warnings(pa, pb, areas[0], areas[1], sc)
    za, zb = _bulge(pa), _bulge(pb)
    if (not any("--flip-z" in w for w in warnings) and za * zb < 0
            and min(abs(za), abs(zb)) > 1e-3 * max(abs(za), abs(zb))):
        warnings.append(f"A and B bulge to opposite sides of their edges ({za:+.4g} and {zb:+.4g} nm): one of them "
                        "has z pointing into the cell; declare --flip-z for that file")
    out["warnings"] = warnings
    return out


def exceeded(result, tolerance):
    """The checks of ``result`` beyond a relative ``tolerance``: list of str.

    Checked: |pole_height_rel_diff|, max_normal_distance_rel and
    |energy_rel_diff| (the last when there are energies).
    """
    bad = []
    for key in ("pole_height_rel_diff", "max_normal_distance_rel", "energy_rel_diff"):
        v = result.get(key)
        if v is not None and abs(v) > tolerance:
            bad.append(f"{key} = {abs(v):.3g} > {tolerance:g}")
    return bad


# --------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------
def _f(v, fmt=".6g"):
    if v is None:
        return "-"
    return format(v, fmt)


def format_table(result):
    """A readable text table of :func:`compare_runs`' result."""
    rows = [
        ("", "A", "B", "B - A", "relative"),
        ("nodes", str(result["nodes_a"]), str(result["nodes_b"]), "", ""),
        ("pole height (nm)", _f(result["pole_height_a"]), _f(result["pole_height_b"]),
         _f(result["pole_height_diff"], ".4g"), _f(result["pole_height_rel_diff"], ".3e")),
        ("z_max (nm)", _f(result["z_max_a"]), _f(result["z_max_b"]),
         _f(result["z_max_b"] - result["z_max_a"], ".4g"), ""),
        ("neck radius (nm)", _f(result["neck_radius_a"]), _f(result["neck_radius_b"]),
         _f(result["neck_radius_diff"], ".4g"), ""),
        ("area (nm^2)", _f(result["area_a"]), _f(result["area_b"]),
         _f(result["area_b"] - result["area_a"], ".4g"), ""),
    ]
    ea, eb = result["energy_a"], result["energy_b"]
    if ea is not None and eb is not None:
        for k in ea:
            rel = _f(result["energy_rel_diff"], ".3e") if k == "total" else ""
            rows.append((f"energy {k} (pN nm)", _f(ea[k]), _f(eb.get(k)), _f(result["energy_diff"].get(k), ".4g"), rel))
    widths = [max(len(r[j]) for r in rows) for j in range(5)]
    lines = [f"A: {result['a']}", f"B: {result['b']}"]
    for i, r in enumerate(rows):
        lines.append("  ".join(c.ljust(widths[0]) if j == 0 else c.rjust(widths[j]) for j, c in enumerate(r)).rstrip())
        if i == 0:
            lines.append("-" * len(lines[-1]))
    lines.append(
        f"max normal distance: {_f(result['max_normal_distance'], '.4g')} nm"
        f" ({_f(result['max_normal_distance_rel'], '.3e')} of z_max)"
    )
    if result.get("scene_area") is not None:
        lines.append(
            f"scene area {result['scene_area']:.6g} nm^2; area mismatch A {result['area_rel_mismatch_a']:+.3e}, "
            f"B {result['area_rel_mismatch_b']:+.3e}"
        )
    lines.extend(f"note: {n}" for n in result["notes"])
    lines.extend(f"warning: {w}" for w in result.get("warnings", []))
    return "\n".join(lines)


def plot_compare(a, b, path, labels=None, dpi=150):
    """Overlay two profiles (r, z; equal aspect) and write a PNG.

    Parameters
    ----------
    a, b : ProfileData
    path : str or os.PathLike
        The PNG to write.
    labels : (str, str), optional
        Legend entries (default: the sources).
    dpi : int

    Returns
    -------
    Path
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: matplotlib only when a figure is drawn (start-up time)
    from matplotlib.figure import Figure  # lazy: matplotlib only when a figure is drawn (start-up time)


    labels = labels or (a.source, b.source)
    zooms = [zoom_radius({"s": p.s, "r": p.r, "z": p.z}) for p in (a, b)]
    zoom = None if None in zooms else max(zooms)
    ncols = 2 if zoom is not None else 1
    fig = Figure(figsize=(6.4 * ncols, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    for k, ax in enumerate(axes):
        ax.plot(a.r, a.z, color="C0", lw=2.0, label=labels[0])
        ax.plot(b.r, b.z, color="C3", lw=1.0, ls="--", label=labels[1])
        ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("r (nm)")
        ax.set_ylabel("z (nm)")
        if k == 1:
            zmax = max(float(numpy.max(a.z)), float(numpy.max(b.z)), 0.0)
            zmin = min(float(numpy.min(a.z)), float(numpy.min(b.z)), 0.0)
            pad = 0.1 * max(zoom, zmax - zmin)
            ax.set_xlim(0.0, zoom)
            ax.set_ylim(zmin - pad, zmax + pad)
            ax.set_aspect("equal", adjustable="box")
            ax.set_title("zoom")
        else:
            ax.legend(fontsize="small", loc="best")
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


# --------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------
def _check_output_path(path, option):
    problem = output_file_problem(path, figure=option == "--plot")
    if problem is not None:
        raise CompareInputError(f"{option} {path}: {problem}")


def cli(args, out=None, err=None):
    """Run ``energymin compare`` from parsed arguments; return the exit code.

    0: compared (and within ``--tolerance`` when given); 1: a tolerance was
    exceeded (stderr says which); 2: bad input (stderr names the file or
    option and what was wrong; nothing is written).
    """


    out = out or sys.stdout
    err = err or sys.stderr
    try:
        if args.length_unit is not None and (args.length_unit_a is not None or args.length_unit_b is not None):
            raise CompareInputError("--length-unit and --length-unit-a/-b: give one or the other")
        ua = args.length_unit if args.length_unit is not None else args.length_unit_a
        ub = args.length_unit if args.length_unit is not None else args.length_unit_b
        ua = 1.0 if ua is None else ua
        ub = 1.0 if ub is None else ub
        for name, v in (("A", ua), ("B", ub)):
            if not (math.isfinite(v) and v > 0):
                raise CompareInputError(f"length unit of {name} must be a finite number > 0 (got {v:g})")
        if args.tolerance is not None and not (math.isfinite(args.tolerance) and args.tolerance >= 0):
            raise CompareInputError(f"--tolerance must be a finite number >= 0 (got {args.tolerance:g})")
        _parse_columns_option(args.columns)
        for option, path in (("--plot", args.plot), ("--json", args.json)):
            if path:
                _check_output_path(path, option)
        scene = load_scene(args.scene) if args.scene else None
        declared = dict(flip_z=bool(getattr(args, "flip_z", False)), psi_sign=getattr(args, "psi_sign", None) or 1,
                        H_sign=getattr(args, "H_sign", None) or 1, order=getattr(args, "order", None) or "auto")
        pa = read_profile(args.a, ua, args.columns, **declared)
        pb = read_profile(args.b, ub, args.columns, **declared)
        result = compare_runs(pa, pb, scene=scene)
    except (CompareInputError, SceneError) as exc:
        print(f"energymin: compare: {exc}", file=err)
        return 2
    bad = exceeded(result, args.tolerance) if args.tolerance is not None else []
    print(format_table(result), file=out)
    for w in result["warnings"]:
        print(f"energymin: compare: warning: {w}", file=err)
    if args.tolerance is not None:
        result["tolerance"] = args.tolerance
        result["exceeded"] = bad
        if not bad:
            print(f"within tolerance {args.tolerance:g}", file=out)
    if args.json:
        write_json(args.json, result)
    if args.plot:
        plot_compare(pa, pb, args.plot)
    if bad:
        print(f"energymin: compare: tolerance {args.tolerance:g} exceeded: {'; '.join(bad)}", file=err)
        return 1
    return 0
