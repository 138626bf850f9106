"""Figures of a finished run (PNG), drawn with matplotlib in the style of
:mod:`energymin.output.style` (symbols with units, equal aspect for shapes).

The functions never touch pyplot's global state nor the backend: when no axes is
given they draw into a fresh :class:`matplotlib.figure.Figure` attached to an Agg
canvas, so they work headless and do not disturb notebooks. Pass ``ax=`` to draw into
your own axes (e.g. from ``plt.subplots()``).  Every drawing function takes any
result (:func:`as_drawable`): a run folder, an Equilibrium of
:func:`energymin.solve`, a kinetics Run of :func:`energymin.simulate`, or a dict of
profile columns.

* :func:`plot_profile` - the membrane, mirrored about the symmetry axis, at equal
  aspect, optionally coloured by phi (or C, H, ...) on a scale fitted to the data.
* :func:`plot_curvature` - H (and C on a coat) against arclength, the coat edge and
  a tube's 1/(2 R0) marked, a pole spike clipped and said so.
* :func:`plot_shape_sequence` - the saved shapes of a kinetics run, one panel each.
* :func:`profile_figure`, :func:`curvature_figure`, :func:`timecourse_figure`,
  :func:`shapes_figure`, :func:`phase_map_figure` - the figures ``energymin plot``
  writes, as :class:`~matplotlib.figure.Figure` objects.
* :func:`plot_run`, :func:`plot_kinetics`, :func:`plot_sweep` - write them as PNG.
"""

from __future__ import annotations

import csv
import math
import os
import secrets
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from energymin.output.formats import NPZ_ERRORS, read_csv_table, read_json, read_profile
from energymin.output.runs import SavedRun, read_shapes
from energymin.output.names import PROFILE_FILE, RESULT_FILE, SUMMARY_FILE, TIMESERIES_FILE
from energymin.output import style
from energymin.output.names import SWEEP_FILE
from energymin.scene import scene_to_dict

__all__ = [
    "PlotInputError",
    "read_run_checked",
    "as_drawable",
    "Drawable",
    "plot_profile",
    "plot_curvature",
    "plot_shape_sequence",
    "plot_run",
    "plot_kinetics",
    "plot_sweep",
    "profile_figure",
    "curvature_figure",
    "timecourse_figure",
    "shapes_figure",
    "phase_map_figure",
    "zoom_radius",
    "zoom_window",
    "sequence_window",
    "color_limits",
    "feature_extent",
    "is_straight_tube",
    "COLOR_LABELS",
]

#: Colour-bar labels for the quantities a profile can be coloured by.
COLOR_LABELS = {name: style.label(name, meaning=True) for name in ("phi", "C", "H", "psi", "z")}

#: A zoom panel is added when the window and the shape's height are both smaller
#: than this fraction of the full view's width (2 r_edge).
ZOOM_FRACTION = 0.4
#: The feature is where |z| exceeds this fraction of max |z| (its width: the largest r there).
FEATURE_LEVEL = 0.5
#: The feature meets the flat patch where |z| last exceeds this fraction of max |z|.
FLAT_LEVEL = 0.05
#: The zoom reaches this factor past where the feature meets the flat ...
ZOOM_MARGIN = 1.3
#: ... but at most this many feature widths from the axis.
FEATURE_SPAN = 4.0
#: A zoom window is at least this tall for its width (made taller, never stretched).
MIN_ZOOM_RATIO = 0.3
#: An overhang whose largest |psi| stays within this (rad, 6 degrees) of the vertical
#: is a straight tube, not a bud.
STRAIGHT_TUBE = 0.1
#: The curvature axis shows H between these arclength quantiles (a pole spike clipped).
ROBUST_QUANTILE = 0.005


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
    for key in ("scene", "events", "kinetics", "energy"):
        if summary.get(key) is not None and not isinstance(summary[key], dict):
            raise PlotInputError(f"{outdir / SUMMARY_FILE}: {key!r} is not a JSON object")
    for table, value in (summary.get("scene") or {}).items():
        if table != "name" and value is not None and not isinstance(value, dict):
            raise PlotInputError(f"{outdir / SUMMARY_FILE}: the scene's [{table}] is not a JSON object")
    path = outdir / PROFILE_FILE
    try:
        profile = read_profile(path)
    except (ValueError, csv_error()) as exc:
        raise PlotInputError(f"{path}: not a readable profile table ({exc})".replace(f"({path}: ", "(")) from None
    for name in ("s", "r", "z"):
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


# --------------------------------------------------------------------------------------
# Any result -> profile columns, scene and summary
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Drawable:
    """What a figure needs of a result, whatever it came as (:func:`as_drawable`).

    Attributes
    ----------
    profile : dict of (n,) float arrays
        ``s``, ``r``, ``z`` (nm), and ``psi`` (rad), ``H``, ``C`` (1/nm), ``phi``
        where known; pole first.
    scene : dict
        The scene in :func:`energymin.scene.scene_to_dict`'s layout; {} if unknown.
    summary : dict
        The summary.json keys that are known (``converged``, ``z_max``,
        ``overhang``, ``events`` ...); {} if none.
    name : str
        The scene's name, or the run folder's; "" if unknown.
    """

    profile: Mapping[str, Any]
    scene: dict
    summary: dict
    name: str = ""


def _scene_dict(scene) -> dict:
    if scene is None:
        return {}
    if isinstance(scene, Mapping):
        return dict(scene)
    try:
        return scene_to_dict(scene)
    except (AttributeError, TypeError):
        return {}


def _equilibrium_columns(eq) -> dict:
    """The profile.csv columns of an Equilibrium-like object (``.profile.r`` ...)."""
    p = eq.profile
    r = np.asarray(p.r, dtype=float)
    phi = getattr(eq, "phi", None)
    cols = {"s": np.asarray(p.s, float), "r": r, "z": np.asarray(p.z, float),
            "psi": np.asarray(getattr(p, "psi_node", np.full(r.shape, np.nan)), float),
            "H": np.asarray(getattr(p, "H", np.full(r.shape, np.nan)), float),
            "C": np.asarray(getattr(eq, "C", np.zeros(r.shape)), float),
            "phi": np.full(r.shape, np.nan) if phi is None else np.asarray(phi, float)}
    return cols


def as_drawable(result) -> Drawable:
    """Read what a figure needs from any result (duck typing, no import of the app).

    Parameters
    ----------
    result : str, os.PathLike, SavedRun, Equilibrium, kinetics Run or mapping
        A run folder (read with :func:`read_run_checked`); an
        :class:`energymin.output.runs.SavedRun`; an Equilibrium of
        :func:`energymin.solve` (``.profile.r``, ``.profile.z`` ..., ``.C``,
        ``.phi``, ``.scene``); a kinetics Run of :func:`energymin.simulate`
        (its ``.final`` equilibrium, ``.stop_reason``); or a dict of (n,)
        arrays ``s``, ``r``, ``z`` (and optionally ``psi``, ``H``, ``C``,
        ``phi``) from pole to edge.

    Returns
    -------
    Drawable
        ``profile`` (dict of (n,) arrays), ``scene`` (dict), ``summary`` (dict).
    """
    if isinstance(result, Drawable):
        return result
    if isinstance(result, (str, os.PathLike)):
        result = read_run_checked(result)
    if isinstance(result, Mapping):
        profile, scene, summary, name = result, {}, {}, ""
    elif isinstance(getattr(result, "profile", None), Mapping):  # SavedRun
        summary = dict(getattr(result, "summary", None) or {})
        profile, scene = result.profile, _scene_dict(summary.get("scene"))
        name = str(getattr(result, "name", "") or scene.get("name", ""))
    elif hasattr(getattr(result, "final", None), "profile"):  # kinetics Run
        eq = result.final
        profile, scene = _equilibrium_columns(eq), _scene_dict(getattr(result, "scene", None) or eq.scene)
        events = dict(getattr(getattr(result, "state", None), "events", None) or {})
        events["stop_reason"] = getattr(result, "stop_reason", None)
        summary = {"converged": getattr(result, "ok", None), "z_max": float(np.max(profile["z"])),
                   "overhang": getattr(eq, "overhang", None), "events": events}
        name = str(scene.get("name", ""))
    elif hasattr(getattr(result, "profile", None), "r"):  # Equilibrium
        profile, scene = _equilibrium_columns(result), _scene_dict(getattr(result, "scene", None))
        summary = {"converged": getattr(result, "converged", None), "z_max": float(np.max(profile["z"])),
                   "overhang": getattr(result, "overhang", None), "message": getattr(result, "message", "")}
        name = str(scene.get("name", ""))
    else:
        raise TypeError(f"cannot draw a {type(result).__name__}: expected a run folder, an Equilibrium, "
                        "a kinetics Run or a dict of profile columns (s, r, z)")
    for key in ("s", "r", "z"):
        if key not in profile:
            raise KeyError(f"profile has no {key!r} column")
    return Drawable(profile=profile, scene=scene, summary=summary, name=name)


def _profile_dict(result) -> Mapping[str, Any]:
    return as_drawable(result).profile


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


def _clim(values: np.ndarray) -> tuple[float, float]:
    """The data range of a colour scale (padded when the field is uniform)."""
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    if lo == hi:
        pad = abs(lo) * 0.05 or 0.05
        lo, hi = lo - pad, hi + pad
    return lo, hi


def color_limits(values) -> tuple[float, float]:
    """The fitted range of a colour scale: the finite values' range (padded when
    uniform), as every profile figure uses; ``values`` of any shape."""
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ValueError("color_limits: no finite value")
    return _clim(v)


def colorbar_label(name: str, lo: float | None = None, hi: float | None = None) -> str:
    """Symbol, unit and, when the scale was fitted, the range it shows."""
    text = COLOR_LABELS.get(name, name)
    if lo is not None and hi is not None:
        text += "\n" + style.range_note(lo, hi)
    return text


def _profile_line(ax, r, z, c, cmap, clim, lw):
    """The mirrored section as a plain line (c None) or a LineCollection coloured by c."""
    if c is None:
        x, y = _mirror(r, z)
        (line,) = ax.plot(x, y, color="C0", lw=lw * 0.75, solid_capstyle="round")
        return line
    x, y, cv = _mirror(r, z, c)
    pts = np.column_stack([x, y])
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap=cmap, linewidths=lw, capstyle="round")
    lc.set_array(0.5 * (cv[:-1] + cv[1:]))
    lc.set_clim(*clim)
    ax.add_collection(lc, autolim=True)
    ax.autoscale_view()
    return lc


def plot_profile(
    result,
    ax=None,
    color_by: str | None = "phi",
    *,
    cmap: str = style.CMAP,
    clim: tuple[float, float] | None = None,
    colorbar: bool = True,
    lw: float = 2.0,
) -> list:
    """Draw the membrane section, mirrored about the symmetry axis, at equal aspect.

    Parameters
    ----------
    result : run folder, Equilibrium, kinetics Run, SavedRun or dict
        Anything :func:`as_drawable` reads: (n,) arrays ``s``, ``r``, ``z`` (nm)
        from pole to edge, and optionally ``phi``, ``C`` (1/nm), ``H`` (1/nm).
    ax : matplotlib Axes, optional
        Drawn into a fresh figure (Agg canvas, pyplot untouched) when absent.
    color_by : str or None
        A column to colour the line by; a plain line when it is absent or all NaN.
    cmap : str
    clim : (2,) float, optional
        Colour limits; by default the data's range, and the colour bar says so
        (``"colour range 0.80-0.91, fitted to the data"``).
    colorbar : bool
    lw : float
        Line width, points.

    Returns
    -------
    list
        The line (Line2D or LineCollection), the cortex line z = 0, the
        symmetry-axis line r = 0, and the colour bar if one was drawn.
    """
    profile = _profile_dict(result)
    if ax is None:
        ax = _new_axes()
    r = np.asarray(profile["r"], dtype=float)
    z = np.asarray(profile["z"], dtype=float)
    c = _column(profile, color_by)
    fitted = clim is None
    lims = (_clim(c) if fitted else clim) if c is not None else None
    artists: list = [_profile_line(ax, r, z, c, cmap, lims, lw)]
    artists.append(ax.axhline(0.0, **style.CORTEX))
    artists.append(ax.axvline(0.0, **style.SYMMETRY_AXIS))
    if c is not None and colorbar:
        cb = ax.figure.colorbar(artists[0], ax=ax)
        cb.set_label(colorbar_label(color_by, *lims) if fitted else colorbar_label(color_by))
        artists.append(cb)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(style.label("r"))
    ax.set_ylabel(style.label("z"))
    return artists


def _new_axes(figsize=(6.4, 4.8)):
    return style.new_figure(*figsize).add_subplot()


# --------------------------------------------------------------------------------------
# The zoom onto the feature
# --------------------------------------------------------------------------------------
def feature_extent(profile) -> tuple[float, float] | None:
    """Size (nm) of the feature a zoom shows: (its width, where it meets the flat).

    The feature (a bud, a tether's tube, a dome) is the part of the profile
    higher than FEATURE_LEVEL of max |z|: its width is the largest r there.
    It meets the flat patch where |z| last exceeds FLAT_LEVEL of max |z|.
    None for a flat profile.
    """
    profile = _profile_dict(profile)
    r = np.asarray(profile["r"], dtype=float)
    z = np.abs(np.asarray(profile["z"], dtype=float))
    if r.size == 0 or not np.isfinite(z).any():
        return None
    zmax = np.nanmax(z)
    if not zmax > 0 or not np.nanmax(r) > 0:
        return None
    width = float(np.nanmax(r[z > FEATURE_LEVEL * zmax]))
    foot = float(np.nanmax(r[z > FLAT_LEVEL * zmax]))
    return max(width, 1e-9 * float(np.nanmax(r))), max(foot, width)


def zoom_radius(profile) -> float | None:
    """Half-width (nm) of a zoom onto the feature, or None if not worth it.

    The window reaches ZOOM_MARGIN times past where the feature meets the flat
    patch, but no more than FEATURE_SPAN feature widths (see
    :func:`feature_extent`): a 60 nm bud gets a window of a few hundred nm,
    not the patch.  A zoom is proposed when both the window's width and the
    shape's height are below ZOOM_FRACTION of the full view's width 2 r_edge
    (a tall tether is visible unzoomed; a small bud is not).
    """
    profile = _profile_dict(profile)
    extent = feature_extent(profile)
    if extent is None:
        return None
    width, foot = extent
    r_edge = float(np.nanmax(np.asarray(profile["r"], dtype=float)))
    half = min(ZOOM_MARGIN * foot, FEATURE_SPAN * width)
    half = max(half, ZOOM_MARGIN * width)
    z = np.asarray(profile["z"], dtype=float)
    z_extent = float(np.nanmax(z) - min(0.0, np.nanmin(z)))
    if max(2.0 * half, z_extent) >= ZOOM_FRACTION * 2.0 * r_edge:
        return None
    return min(r_edge, half)


def zoom_window(profile, half_width: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(xlim, ylim) of an equal-aspect zoom onto |r| < half_width (nm).

    The heights of every node inside the window are shown with a margin; a
    window flatter than MIN_ZOOM_RATIO (height / width) is made taller around
    the shape rather than stretching z.
    """
    profile = _profile_dict(profile)
    r = np.asarray(profile["r"], dtype=float)
    z = np.asarray(profile["z"], dtype=float)
    inside = r <= half_width
    zlo = min(0.0, float(np.nanmin(z[inside])))
    zhi = max(0.0, float(np.nanmax(z[inside])))
    pad = 0.08 * max(zhi - zlo, 1e-9)
    zlo, zhi = zlo - pad, zhi + pad
    need = MIN_ZOOM_RATIO * 2.0 * half_width
    if zhi - zlo < need:
        mid = 0.5 * (zlo + zhi)
        zlo, zhi = mid - 0.5 * need, mid + 0.5 * need
    return (-half_width, half_width), (zlo, zhi)


def _apply_zoom(ax, profile, half_width: float) -> None:
    """Zoom ``ax`` onto |r| < half_width at equal aspect (the box takes the shape)."""
    xlim, ylim = zoom_window(profile, half_width)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)


# --------------------------------------------------------------------------------------
# Curvature
# --------------------------------------------------------------------------------------
def coat_edge_arclength(profile, coat_area: float) -> float | None:
    """Arclength (nm) where the area from the pole reaches the coat's area (nm^2).

    The area coordinate a(s) = integral of 2 pi r ds (trapezoid on the nodes)
    carries the coat (docs/model.md); None when the patch is smaller.
    """
    profile = _profile_dict(profile)
    s = np.asarray(profile["s"], float)
    r = np.asarray(profile["r"], float)
    a = np.concatenate([[0.0], np.cumsum(np.pi * (r[1:] + r[:-1]) * np.diff(s))])
    if not coat_area > 0 or a[-1] < coat_area:
        return None
    return float(np.interp(coat_area, a, s))


def tether_radius(scene: Mapping[str, Any]) -> float | None:
    """R0 = sqrt(kappa / (4 lambda0)) (nm) of a scene pulled at its pole, else None."""
    if not ("force" in scene or "pole" in scene):
        return None
    mem = scene.get("membrane") or {}
    kappa, tension = mem.get("kappa"), mem.get("tension")
    if not (isinstance(kappa, (int, float)) and isinstance(tension, (int, float)) and kappa > 0 and tension > 0):
        return None
    return math.sqrt(kappa / (4.0 * tension))


def robust_range(s, values, quantile: float = ROBUST_QUANTILE) -> tuple[float, float]:
    """Limits that show a curve sampled evenly in arclength, spikes aside.

    The curve is resampled on 2001 points evenly spaced in s and the
    ``quantile`` and ``1 - quantile`` quantiles taken, so a spike over a
    short stretch of arclength (the ln r divergence of H at a pulled pole)
    does not flatten the rest.  0 is always included.
    """
    s = np.asarray(s, float)
    v = np.asarray(values, float)
    ok = np.isfinite(v) & np.isfinite(s)
    if not ok.any():
        return -1.0, 1.0
    s, v = s[ok], v[ok]
    if s[-1] > s[0]:
        v = np.interp(np.linspace(s[0], s[-1], 2001), s, v)
    lo, hi = np.quantile(v, [quantile, 1.0 - quantile])
    return min(0.0, float(lo)), max(0.0, float(hi))


def plot_curvature(result, ax=None, *, s_max: float | None = None) -> list:
    """H (and C on a coat) in 1/nm against arclength s (nm), with the marks that apply.

    Parameters
    ----------
    result : run folder, Equilibrium, kinetics Run, SavedRun or dict
        See :func:`as_drawable`.  With a scene (not a bare dict) the coat edge
        (where the area from the pole reaches ``curvature.area``) and, for a
        pulled pole, the tube's 1/(2 R0) = 1/(2 sqrt(kappa/(4 lambda0))) are marked.
    ax : matplotlib Axes, optional
    s_max : float, optional
        Draw only s <= s_max (nm).

    Returns
    -------
    list
        The H line, the C line (only where the scene has a coat or C is not all
        zero), the marks, and the legend.

    Notes
    -----
    The y range is :func:`robust_range` of H in arclength; when H leaves it
    (at a pulled pole, where H diverges like ln r), the curve is clipped, the
    axis label says "clipped" and a note gives the largest value and where.
    """
    d = as_drawable(result)
    profile = d.profile
    if ax is None:
        ax = _new_axes()
    s = np.asarray(profile["s"], dtype=float)
    keep = np.ones(s.shape, bool) if s_max is None else s <= s_max
    artists: list = []
    H = _column(profile, "H")
    C = _column(profile, "C")
    has_coat = bool("curvature" in d.scene or "lipids" in d.scene) if d.scene else \
        (C is not None and bool(np.any(C != 0)))
    if C is not None and not has_coat:
        C = None
    lo, hi = 0.0, 0.0
    if H is not None:
        (line,) = ax.plot(s[keep], H[keep], label=style.label("H", meaning=True).replace(" (1/nm)", ""),
                          color="C0", lw=1.5)
        artists.append(line)
        lo, hi = robust_range(s[keep], H[keep])
    if C is not None:
        (line,) = ax.plot(s[keep], C[keep], label=style.label("C", meaning=True).replace(" (1/nm)", ""),
                          color="C3", lw=1.5, ls="--")
        artists.append(line)
        lo, hi = min(lo, float(np.nanmin(C[keep]))), max(hi, float(np.nanmax(C[keep])))
    r0 = tether_radius(d.scene)
    z = np.asarray(profile["z"], float)
    if r0 is not None and float(np.nanmax(z)) > 2.0 * r0:
        target = 1.0 / (2.0 * r0)
        artists.append(ax.axhline(target, label=rf"$1/(2R_0)$ = {target:.3g} 1/nm, tube of $R_0$ = {r0:.3g} nm",
                                  **style.MARK))
        hi = max(hi, target)
    coat = (d.scene.get("curvature") or {}).get("area") if d.scene else None
    s_coat = coat_edge_arclength(profile, float(coat)) if isinstance(coat, (int, float)) else None
    if s_coat is not None and (s_max is None or s_coat <= s_max):
        artists.append(ax.axvline(s_coat, label=f"coat edge, s = {s_coat:.3g} nm", color="0.35", lw=0.9, ls=":"))
    artists.append(ax.axhline(0.0, **style.CORTEX))
    pad = 0.08 * ((hi - lo) or 1e-3)
    ylo, yhi = lo - pad, hi + pad
    ax.set_ylim(ylo, yhi)
    ax.set_xlabel(style.label("s"))
    ylabel = "$H$, $C$ (1/nm)" if C is not None else style.label("H")
    if H is not None:
        h = H[keep]
        out = np.isfinite(h) & ((h > yhi) | (h < ylo))
        if out.any():
            k = int(np.nanargmax(np.abs(h)))
            ylabel += ", clipped"
            artists.append(ax.annotate(f"clipped: $H$ = {h[k]:.3g} 1/nm at s = {s[keep][k]:.3g} nm",
                                       xy=(0.98, 0.97), xycoords="axes fraction", ha="right", va="top",
                                       fontsize=style.NOTE_SIZE, color="0.3"))
    ax.set_ylabel(ylabel)
    if len(artists) > 1:
        artists.append(ax.legend(loc="center right", fontsize=style.NOTE_SIZE, frameon=False))
    return artists


# --------------------------------------------------------------------------------------
# Titles
# --------------------------------------------------------------------------------------
def is_straight_tube(profile) -> bool:
    """A tube, not a bud: |psi| never passes the vertical by more than
    STRAIGHT_TUBE, and the wall within STRAIGHT_TUBE of the vertical is longer
    than the tube is wide (a bud at the onset of its overhang is vertical only
    over a short stretch of its equator)."""
    profile = _profile_dict(profile)
    psi = _column(profile, "psi")
    if psi is None:
        return False
    a = np.abs(psi)
    if not float(np.nanmax(a)) < 0.5 * np.pi + STRAIGHT_TUBE:
        return False
    s = np.asarray(profile["s"], float)
    r = np.asarray(profile["r"], float)
    vertical = np.abs(a - 0.5 * np.pi) < STRAIGHT_TUBE
    ds = np.gradient(s)
    length = float(np.sum(ds[vertical]))
    return bool(vertical.any()) and length > 2.0 * float(np.median(r[vertical]))


def shape_word(d: Drawable) -> str | None:
    """"overhang", "no overhang" or "straight tube" (:func:`is_straight_tube`:
    a tether whose wall passes the vertical by a hair is not a bud)."""
    oh = d.summary.get("overhang")
    if oh is None:
        return None
    if not oh:
        return "no overhang"
    if is_straight_tube(d.profile):
        psi = np.abs(np.asarray(d.profile["psi"], float))
        return f"straight tube (max $|\\psi|$ = {np.degrees(np.nanmax(psi)):.0f}°)"
    return "overhang"


def outcome(d: Drawable) -> tuple[str, str | None]:
    """(short outcome, the stop reason in full or None) of a run.

    A kinetics run says how it ended (completed, pinch-off at t, stopped at
    t) rather than "converged"; a static run whether it converged.
    """
    ev = d.summary.get("events") or {}
    if "stop_reason" in ev and ev.get("stop_reason") is not None:
        reason = str(ev["stop_reason"])
        t_stop = ev.get("stop_t")
        t_end = (d.summary.get("kinetics") or {}).get("t_end")
        if reason == "completed":
            return (f"completed, t = {t_end:g} s" if isinstance(t_end, (int, float)) else "completed"), None
        at = f" at t = {t_stop:g} s" if isinstance(t_stop, (int, float)) else ""
        if reason.startswith("pinch-off"):
            return f"pinch-off{at}", reason
        if reason.startswith("runaway"):
            return f"runaway{at}", reason
        return f"stopped early{at}", reason
    conv = d.summary.get("converged")
    if conv is None:
        return "", None
    if conv:
        return "converged", None
    return "NOT converged", d.summary.get("message") or None


def _title(d: Drawable) -> str:
    parts = [d.name] if d.name else []
    zmax = d.summary.get("z_max")
    if isinstance(zmax, (int, float)):
        parts.append(f"$z_\\mathrm{{max}}$ = {zmax:.4g} nm")
    word = shape_word(d)
    if word:
        parts.append(word)
    short, reason = outcome(d)
    if short:
        parts.append(short)
    title = ", ".join(parts)
    if reason and not reason.startswith("pinch-off"):
        title += "\n" + textwrap.fill(reason, 110)
    elif reason:
        title += f" ({reason.partition(': ')[2] or reason})"
    return title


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


def _color_for(d: Drawable) -> str | None:
    """phi when the scene models linkers, else C when it has a coat, else plain."""
    scene = d.scene
    if "linkers" in scene and _column(d.profile, "phi") is not None:
        return "phi"
    c = _column(d.profile, "C")
    if ("curvature" in scene or "lipids" in scene) and c is not None and np.nanmax(c) != np.nanmin(c):
        return "C"
    return None


# --------------------------------------------------------------------------------------
# The figures of a run
# --------------------------------------------------------------------------------------
def profile_figure(result) -> Figure:
    """The figure of ``profile.png``: the whole patch and, for a small feature, a zoom.

    Both panels at equal aspect; the zoom's window (:func:`zoom_radius`) is
    outlined on the whole patch.  Coloured by phi (linkers) or C (a coat),
    on one colour bar fitted to the data.
    """
    d = as_drawable(result)
    prof = d.profile
    color_by = _color_for(d)
    half = zoom_radius(prof)
    ncols = 2 if half is not None else 1
    fig = style.new_figure(style.PANEL_WIDTH * ncols + 1.2, style.PANEL_HEIGHT)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    c = _column(prof, color_by)
    lims = _clim(c) if c is not None else None
    mappable = None
    for ax in axes:
        arts = plot_profile(prof, ax=ax, color_by=color_by, clim=lims, colorbar=False)
        if c is not None:
            mappable = arts[0]
    r_edge = float(np.nanmax(prof["r"]))
    if half is not None:
        axes[0].set_title(f"whole patch ($r_\\mathrm{{edge}}$ = {r_edge:.4g} nm)", fontsize=style.TITLE_SIZE)
        (xlo, xhi), (ylo, yhi) = zoom_window(prof, half)
        axes[0].add_patch(Rectangle((xlo, ylo), xhi - xlo, yhi - ylo, fill=False, lw=0.8, ec="0.3", zorder=2))
        _apply_zoom(axes[1], prof, half)
        axes[1].set_title(f"zoom onto the feature: $|r|$ < {half:.4g} nm", fontsize=style.TITLE_SIZE)
    if mappable is not None:
        cb = fig.colorbar(mappable, ax=list(axes))
        cb.set_label(colorbar_label(color_by, *lims))
    fig.suptitle(_title(d), fontsize=style.TITLE_SIZE + 1)
    return fig


def curvature_figure(result) -> Figure:
    """The figure of ``curvature.png``: H (and C) against s; a zoom panel with the profile's."""
    d = as_drawable(result)
    prof = d.profile
    half = zoom_radius(prof)
    ncols = 2 if half is not None else 1
    fig = style.new_figure(style.PANEL_WIDTH * ncols + 0.6, style.PANEL_HEIGHT)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    plot_curvature(d, ax=axes[0])
    if half is not None:
        s = np.asarray(prof["s"], dtype=float)
        inside = np.asarray(prof["r"], dtype=float) <= half
        # arclength up to the first node beyond the zoom radius (overhangs included)
        s_hi = float(s[np.argmax(~inside)]) if (~inside).any() else float(s[-1])
        axes[0].set_title("whole profile", fontsize=style.TITLE_SIZE)
        plot_curvature(d, ax=axes[1], s_max=s_hi)
        axes[1].set_xlim(float(s[0]), s_hi)
        axes[1].set_title(f"the feature: $s$ < {s_hi:.4g} nm ($|r|$ < {half:.4g} nm)", fontsize=style.TITLE_SIZE)
        if axes[0].get_legend() is not None and axes[1].get_legend() is not None:
            axes[0].get_legend().remove()
    fig.suptitle(_title(d), fontsize=style.TITLE_SIZE + 1)
    return fig


def plot_run(outdir: str | os.PathLike, dpi: int = style.DPI) -> list[Path]:
    """Write ``profile.png`` and ``curvature.png`` of a finished run into ``outdir``.

    The profile is coloured by phi when the summary's scene has a "linkers" table and
    phi is present (by C when it has a coat instead; plain otherwise), on a colour
    scale fitted to the data.  When the feature (bud, tube, dome) is much smaller
    than the patch (see :func:`zoom_radius`), both figures get a second panel
    zoomed onto it, at equal aspect.  A kinetics run also gets ``timecourse.png``
    and ``shapes.png`` (:func:`plot_kinetics`).  Returns the paths written.
    """
    outdir = Path(outdir)
    run = read_run_checked(outdir)
    d = as_drawable(run)
    paths = [_save(profile_figure(d), outdir / "profile.png", dpi),
             _save(curvature_figure(d), outdir / "curvature.png", dpi)]
    if run.timeseries is not None:
        paths.extend(plot_kinetics(outdir, run, dpi))
    return paths


def load_shapes(outdir: str | os.PathLike) -> list[dict]:
    """The saved shapes of a kinetics run (result.npz): a list of dicts with
    ``t`` and the profile columns, in time order.

    Read by :func:`energymin.output.runs.read_shapes` (either layout of the
    file); raises :class:`PlotInputError` naming the file when it is not a
    result.npz as a kinetics run writes it (truncated, garbled, keys or shapes
    missing).
    """

    path = Path(outdir) / RESULT_FILE
    try:
        saved = read_shapes(path)
    except KeyError as exc:
        raise PlotInputError(f"{path}: not a result.npz of energymin (no array {exc})") from None
    except NPZ_ERRORS as exc:  # a damaged zip archive (formats.NPZ_ERRORS)
        raise PlotInputError(f"{path}: not a readable result.npz ({type(exc).__name__}: {exc})") from None
    m = saved.t.size
    tables = list(saved.columns.values())
    if saved.t.ndim != 1 or saved.nodes.shape != (m,) or any(a.ndim != 2 or a.shape != tables[0].shape
                                                             or a.shape[0] != m for a in tables):
        raise PlotInputError(f"{path}: {saved.nodes.size} shapes but {m} times, or tables of different shapes")
    for k in range(m):
        if not 2 <= saved.nodes[k] <= tables[0].shape[1]:
            raise PlotInputError(f"{path}: shape {k} has columns of different lengths or fewer than 2 nodes")
    shapes = [saved.shape(k) for k in range(m)]
    for k, sh in enumerate(shapes):
        if not (np.isfinite(sh["t"]) and np.all(np.isfinite(sh["r"])) and np.all(np.isfinite(sh["z"]))):
            raise PlotInputError(f"{path}: shape {k} has non-finite t, r or z")
    return shapes


def _shapes_of(result) -> list[dict]:
    """The saved shapes of a kinetics run folder, a Run (``.state.shapes``) or a list."""
    if isinstance(result, (str, os.PathLike)):
        return load_shapes(result)
    state = getattr(result, "state", None)
    if state is not None and hasattr(state, "shapes"):
        return list(state.shapes)
    return list(result)


def pick_shapes(shapes, max_shapes: int = 8, keep_times=()) -> list[int]:
    """Indices of at most ``max_shapes`` shapes evenly spread in order, the first and
    last always, and the shapes at ``keep_times`` (s; e.g. the first overhang)."""
    n = len(shapes)
    pick = set(np.linspace(0, n - 1, min(max_shapes, n)).round().astype(int).tolist())
    for t in keep_times:
        k = next((i for i, sh in enumerate(shapes) if t is not None and sh["t"] == t), None)
        if k is not None and k not in pick:
            # replace the nearest evenly spread shape that is not the first or last
            inner = sorted(pick - {0, n - 1}, key=lambda i: abs(i - k))
            if inner and len(pick) >= max_shapes:
                pick.discard(inner[0])
            pick.add(k)
    return sorted(pick)


def sequence_window(shapes) -> tuple[float, float, float]:
    """(half-width, z low, z high), nm: one equal-aspect window for all ``shapes``.

    Sized to the feature: the largest :func:`zoom_radius` of the shapes (or
    where the feature meets the flat, with a margin, when no zoom is proposed).
    """
    halves = [zoom_radius(sh) for sh in shapes]
    extents = [feature_extent(sh) for sh in shapes]
    r_edge = float(np.nanmax(shapes[-1]["r"]))
    if any(h is not None for h in halves):
        half = max(h for h in halves if h is not None)
    elif any(e is not None for e in extents):
        half = min(r_edge, max(ZOOM_MARGIN * e[1] for e in extents if e is not None))
    else:
        half = r_edge
    zlo, zhi = 0.0, 0.0
    for sh in shapes:
        inside = np.asarray(sh["r"], float) <= half
        z = np.asarray(sh["z"], float)[inside]
        zlo, zhi = min(zlo, float(z.min())), max(zhi, float(z.max()))
    pad = 0.1 * ((zhi - zlo) or half)
    zlo, zhi = zlo - pad, zhi + pad
    if zhi - zlo < MIN_ZOOM_RATIO * 2 * half:
        mid, need = 0.5 * (zlo + zhi), MIN_ZOOM_RATIO * 2 * half
        zlo, zhi = mid - 0.5 * need, mid + 0.5 * need
    return half, zlo, zhi


#: Width (inches) of one panel of shapes.png.
SHAPE_PANEL = 1.7


def _sequence_axes(chosen, colorbar_room=1.6):
    """A row of panels for the shapes, the figure's height fitted to the window's aspect."""
    half, zlo, zhi = sequence_window(chosen)
    height = min(6.0, max(1.8, SHAPE_PANEL * (zhi - zlo) / (2 * half) + 1.3))
    fig = style.new_figure(SHAPE_PANEL * len(chosen) + colorbar_room, height)
    return fig.subplots(1, len(chosen), sharey=True, squeeze=False)[0]


def plot_shape_sequence(result, axes=None, color_by="phi", max_shapes=8, events=None, *,
                        titles=None, window=None, clim=None):
    """Shapes of a kinetics run in small panels, each with its own r axis, at equal aspect.

    Parameters
    ----------
    result : run folder, kinetics Run or list of dict
        Shapes as :func:`load_shapes` gives them (``t`` and (n,) profile columns).
    axes : sequence of matplotlib Axes, optional
        One per shape drawn (see :func:`pick_shapes`); a fresh figure when absent.
    color_by : str
        Colour field; the scale spans the drawn shapes' values and the colour
        bar says so.
    max_shapes : int
    events : dict, optional
        summary.json's "events": the first-overhang and stop shapes are
        always drawn and their panels say so.
    titles : sequence of str, optional
        One title per shape, in place of its time (shapes of different runs,
        e.g. the paper figures'; then every shape is drawn, at most
        ``max_shapes``, and a shape needs no ``t``).
    window : (3,) float, optional
        (half-width, z low, z high) in nm, one window shared with other
        panels; by default :func:`sequence_window` of the drawn shapes.
    clim : (2,) float, optional
        Colour limits shared with other panels; by default the drawn
        shapes' range (:func:`color_limits`).

    Returns
    -------
    list
        The lines drawn (one per shape) and the panel titles.  The common
        window is sized to the feature of the shapes (:func:`zoom_radius` of
        each, the largest), the same in every panel.
    """
    shapes = _shapes_of(result)
    events = events or {}
    t_oh, t_stop = events.get("first_overhang_t"), events.get("stop_t")
    if titles is not None:
        if len(titles) != len(shapes) or len(shapes) > max_shapes:
            raise ValueError(f"titles: {len(titles)} given for {len(shapes)} shapes (at most {max_shapes})")
        chosen = list(shapes)
    else:
        chosen = [shapes[k] for k in pick_shapes(shapes, max_shapes, (t_oh, t_stop))]
    if axes is None:
        axes = _sequence_axes(chosen)
    half, zlo, zhi = sequence_window(chosen) if window is None else window
    values = np.concatenate([np.asarray(sh.get(color_by, np.full(len(sh["r"]), np.nan)), float)
                             for sh in chosen])
    finite = bool(np.isfinite(values).any())
    lims = (color_limits(values) if clim is None else tuple(clim)) if finite else None
    arts = []
    for k, (ax, sh) in enumerate(zip(axes, chosen)):
        r, z = np.asarray(sh["r"], float), np.asarray(sh["z"], float)
        c = np.asarray(sh[color_by], float) if finite and color_by in sh else None
        arts.append(_profile_line(ax, r, z, c, style.CMAP, lims, 1.6))
        ax.axhline(0.0, **style.CORTEX)
        ax.axvline(0.0, **style.SYMMETRY_AXIS)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(-half, half)
        ax.set_ylim(zlo, zhi)
        ax.set_xlabel(style.label("r"))
        tags = []
        if t_oh is not None and sh["t"] == t_oh:
            tags.append("first overhang")
        if t_stop is not None and sh["t"] == t_stop:
            reason = str(events.get("stop_reason") or "")
            tags.append("pinch-off" if reason.startswith("pinch") else "stop")
        title = titles[k] if titles is not None else f"$t$ = {sh['t']:g} s" + ("\n" + ", ".join(tags) if tags else "")
        arts.append(ax.set_title(title, fontsize=style.NOTE_SIZE + 1))
    axes[0].set_ylabel(style.label("z"))
    return arts


def shapes_figure(result, events=None) -> Figure:
    """The figure of ``shapes.png``: the saved shapes in small panels, one colour bar.

    ``result``: a kinetics run folder (or its SavedRun), a kinetics Run, or a
    list of shapes (then ``events``, summary.json's "events", marks them).
    """
    d = None
    if isinstance(result, (str, os.PathLike)):
        result = read_run_checked(result)
    if isinstance(result, SavedRun):
        d, shapes = as_drawable(result), load_shapes(result.path)
    elif hasattr(result, "state"):
        d, shapes = as_drawable(result), _shapes_of(result)
    else:
        shapes = _shapes_of(result)
    if d is not None and events is None:
        events = d.summary.get("events")
    has_phi = any(np.isfinite(np.asarray(sh["phi"], float)).any() for sh in shapes)
    color_by = "phi" if has_phi else "C"
    keep = ((events or {}).get("first_overhang_t"), (events or {}).get("stop_t"))
    axes = _sequence_axes([shapes[k] for k in pick_shapes(shapes, 8, keep)])
    fig = axes[0].figure
    arts = plot_shape_sequence(shapes, axes=axes, color_by=color_by, events=events)
    mappable = next((a for a in arts if isinstance(a, LineCollection)), None)
    note = ""
    if mappable is not None:
        lo, hi = mappable.get_clim()
        fig.colorbar(mappable, ax=list(axes), aspect=10).set_label(style.label(color_by))
        note = f", coloured by {COLOR_LABELS.get(color_by, color_by)} ({style.range_note(lo, hi)})"
    name = d.name if d is not None and d.name else "kinetics run"
    fig.suptitle(f"{name}: saved shapes in one window{note}", fontsize=style.TITLE_SIZE)
    return fig


def timecourse_figure(result) -> Figure:
    """The figure of ``timecourse.png``: z_max, phi and C at the pole against t.

    ``result``: a kinetics run folder (or its SavedRun) or a kinetics Run.

    The first overhang and the end of the run (pinch-off, or a stop with its
    reason) are marked on every panel; the title says how the run ended.
    """
    if isinstance(result, (str, os.PathLike)):
        result = read_run_checked(result)
    d = as_drawable(result)
    rows = getattr(getattr(result, "state", None), "rows", None)
    if rows:  # a kinetics Run: its time series as rows of dicts
        ts = {key: np.array([np.nan if row[key] is None else row[key] for row in rows], float)
              for key in ("t", "z_max", "phi_pole", "C_pole")}
    else:
        ts = getattr(result, "timeseries", None)
    if ts is None:
        raise PlotInputError("a time course needs a kinetics run: its folder (timeseries.csv) or its Run")
    t = np.asarray(ts["t"], float)
    fig = style.new_figure(12.0, 3.8)
    axes = fig.subplots(1, 3)
    for ax, key in zip(axes, ("z_max", "phi_pole", "C_pole")):
        y = np.asarray(ts[key], float)
        ax.plot(t, y, "-", color="C0", lw=1.5)
        ax.set_ylabel(style.label(key))
        ax.set_xlabel(style.label("t"))
        fin = y[np.isfinite(y)]
        if key == "phi_pole" and fin.size:
            lo, hi = _clim(fin)
            pad = 0.1 * (hi - lo)
            ax.set_ylim(max(0.0, lo - pad), min(1.0, hi + pad) if hi <= 1.0 else hi + pad)
    ev = d.summary.get("events") or {}
    marks = []
    if ev.get("first_overhang_t") is not None:
        marks.append((float(ev["first_overhang_t"]), "first overhang", style.EVENT_COLORS["first overhang"]))
    reason = str(ev.get("stop_reason") or "")
    if ev.get("stop_t") is not None and reason and reason != "completed":
        kind = "pinch-off" if reason.startswith("pinch") else "stop"
        marks.append((float(ev["stop_t"]), kind, style.EVENT_COLORS[kind]))
    for ax in axes:
        for tm, lab, color in marks:
            ax.axvline(tm, color=color, ls="--", lw=1.0, label=f"{lab}, $t$ = {tm:g} s")
    if marks:
        axes[0].legend(loc="best", fontsize=style.NOTE_SIZE, frameon=False)
    fig.suptitle(_title(d), fontsize=style.TITLE_SIZE + 1)
    return fig


def plot_kinetics(outdir, run=None, dpi=style.DPI) -> list[Path]:
    """``timecourse.png`` (z_max, phi at the pole and C at the pole against t)
    and ``shapes.png`` (the saved shapes coloured by phi) of a kinetics run."""
    outdir = Path(outdir)
    run = run if run is not None else read_run_checked(outdir)
    paths = [_save(timecourse_figure(run), outdir / "timecourse.png", dpi)]
    if (outdir / RESULT_FILE).exists():
        paths.append(_save(shapes_figure(run), outdir / "shapes.png", dpi))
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
               dpi: int = style.DPI) -> Path:
    """Draw the phase map of a sweep folder: writes and returns ``outdir/phase_map.png``.

    See :func:`phase_map_figure`.
    """
    outdir = Path(outdir)
    return _save(phase_map_figure(outdir, x=x, y=y), outdir / "phase_map.png", dpi)


def phase_map_figure(outdir: str | os.PathLike, x: str | None = None, y: str | None = None) -> Figure:
    """The phase map of a sweep folder (the figure of ``phase_map.png``).

    ``x`` and ``y`` are swept parameters (dotted keys, columns of sweep.csv before
    ``status``); by default the first two that take more than one value. A numeric
    axis spanning more than 10x is logarithmic; a string axis is categorical.
    Colour: overhang / no overhang / pinch-off (the stop reason says so) / failed.
    Second channel, written next to each marker: the time of the first overhang (s)
    in a kinetics sweep where there is one, else the neck radius (nm) where there
    is a neck.  Axes are labelled with the parameters' symbols and units
    (:data:`energymin.output.style.SCENE_KEYS`), the scene key beside them.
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

    fig = style.new_figure(7.0, 5.5)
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
    ax.set_xlabel(_key_label(x))
    if y is not None:
        ax.set_ylabel(_key_label(y))
    for setlim, cats in ((ax.set_xlim, xcats), (ax.set_ylim, ycats)):
        if cats is not None:
            setlim(-0.5, len(cats) - 0.5)
    if xcats is None and not xlog and len(set(xs)) == 1:
        ax.set_xlim(xs[0] - 1, xs[0] + 1)
    ax.margins(0.15)
    ax.grid(True, color="0.9", zorder=0)
    second = "time of the first overhang" if kinetic else "neck radius"
    ax.set_title(f"{outdir.name}: {n} points; numbers beside the markers: {second}", fontsize=style.TITLE_SIZE)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=style.NOTE_SIZE, frameon=False)
    return fig


def _key_label(key: str) -> str:
    """``"$\\zeta$  [linkers.zeta]"``: the symbol and unit, and the scene key to set it."""
    text = style.label(key)
    return key if text == key else f"{text}   [{key}]"
