"""Figures of a finished run (PNG), drawn with matplotlib.

The functions never touch pyplot's global state nor the backend: when no axes is
given they draw into a fresh :class:`matplotlib.figure.Figure` attached to an Agg
canvas, so they work headless and do not disturb notebooks. Pass ``ax=`` to draw into
your own axes (e.g. from ``plt.subplots()``).

* :func:`plot_profile` - the membrane, mirrored about the symmetry axis, optionally
  coloured by phi (or C, H, ...).
* :func:`plot_curvature` - H and C against arclength.
* :func:`plot_run` - writes ``profile.png`` and ``curvature.png`` into a run folder.
"""

from __future__ import annotations

import csv
import os
import secrets
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.backends.backend_agg import FigureCanvasAgg

from energymin.output.formats import read_csv_table, read_json, read_profile
from energymin.output.names import (
    PROFILE_COLUMNS, PROFILE_FILE, PROFILE_REQUIRED, RESULT_FILE, SUMMARY_FILE, SWEEP_FILE, TIMESERIES_FILE,
)
from energymin.output.runs import SavedRun

__all__ = [
    "PlotInputError",
    "read_run_checked",
    "plot_profile",
    "plot_curvature",
    "plot_run",
    "plot_sweep",
    "zoom_radius",
    "COLOR_LABELS",
]

#: Colour-bar labels for the quantities a profile can be coloured by.
COLOR_LABELS = {
    "phi": "phi (bound fraction)",
    "C": "C, spontaneous curvature (1/nm)",
    "H": "H, mean curvature (1/nm)",
    "psi": "psi (rad)",
    "z": "z (nm)",
}

#: A zoom panel is added when the deformed region is smaller, in width and height,
#: than this fraction of the full view's width (2 r_edge).
ZOOM_FRACTION = 0.4
#: |z| above this fraction of max |z| counts as "deformed" for the zoom.
ZOOM_THRESHOLD = 0.01
#: Zoom half-width = ZOOM_MARGIN * radius of the deformed region.
ZOOM_MARGIN = 1.3

_CORTEX_STYLE = dict(color="0.6", lw=0.8, zorder=0)
_AXIS_STYLE = dict(color="0.8", lw=0.6, ls=":", zorder=0)


class PlotInputError(ValueError):
    """A run or sweep folder that cannot be drawn.

    The message names the file (or the option) and what is wrong with it;
    ``energymin plot`` turns it into exit code 2 with nothing written.
    """


def _read_json_checked(path: Path):
    try:
        return read_json(path)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise PlotInputError(f"{path}: not a readable JSON file ({text})") from None


def _numbers(path: Path, table: Mapping[str, Any], name: str, finite: bool) -> np.ndarray:
    """A column as floats; PlotInputError naming the file and column if it is not."""
    if name not in table:
        raise PlotInputError(f"{path}: no {name!r} column")
    try:
        col = np.asarray(table[name], dtype=float)
    except (TypeError, ValueError):
        raise PlotInputError(f"{path}: column {name!r} is not numbers") from None
    if col.ndim != 1:
        raise PlotInputError(f"{path}: column {name!r} is not one value per row")
    if finite and not np.all(np.isfinite(col)):
        raise PlotInputError(f"{path}: column {name!r} has missing or non-finite values")
    return col


def read_run_checked(outdir: str | os.PathLike) -> SavedRun:
    """Read a run folder for drawing, checking every file a figure uses.

    Like :func:`energymin.output.runs.read_run`, but a missing, truncated or garbled
    summary.json, profile.csv, timeseries.csv or result.npz raises
    :class:`PlotInputError` naming the file and what is wrong, before any
    figure is drawn.

    Parameters
    ----------
    outdir : str or os.PathLike
        The run folder.

    Returns
    -------
    energymin.output.runs.SavedRun
    """
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise PlotInputError(f"{outdir}: no such run folder")
    missing = [f for f in (SUMMARY_FILE, PROFILE_FILE) if not (outdir / f).is_file()]
    if missing:
        raise PlotInputError(f"{outdir}: not an energymin run folder (missing {', '.join(missing)})")
    summary = _read_json_checked(outdir / SUMMARY_FILE)
    if not isinstance(summary, dict):
        raise PlotInputError(f"{outdir / SUMMARY_FILE}: expected a JSON object")
    for key in ("scene", "events"):
        if summary.get(key) is not None and not isinstance(summary[key], dict):
            raise PlotInputError(f"{outdir / SUMMARY_FILE}: {key!r} is not a JSON object")
    path = outdir / PROFILE_FILE
    try:
        profile = read_profile(path)
    except (ValueError, csv_error()) as exc:
        raise PlotInputError(f"{path}: not a readable profile table ({exc})".replace(f"({path}: ", "(")) from None
    for name in PROFILE_REQUIRED:
        _numbers(path, profile, name, finite=True)
    if profile["r"].size < 2:
        raise PlotInputError(f"{path}: {profile['r'].size} rows; a profile needs at least 2 nodes")
    timeseries = None
    path = outdir / TIMESERIES_FILE
    if path.is_file():
        try:
            timeseries = read_csv_table(path)
        except (ValueError, csv_error()) as exc:
            raise PlotInputError(f"{path}: not a readable table ({exc})".replace(f"({path}: ", "(")) from None
        _numbers(path, timeseries, "t", finite=True)
        for name in ("z_max", "phi_pole", "C_pole"):
            _numbers(path, timeseries, name, finite=False)
        if timeseries["t"].size == 0:
            raise PlotInputError(f"{path}: no rows")
    if (outdir / RESULT_FILE).exists():
        load_shapes(outdir)  # checked here, drawn later
    return SavedRun(path=outdir, summary=summary, profile=profile, timeseries=timeseries)


def csv_error():

    return csv.Error


def _new_axes(figsize=(6.4, 4.8)):
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def _profile_dict(profile: Any) -> Mapping[str, Any]:
    """Accept a dict of arrays or anything with a ``.profile`` dict (runs.SavedRun)."""
    if hasattr(profile, "profile") and not isinstance(profile, Mapping):
        profile = profile.profile
    for key in ("s", "r", "z"):
        if key not in profile:
            raise KeyError(f"profile has no {key!r} column")
    return profile


def _column(profile: Mapping[str, Any], name: str | None) -> np.ndarray | None:
    """The column as a float array, or None when absent / all NaN."""
    if not name or profile.get(name) is None:
        return None
    arr = np.asarray(profile[name], dtype=float)
    if arr.size == 0 or np.all(np.isnan(arr)):
        return None
    return arr


def _mirror(r: np.ndarray, *cols: np.ndarray) -> tuple[np.ndarray, ...]:
    """Points of the full section: (-r, .) from edge to pole, then (r, .) pole to edge.

    The pole node (r = 0) is not duplicated.
    """
    skip_pole = bool(r.size) and r[0] == 0.0

    def mirrored(a, sign):
        back = a[:0:-1] if skip_pole else a[::-1]  # edge -> pole (pole node dropped)
        return np.concatenate([sign * back, a])

    return (mirrored(r, -1.0),) + tuple(mirrored(c, 1.0) for c in cols)


def _clim(name: str, values: np.ndarray) -> tuple[float, float]:
    if name == "phi":
        return 0.0, 1.0
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    if lo == hi:
        pad = abs(lo) * 0.05 or 1.0
        lo, hi = lo - pad, hi + pad
    return lo, hi


def plot_profile(
    profile: Mapping[str, Any],
    ax=None,
    color_by: str | None = "phi",
    *,
    cmap: str = "viridis",
    clim: tuple[float, float] | None = None,
    colorbar: bool = True,
    lw: float = 2.0,
) -> list:
    """Draw the membrane section, mirrored about the symmetry axis.

    ``profile`` is a dict with (n,) arrays ``s``, ``r``, ``z`` from pole to edge (and
    optionally ``phi``, ``C``, ``H``), e.g. :func:`energymin.output.formats.read_profile`'s result.
    If ``color_by`` names a column present and not all NaN, the line is a
    :class:`~matplotlib.collections.LineCollection` coloured by it (``cmap``; limits
    ``clim``, default [0, 1] for phi and the data range otherwise) with a colour bar
    when ``colorbar``; else a plain line. The cortex plane z = 0 is a thin grey line.
    Equal aspect (adjustable limits), labels "r (nm)", "z (nm)".

    Returns the list of artists made: the line (Line2D or LineCollection), the cortex
    line, the symmetry-axis line, and the colour bar if one was drawn.
    """
    profile = _profile_dict(profile)
    if ax is None:
        ax = _new_axes()
    r = np.asarray(profile["r"], dtype=float)
    z = np.asarray(profile["z"], dtype=float)
    c = _column(profile, color_by)

    artists: list = []
    if c is None:
        x, y = _mirror(r, z)
        (line,) = ax.plot(x, y, color="C0", lw=lw * 0.75, solid_capstyle="round")
        artists.append(line)
    else:
        x, y, cv = _mirror(r, z, c)
        pts = np.column_stack([x, y])
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        vals = 0.5 * (cv[:-1] + cv[1:])
        lo, hi = clim if clim is not None else _clim(color_by, cv)
        lc = LineCollection(segs, cmap=cmap, linewidths=lw, capstyle="round")
        lc.set_array(vals)
        lc.set_clim(lo, hi)
        ax.add_collection(lc, autolim=True)
        ax.autoscale_view()
        artists.append(lc)
    artists.append(ax.axhline(0.0, **_CORTEX_STYLE))
    artists.append(ax.axvline(0.0, **_AXIS_STYLE))
    if c is not None and colorbar:
        cb = ax.figure.colorbar(artists[0], ax=ax)
        cb.set_label(COLOR_LABELS.get(color_by, color_by))
        artists.append(cb)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("r (nm)")
    ax.set_ylabel("z (nm)")
    return artists


def plot_curvature(profile: Mapping[str, Any], ax=None) -> list:
    """Plot H and C (1/nm) against arclength s (nm) on one axes, with a legend.

    Columns absent or all NaN are skipped. Returns the lines made and the legend.
    """
    profile = _profile_dict(profile)
    if ax is None:
        ax = _new_axes()
    s = np.asarray(profile["s"], dtype=float)
    artists: list = []
    for name, label, style in (
        ("H", "H, mean curvature", dict(color="C0", lw=1.5)),
        ("C", "C, spontaneous curvature", dict(color="C3", lw=1.5, ls="--")),
    ):
        col = _column(profile, name)
        if col is not None:
            (line,) = ax.plot(s, col, label=label, **style)
            artists.append(line)
    artists.append(ax.axhline(0.0, **_CORTEX_STYLE))
    ax.set_xlabel("s (nm)")
    ax.set_ylabel("curvature (1/nm)")
    if len(artists) > 1:
        artists.append(ax.legend(loc="best"))
    return artists


def zoom_radius(profile: Mapping[str, Any]) -> float | None:
    """Half-width (nm) of a zoom onto the deformed region, or None if not worth it.

    The deformed region is where |z| > ZOOM_THRESHOLD * max |z|; a zoom is proposed
    when both its width (2 r) and its height are below ZOOM_FRACTION of the full
    view's width 2 r_edge (a tall tether is visible unzoomed; a small bud is not).
    """
    profile = _profile_dict(profile)
    r = np.asarray(profile["r"], dtype=float)
    z = np.abs(np.asarray(profile["z"], dtype=float))
    if r.size == 0 or not np.isfinite(z).any():
        return None
    zmax = np.nanmax(z)
    r_edge = np.nanmax(r)
    if not zmax > 0 or not r_edge > 0:
        return None
    r_def = float(np.nanmax(r[z > ZOOM_THRESHOLD * zmax]))
    z_signed = np.asarray(profile["z"], dtype=float)
    z_extent = float(np.nanmax(z_signed) - min(0.0, np.nanmin(z_signed)))
    # the full view is 2 r_edge wide: zoom only if the shape is small in both directions
    if max(2.0 * r_def, z_extent) >= ZOOM_FRACTION * 2.0 * r_edge:
        return None
    return min(r_edge, max(ZOOM_MARGIN * r_def, 1e-6 * r_edge))


#: A zoom window flatter than this (height / width) is drawn with a stretched z axis.
FLAT_ZOOM_RATIO = 0.2


def _apply_zoom(ax, profile: Mapping[str, Any], half_width: float) -> bool:
    """Zoom ``ax`` onto |r| < half_width; True if the z axis had to be stretched."""
    r = np.asarray(profile["r"], dtype=float)
    z = np.asarray(profile["z"], dtype=float)
    inside = r <= half_width
    zlo = min(0.0, float(np.nanmin(z[inside])))
    zhi = max(0.0, float(np.nanmax(z[inside])))
    pad = 0.08 * max(zhi - zlo, 1e-9)
    stretched = (zhi - zlo + 2 * pad) < FLAT_ZOOM_RATIO * 2 * half_width
    if stretched:
        # a shallow shape to scale would be a thin strip: drop the equal aspect
        ax.set_aspect("auto")
    else:
        # both limits are fixed here, so keep the aspect by shaping the box instead
        ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(-half_width, half_width)
    ax.set_ylim(zlo - pad, zhi + pad)
    return stretched


def _save(fig: Figure, path: Path, dpi: int) -> Path:
    """Save a PNG atomically (temp file in the same folder, then rename)."""
    tmp = path.with_name(f".{path.stem}.tmp-{secrets.token_hex(4)}{path.suffix}")
    try:
        fig.savefig(tmp, format="png", dpi=dpi)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _color_for_run(run: SavedRun) -> str | None:
    """phi when the scene models linkers, else C when it has a coat, else plain."""
    scene = run.scene
    if "linkers" in scene and _column(run.profile, "phi") is not None:
        return "phi"
    c = _column(run.profile, "C")
    if "curvature" in scene and c is not None and np.nanmax(c) != np.nanmin(c):
        return "C"
    return None


def _title(run: SavedRun) -> str:
    sm = run.summary
    parts = [run.name]
    zmax = sm.get("z_max")
    if isinstance(zmax, (int, float)):
        parts.append(f"z_max = {zmax:.4g} nm")
    if sm.get("overhang") is not None:
        parts.append("overhang" if sm["overhang"] else "no overhang")
    if sm.get("converged") is not None:
        parts.append("converged" if sm["converged"] else "NOT converged")
    return ", ".join(parts)


def plot_run(outdir: str | os.PathLike, dpi: int = 150) -> list[Path]:
    """Write ``profile.png`` and ``curvature.png`` of a finished run into ``outdir``.

    The profile is coloured by phi when the summary's scene has a "linkers" table and
    phi is present (by C when it has a "curvature" table instead; plain otherwise).
    When the deformed region (|z| > 1% of max |z|) is much smaller than the patch
    (see :func:`zoom_radius`), both figures get a second panel zoomed onto it.
    Returns the paths written.
    """
    outdir = Path(outdir)
    run = read_run_checked(outdir)
    prof = run.profile
    color_by = _color_for_run(run)
    half = zoom_radius(prof)
    title = _title(run)
    ncols = 2 if half is not None else 1
    paths = []

    # profile.png
    fig = Figure(figsize=(6.0 * ncols + 1.0, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    mappable = None
    for i, ax in enumerate(axes):
        arts = plot_profile(prof, ax=ax, color_by=color_by, colorbar=False)
        if color_by is not None:
            mappable = arts[0]
    r_edge = float(np.nanmax(prof["r"]))
    if half is not None:
        axes[0].set_title(f"full patch (r_edge = {r_edge:.4g} nm)")
        stretched = _apply_zoom(axes[1], prof, half)
        note = " (z axis stretched)" if stretched else ""
        axes[1].set_title(f"zoom: |r| < {half:.4g} nm{note}")
    if mappable is not None:
        cb = fig.colorbar(mappable, ax=list(axes))
        cb.set_label(COLOR_LABELS.get(color_by, color_by))
    fig.suptitle(title)
    paths.append(_save(fig, outdir / "profile.png", dpi))

    # curvature.png
    fig = Figure(figsize=(6.0 * ncols, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    for ax in axes:
        plot_curvature(prof, ax=ax)
    if half is not None:
        s = np.asarray(prof["s"], dtype=float)
        r = np.asarray(prof["r"], dtype=float)
        inside = r <= half
        # arclength up to the first node beyond the zoom radius (overhangs included)
        s_hi = float(s[np.argmax(~inside)]) if (~inside).any() else float(s[-1])
        axes[0].set_title("whole profile")
        axes[1].set_xlim(float(s[0]), s_hi)
        H = _column(prof, "H")
        C = _column(prof, "C")
        vals = [v[s <= s_hi] for v in (H, C) if v is not None]
        if vals:
            v = np.concatenate(vals)
            v = v[np.isfinite(v)]
            if v.size:
                lo, hi = min(0.0, v.min()), max(0.0, v.max())
                pad = 0.08 * (hi - lo or 1.0)
                axes[1].set_ylim(lo - pad, hi + pad)
        axes[1].set_title(f"zoom: s < {s_hi:.4g} nm")
    fig.suptitle(title)
    paths.append(_save(fig, outdir / "curvature.png", dpi))
    if run.timeseries is not None:
        paths.extend(plot_kinetics(outdir, run, dpi))
    return paths


def load_shapes(outdir: str | os.PathLike) -> list[dict]:
    """The saved shapes of a kinetics run (result.npz): a list of dicts with
    ``t`` and the profile columns, in time order.

    Raises :class:`PlotInputError` naming the file when it is not a result.npz
    as a kinetics run writes it (truncated, garbled, keys or shapes missing).
    """

    path = Path(outdir) / RESULT_FILE
    cols = PROFILE_COLUMNS
    try:
        with np.load(path, allow_pickle=False) as f:
            count = int(f["count"])
            times = np.asarray(f["t"], dtype=float)
            if not 0 <= count <= times.size:
                raise PlotInputError(f"{path}: count = {count} shapes but {times.size} times")
            shapes = [{"t": float(times[k]), **{c: np.asarray(f[f"{c}_{k}"], dtype=float) for c in cols}}
                      for k in range(count)]
    except PlotInputError:
        raise
    except KeyError as exc:
        raise PlotInputError(f"{path}: not a result.npz of energymin (no array {exc})") from None
    except (OSError, ValueError, TypeError, EOFError, zipfile.BadZipFile, NotImplementedError, RuntimeError,
            zlib.error, struct.error) as exc:
        # a damaged zip archive: zipfile reads a flipped compression-method byte as an
        # unsupported method (NotImplementedError), an encryption flag as RuntimeError
        raise PlotInputError(f"{path}: not a readable result.npz ({type(exc).__name__}: {exc})") from None
    for k, sh in enumerate(shapes):
        n = sh["r"].shape
        if len(n) != 1 or n[0] < 2 or any(sh[c].shape != n for c in cols):
            raise PlotInputError(f"{path}: shape {k} has columns of different lengths or fewer than 2 nodes")
        if not (np.isfinite(sh["t"]) and np.all(np.isfinite(sh["r"])) and np.all(np.isfinite(sh["z"]))):
            raise PlotInputError(f"{path}: shape {k} has non-finite t, r or z")
    return shapes


def plot_shape_sequence(shapes, ax=None, color_by="phi", max_shapes=8):
    """Shapes of a kinetics run side by side (mirrored), coloured by phi (or C).

    Each shape is cropped to the region that deforms (|z| above 10% of the
    largest height over all shapes, with a margin) and drawn at equal
    aspect, labelled with its time.  Returns the artists.
    """

    if ax is None:
        ax = _new_axes(figsize=(10, 4))
    pick = np.unique(np.linspace(0, len(shapes) - 1, min(max_shapes, len(shapes))).round().astype(int))
    chosen = [shapes[k] for k in pick]
    zmax = max(float(np.nanmax(np.abs(sh["z"]))) for sh in chosen) or 1.0
    reach = 0.0
    for sh in chosen:
        r, z = np.asarray(sh["r"], float), np.asarray(sh["z"], float)
        lifted = np.abs(z) > 0.1 * zmax
        if lifted.any():
            reach = max(reach, float(r[lifted].max()))
    half = 1.3 * reach if reach > 0 else float(np.nanmax(shapes[0]["r"]))
    values = np.concatenate([np.asarray(sh.get(color_by, np.full(len(sh["r"]), np.nan)), float)
                             for sh in chosen])
    finite = np.isfinite(values).any()
    lo, hi = ((0.0, 1.0) if color_by == "phi" else (np.nanmin(values), np.nanmax(values))) if finite else (0, 1)
    arts = []
    zlo, zhi = 0.0, 0.0
    for k, sh in enumerate(chosen):
        keep = np.asarray(sh["r"], float) <= half
        r = np.asarray(sh["r"], float)[keep]
        z = np.asarray(sh["z"], float)[keep]
        offset = 2.3 * half * k
        xs = np.concatenate([-r[::-1], r[1:]]) + offset
        zs = np.concatenate([z[::-1], z[1:]])
        zlo, zhi = min(zlo, zs.min()), max(zhi, zs.max())
        if finite:
            c = np.asarray(sh[color_by], float)[keep]
            cs = np.concatenate([c[::-1], c[1:]])
            pts = np.stack([xs, zs], axis=1)
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            lc = LineCollection(segs, cmap="viridis", linewidths=2.0)
            lc.set_array(0.5 * (cs[:-1] + cs[1:]))
            lc.set_clim(lo, hi)
            ax.add_collection(lc)
            arts.append(lc)
        else:
            arts.extend(ax.plot(xs, zs, "-", lw=2.0))
        arts.append(ax.text(offset, 0.0, f"t = {sh['t']:g} s", ha="center", va="top", fontsize=8))
    pad = 0.15 * (zhi - zlo or 1.0)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlim(-1.15 * half, 2.3 * half * (len(chosen) - 1) + 1.15 * half)
    ax.set_ylim(zlo - 2 * pad, zhi + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("r (nm), shapes offset in time order")
    ax.set_ylabel("z (nm)")
    return arts


def plot_kinetics(outdir, run=None, dpi=150) -> list[Path]:
    """``timecourse.png`` (z_max, phi at the pole and C at the pole against t)
    and ``shapes.png`` (the saved shapes coloured by phi) of a kinetics run."""
    outdir = Path(outdir)
    run = run if run is not None else read_run_checked(outdir)
    ts = run.timeseries
    t = np.asarray(ts["t"], float)
    fig = Figure(figsize=(12, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3)
    axes[0].plot(t, ts["z_max"], "-")
    axes[0].set_ylabel("z_max (nm)")
    phi = np.asarray(ts["phi_pole"], float)
    axes[1].plot(t, phi, "-")
    axes[1].set_ylabel("phi at the pole")
    axes[1].set_ylim(-0.02, 1.02)
    axes[2].plot(t, ts["C_pole"], "-")
    axes[2].set_ylabel("C at the pole (1/nm)")
    ev = run.summary.get("events", {}) or {}
    for ax in axes:
        ax.set_xlabel("t (s)")
        if ev.get("first_overhang_t") is not None:
            ax.axvline(ev["first_overhang_t"], color="0.5", ls="--", lw=0.8, label="first overhang")
    if ev.get("first_overhang_t") is not None:
        axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(_title(run))
    paths = [_save(fig, outdir / "timecourse.png", dpi)]
    if (outdir / RESULT_FILE).exists():
        shapes = load_shapes(outdir)
        fig = Figure(figsize=(12, 3), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        has_phi = any(np.isfinite(np.asarray(sh["phi"], float)).any() for sh in shapes)
        arts = plot_shape_sequence(shapes, ax=ax, color_by="phi" if has_phi else "C")
        mappable = next((a for a in arts if hasattr(a, "get_segments")), None)
        if mappable is not None:
            fig.colorbar(mappable, ax=ax).set_label(COLOR_LABELS.get("phi" if has_phi else "C", ""))
        fig.suptitle(f"{run.name}: shapes")
        paths.append(_save(fig, outdir / "shapes.png", dpi))
    return paths


# --------------------------------------------------------------------------------------
# Sweeps
# --------------------------------------------------------------------------------------
_OUTCOMES = (
    ("overhang", "tab:red", "o"),
    ("no overhang", "tab:blue", "o"),
    ("pinch-off", "tab:purple", "D"),
    ("failed", "0.5", "X"),
)


def _sweep_outcome(row: Mapping[str, Any]) -> str:
    if str(row.get("status")) != "done":
        return "failed"
    if "pinch" in str(row.get("stop_reason") or "").lower():
        return "pinch-off"
    oh = row.get("overhang")
    return "overhang" if (oh is True or (isinstance(oh, (int, float, np.number)) and oh == 1)) else "no overhang"


def _sweep_axis(values: np.ndarray):
    """(positions, tick labels or None, log?) for one swept parameter."""
    try:
        num = np.asarray(values, dtype=float)
        numeric = values.dtype.kind in "fiu" and np.all(np.isfinite(num))
    except (TypeError, ValueError):
        numeric = False
    if numeric:
        pos = num[num > 0]
        log = bool(len(pos) == len(num) and pos.min() > 0 and pos.max() / pos.min() > 10)
        return num, None, log
    cats = list(dict.fromkeys(str(v) for v in values))
    return np.array([cats.index(str(v)) for v in values], dtype=float), cats, False


def plot_sweep(outdir: str | os.PathLike, x: str | None = None, y: str | None = None,
               dpi: int = 150) -> Path:
    """Draw the phase map of a sweep folder: writes and returns ``outdir/phase_map.png``.

    ``x`` and ``y`` are swept parameters (dotted keys, columns of sweep.csv before
    ``status``); by default the first two that take more than one value. A numeric
    axis spanning more than 10x is logarithmic; a string axis is categorical.
    Colour: overhang / no overhang / pinch-off (the stop reason says so) / failed.
    Second channel, written next to each marker: the time of the first overhang (s)
    in a kinetics sweep where there is one, else the neck radius (nm) where there
    is a neck.
    """

    outdir = Path(outdir)
    path = outdir / SWEEP_FILE
    try:
        table = read_csv_table(path)
    except (ValueError, csv_error()) as exc:  # UnicodeDecodeError too
        raise PlotInputError(f"{path}: not a readable sweep table ({exc})".replace(f"({path}: ", "(")) from None
    names = list(table)
    if "status" not in names:
        raise PlotInputError(f"{path}: not a sweep table (no 'status' column)")
    params = names[: names.index("status")]
    n = len(table[names[0]]) if names else 0
    if n == 0:
        raise PlotInputError(f"{path}: no points")
    varying = [p for p in params if len({str(v) for v in table[p]}) > 1] or params
    for key, option in ((x, "--x"), (y, "--y")):
        if key is not None and key not in params:
            raise PlotInputError(f"{option} {key}: not a swept parameter of {path}; "
                                 f"swept: {', '.join(params) or 'none'}")
    x = x or (varying[0] if varying else None)
    y = y or next((p for p in varying if p != x), None)
    if x is None:
        raise PlotInputError(f"{path}: no swept parameter")
    for name in ("first_overhang_t", "neck_radius", "z_max", "phi_pole"):  # read as numbers below
        if name in table:
            _numbers(path, table, name, finite=False)
    rows = [{k: table[k][i].item() if hasattr(table[k][i], "item") else table[k][i] for k in names}
            for i in range(n)]
    xs, xcats, xlog = _sweep_axis(table[x])
    if y is not None:
        ys, ycats, ylog = _sweep_axis(table[y])
    else:
        ys, ycats, ylog = np.zeros(n), None, False

    fig = Figure(figsize=(7.0, 5.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    outcomes = [_sweep_outcome(r) for r in rows]
    for label, color, marker in _OUTCOMES:
        sel = [i for i, o in enumerate(outcomes) if o == label]
        if sel:
            ax.scatter(xs[sel], ys[sel], s=140, c=color, marker=marker, label=f"{label} ({len(sel)})",
                       edgecolors="k", linewidths=0.5, zorder=3)
    kinetic = "first_overhang_t" in table and np.any(np.isfinite(np.asarray(table["first_overhang_t"], float)))
    for i, r in enumerate(rows):
        t_oh, neck = r.get("first_overhang_t"), r.get("neck_radius")
        text = None
        if kinetic and isinstance(t_oh, (int, float)) and np.isfinite(t_oh):
            text = f"{t_oh:.0f} s"
        elif isinstance(neck, (int, float)) and np.isfinite(neck):
            text = f"{neck:.3g} nm"
        if text:
            ax.annotate(text, (xs[i], ys[i]), xytext=(7, 7), textcoords="offset points", fontsize=7)
    for axis, key, cats, log in ((ax.xaxis, x, xcats, xlog), (ax.yaxis, y, ycats, ylog)):
        if key is None:
            axis.set_ticks([])
            continue
        if cats is not None:
            axis.set_ticks(range(len(cats)), cats)
        elif log:
            (ax.set_xscale if axis is ax.xaxis else ax.set_yscale)("log")
    ax.set_xlabel(x)
    if y is not None:
        ax.set_ylabel(y)
    for setlim, cats in ((ax.set_xlim, xcats), (ax.set_ylim, ycats)):
        if cats is not None:
            setlim(-0.5, len(cats) - 0.5)
    if xcats is None and not xlog and len(set(xs)) == 1:
        ax.set_xlim(xs[0] - 1, xs[0] + 1)
    ax.margins(0.15)
    ax.grid(True, color="0.9", zorder=0)
    second = "time to first overhang (s)" if kinetic else "neck radius (nm)"
    ax.set_title(f"{outdir.name}: {n} points; labels: {second}", fontsize=10)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, outdir / "phase_map.png", dpi)
