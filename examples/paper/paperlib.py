"""Shared helpers of the paper-reproduction scripts (examples/paper/fig*.py).

Every figure script builds its scenes from the three base scenes in
``scenes/`` (one calibration for the whole set: docs/paper.md) with
``energymin.scene.with_changes``, runs them through energymin's Python API
(``equilibrium.solve``, ``simulate.simulate``), draws its panels with
matplotlib (Agg) in the house style (the shape panels of
``energymin.output.plot``, the symbols and units of
``energymin.output.style``: :func:`draw_shapes`) and writes ``figN.png`` and
``figN.json`` (the measured numbers its claims need) into the output folder.

``--quick`` lowers the resolution (40 nodes, 120 s steps, fewer parameter
values) so that the test suite can run every script in seconds; the numbers
it gives are for the tests' qualitative checks only.

``--cache DIR`` keeps every run a script makes (its time series, saved and
final shapes, or a static solve's numbers) in DIR, one JSON file per run
named by the scene and a key (:func:`run_key`: the SHA-256 of the scene and
of the engine's source without the modules that only draw), and reads a run
from there instead of solving it again.  A figure can so be redrawn after a
change to its drawing code in seconds; a change to the scene or the engine
makes a new key, and the run is solved again.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy

import matplotlib

matplotlib.use("Agg")
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

import energymin  # noqa: E402
from energymin.physics import closed_forms  # noqa: E402
from energymin.solvers import equilibrium  # noqa: E402
from energymin.scene import load_scene, scene_to_dict, with_changes  # noqa: E402
from energymin.output.provenance import scene_hash  # noqa: E402
from energymin.output import plot, style  # noqa: E402
from energymin.app.simulate import simulate  # noqa: E402
from energymin.physics.units import KBT  # noqa: E402

HERE = Path(__file__).resolve().parent
SCENES = HERE / "scenes"
DEFAULT_OUT = HERE.parents[1] / "docs" / "figures" / "paper"

#: Resolution of the quick mode (tests) and of the full mode (the figures).
#: The quick mode also ends a run after 2 failed halvings (the full mode keeps
#: each scene's own), so a step without an equilibrium is reported quickly.
QUICK = {"mesh.nodes": 40, "time.step": 120.0, "time.max_halvings": 2}
FULL = {}

ZETAS = (0.001, 0.01, 0.1, 1.0)


def calibration():
    """(rho in 1/nm^2, delta in nm) of the paper set: the joint calibration
    (calibrate_joint.py), carried by all three base scenes."""
    vals = {(sc.linkers.density, sc.linkers.bond_length)
            for sc in (load_scene(SCENES / f"{n}.toml") for n in ("force", "pressure", "ps"))}
    if len(vals) != 1:
        raise ValueError(f"the base scenes in {SCENES} carry different (rho, delta): {sorted(vals)}")
    return vals.pop()


def calibration_label():
    rho, delta = calibration()
    return f", {sym('linkers.density', rho)}, {sym('linkers.bond_length', delta)}"


def parse_args(doc, argv=None, extra=None):
    """The figure scripts' options; ``extra(parser)`` adds a script's own.

    ``--cache DIR`` sets the folder of the run cache (:data:`CACHE`) for the
    rest of the process; without it nothing is cached."""
    ap = argparse.ArgumentParser(description=doc.strip().split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="low resolution, few parameter values (tests)")
    ap.add_argument("-o", "--output", default=str(DEFAULT_OUT), help="folder for figN.png and figN.json")
    ap.add_argument("--cache", default=None,
                    help="folder that keeps every run (reused while the scene and the engine are unchanged)")
    if extra is not None:
        extra(ap)
    args = ap.parse_args(argv)
    CACHE["folder"] = None if args.cache is None else Path(args.cache)
    return args


# ------------------------------------------------------------------ the run cache
#: The run cache: its folder (None: off) and the counts of runs solved and
#: read since the last :func:`reset_counts`.
CACHE = {"folder": None, "solved": 0, "read": 0}

#: Modules of the package that only draw: a change to them does not change a
#: run, so they are left out of :func:`engine_hash`.
DRAWING_ONLY = ("output/plot.py", "output/style.py")
#: Folders a run never imports (the command line's comparisons and bench).
NOT_IN_A_RUN = ("verify/",)


def engine_hash():
    """SHA-256 (hex) of the energymin source a run depends on: every .py file
    (sorted by path) but :data:`DRAWING_ONLY` and :data:`NOT_IN_A_RUN`."""
    h = hashlib.sha256()
    root = Path(energymin.__file__).resolve().parent
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root).as_posix()
        if rel in DRAWING_ONLY or rel.startswith(NOT_IN_A_RUN):
            continue
        h.update(rel.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def run_key(scene, kind):
    """Cache key of one run (20 hex digits): its kind ("kinetics" or
    "static"), the scene's hash and :func:`engine_hash`."""
    text = json.dumps({"kind": kind, "scene": scene_hash(scene_to_dict(scene)), "engine": engine_hash()},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def reset_counts():
    CACHE["solved"] = CACHE["read"] = 0


def _cache_path(scene, kind):
    folder = CACHE["folder"]
    return None if folder is None else folder / f"{scene.name}_{kind}_{run_key(scene, kind)}.json"


def _cache_read(path):
    if path is None or not path.exists():
        return None
    CACHE["read"] += 1
    log(f"from the cache: {path.name}")
    return json.loads(path.read_text())


def _cache_write(path, record):
    """Write one run's record atomically (a finished file or none)."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(record, default=_json_default) + "\n")
    tmp.replace(path)


def _arrays(d):
    """A shape dict read from JSON with its lists made (n,) float arrays."""
    return {k: (numpy.asarray(v, float) if isinstance(v, list) else v) for k, v in d.items()}


def base(name, quick, changes=None):
    """A base scene (``scenes/<name>.toml``) at the mode's resolution, with changes."""
    ch = dict(QUICK if quick else FULL)
    ch.update(changes or {})
    return with_changes(load_scene(SCENES / f"{name}.toml"), ch)


def solve(scene):
    """equilibrium.solve with a log line (the scene must be static).

    Returns a :class:`types.SimpleNamespace` with what the figures read of
    the equilibrium: ``converged`` (bool), ``pole_height`` (nm),
    ``pole_force`` (pN or None), ``message``, ``iterations`` and
    ``wall_time_s``; read from the run cache when it holds this run."""
    path = _cache_path(scene, "static")
    rec = _cache_read(path)
    if rec is None:
        t0 = time.perf_counter()
        eq = equilibrium.solve(scene)
        rec = {"converged": bool(eq.converged), "pole_height": float(eq.pole_height),
               "pole_force": None if eq.pole_force is None else float(eq.pole_force),
               "message": eq.message, "iterations": int(eq.iterations),
               "wall_time_s": time.perf_counter() - t0}
        CACHE["solved"] += 1
        _cache_write(path, rec)
    log(f"{scene.name} static: {_describe(scene)} "
        f"{'F' if scene.force is not None else 'pole'}="
        f"{scene.force.value if scene.force is not None else scene.pole.height:g} -> converged {rec['converged']}, "
        f"{rec['iterations']} it, {rec['wall_time_s']:.1f} s")
    return SimpleNamespace(**rec)


def kinetics(scene):
    """Run a kinetics scene; return a plain dict of what the figures need.

    Keys: ``rows`` (the time series, list of dicts), ``shapes`` (saved
    shapes), ``final`` (r, z, psi, phi, C of the last shape), ``ok``,
    ``stop_reason``, ``first_overhang_t``, ``neck_at_overhang`` (nm),
    ``wall_time_s``.  The run's work folder is temporary.  Read from the
    run cache when it holds this run (``wall_time_s`` is then the time the
    run took when it was solved).
    """
    path = _cache_path(scene, "kinetics")
    rec = _cache_read(path)
    if rec is not None:
        rec["shapes"] = [_arrays(sh) for sh in rec["shapes"]]
        rec["final"] = _arrays(rec["final"])
        return rec
    rec = _kinetics(scene)
    CACHE["solved"] += 1
    _cache_write(path, rec)
    return rec


def _kinetics(scene):
    work = Path(tempfile.mkdtemp(prefix="energymin-paper-"))
    try:
        run = simulate(scene, work / "run", progress=False)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    eq = run.final
    rows = run.state.rows
    log(f"{scene.name}: {_describe(scene)} -> {run.stop_reason}, t = {rows[-1]['t']:g} s, "
        f"{run.wall_time_s:.1f} s wall")
    t_oh = run.state.events.get("first_overhang_t")
    neck_oh = None
    if t_oh is not None:
        neck_oh = next((r["neck_radius"] for r in rows if r["t"] == t_oh), None)
    p = eq.profile
    phi = eq.phi if eq.phi is not None else numpy.full(p.r.shape, numpy.nan)
    return {
        "rows": rows,
        "shapes": run.state.shapes,
        "final": {"r": numpy.asarray(p.r), "z": numpy.asarray(p.z), "psi": numpy.asarray(p.psi_node),
                  "phi": numpy.asarray(phi), "C": numpy.asarray(eq.C), "s": numpy.asarray(p.s),
                  "H": numpy.asarray(p.H)},
        "ok": bool(run.ok and all(r["converged"] for r in rows)),
        "stop_reason": run.stop_reason,
        "first_overhang_t": t_oh,
        "neck_at_overhang": neck_oh,
        "wall_time_s": run.wall_time_s,
    }


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def _describe(scene):
    parts = []
    if scene.force is not None:
        parts.append(f"F={scene.force.value:g}")
    if scene.pressure is not None:
        parts.append(f"p={scene.pressure.value:g}")
    if scene.linkers is not None:
        parts.append(f"zeta={scene.linkers.zeta:g} k_lin={scene.linkers.stiffness:g}")
    if scene.lipids is not None:
        parts.append(f"ps={scene.lipids.preset} a={scene.lipids.alpha:g} b={scene.lipids.beta:g}")
    if scene.noise is not None:
        parts.append(f"noise={scene.noise.initial:g}/{scene.noise.amplitude:g}")
    parts.append(f"kappa={scene.membrane.kappa:.4g} lam={scene.membrane.tension:g} n={scene.mesh.nodes}")
    return " ".join(parts)


def numbers(res):
    """The measured numbers of one kinetics run, for the JSON files."""
    rows = res["rows"]
    last = rows[-1]
    out = {
        "converged": res["ok"],
        "stop_reason": res["stop_reason"],
        "t_end": last["t"],
        "pole_height": round(float(last["pole_height"]), 3),
        "z_max": round(float(last["z_max"]), 3),
        "phi_pole": None if last["phi_pole"] is None else round(float(last["phi_pole"]), 5),
        "phi_pole_first_step": None if len(rows) < 2 or rows[1]["phi_pole"] is None
        else round(float(rows[1]["phi_pole"]), 5),
        "t_first_step": rows[1]["t"] if len(rows) > 1 else None,
        "overhang": bool(last["overhang"]),
        "first_overhang_t": res["first_overhang_t"],
        "neck_at_overhang": None if res["neck_at_overhang"] is None else round(res["neck_at_overhang"], 2),
        "neck_end": None if last["neck_radius"] is None else round(float(last["neck_radius"]), 2),
        "wall_time_s": round(res["wall_time_s"], 2),
    }
    fin = res["final"]
    if numpy.isfinite(fin["phi"]).any():
        r = fin["r"]
        lifted = fin["z"] > 0.5 * fin["z"].max() if fin["z"].max() > 0 else numpy.zeros(r.shape, bool)
        out["phi_min"] = round(float(numpy.nanmin(fin["phi"])), 5)
        out["phi_mean_lifted"] = None if not lifted.any() else round(float(numpy.mean(fin["phi"][lifted])), 5)
    return out


def phi_eq(z, scene):
    lk = scene.linkers
    return closed_forms.phi_eq(z, lk.stiffness, lk.bond_length, lk.zeta, KBT)


def phi_eq_force(force, scene):
    """The uncoupled steady state: Bell's law with the whole load f on the linker."""
    lk = scene.linkers
    return 1.0 / (1.0 + lk.zeta * numpy.exp(numpy.minimum(numpy.asarray(force, float) * lk.bond_length / KBT, 700)))


# ------------------------------------------------------------------ drawing
# The figures take their symbols, units, colour map and marks from
# energymin.output.style and draw their shapes with energymin.output.plot's
# shape panels (equal aspect, a window sized to the feature, a fitted colour
# scale that says so), the same code as `energymin plot`'s shapes.png.

#: The seed's names of the pole quantities, said once in every figure that uses them.
POLE_NOTE = (r"$z_\mathrm{pole}$, $\phi_\mathrm{pole}$: height and bound linker fraction at the pole "
             r"(the seed's $z_c$, $\phi_c$)")


def new_figure(rows, cols, size):
    """A figure of rows x cols plain panels (Agg, constrained layout): (fig, (rows, cols) axes)."""
    fig = style.new_figure(*size)
    return fig, fig.subplots(rows, cols, squeeze=False)


def new_panels(rows, cols, size):
    """A figure of rows x cols panels, each in its own subfigure, so that a
    shape panel (:func:`draw_shapes`) can hold one axes per shape under one
    title.  Returns (fig, (rows, cols) array of axes); ``ax.figure`` is the
    panel's subfigure."""
    fig = style.new_figure(*size)
    subs = fig.subfigures(rows, cols, squeeze=False)
    axes = numpy.empty((rows, cols), dtype=object)
    for i in range(rows):
        for j in range(cols):
            axes[i, j] = subs[i, j].subplots()
    return fig, axes


def title(ax, text):
    """A panel's title at the style's size."""
    return ax.set_title(text, fontsize=style.TITLE_SIZE)


def shape_window(shapes):
    """(half-width, z low, z high) in nm: one equal-aspect window, sized to
    the features of all ``shapes`` (plot.sequence_window), for panels that
    are to be compared."""
    return plot.sequence_window([_profile(sh, "z") for sh in shapes])


def _profile(sh, color_by):
    """The columns plot.py's shape panels read: (n,) float arrays s, r, z (nm)
    and the colour field (NaN where the shape has none)."""
    r = numpy.asarray(sh["r"], float)
    return {"s": numpy.asarray(sh["s"], float), "r": r, "z": numpy.asarray(sh["z"], float),
            color_by: numpy.asarray(sh.get(color_by, numpy.full(r.size, numpy.nan)), float)}


def field_limits(shapes, key="phi"):
    """The fitted colour range of ``key`` over all ``shapes`` (None where none has it)."""
    vals = [numpy.asarray(sh.get(key, []), float).ravel() for sh in shapes]
    vals = numpy.concatenate(vals) if vals else numpy.array([])
    if not numpy.isfinite(vals).any():
        return None
    lo, hi = plot.color_limits(vals)
    # a field that falls to practically nothing (phi ~ 1e-150 on a detached
    # pole) is shown from 0, not from a number no colour can tell apart
    return (0.0 if 0.0 <= lo < 1e-3 * (hi - lo) else lo), hi


def _shape_grid(sub, n, aspect, label_room=0.55):
    """(rows, cols) of n equal-aspect shape panels in subfigure ``sub`` that
    draws them largest: a row, a column or two rows.  ``aspect``: the window's
    height / width; ``label_room``: inches each panel loses to its labels."""
    dpi = sub.figure.dpi
    width, height = sub.bbox.width / dpi - 1.2, sub.bbox.height / dpi - 0.5  # colour bar, panel title
    best, size = (1, n), -1.0
    for rows in sorted({1, n, 2} - {0}):
        if rows > n:
            continue
        cols = -(-n // rows)
        w, h = width / cols - label_room, height / rows - label_room
        s = min(w, h / aspect) if w > 0 and h > 0 else 0.0
        if s > size * 1.05:
            best, size = (rows, cols), s
    return best


def draw_shapes(ax, shapes, labels, heading, *, window=None, clim=None, color_by="phi", colorbar=True):
    """The shapes of one panel, one small axes each (equal aspect, one window).

    The panel's axes ``ax`` (from :func:`new_panels`) is replaced by one axes
    per shape in its subfigure, drawn by ``plot.plot_shape_sequence``: the
    mirrored profile coloured by ``color_by``, the cortex and the symmetry
    axis, each axes with its own r axis.

    Parameters
    ----------
    ax : matplotlib Axes
        The panel, alone in its subfigure.
    shapes : list of dict
        Profiles, (n,) float arrays ``s``, ``r``, ``z`` (nm) and ``color_by``.
    labels : list of str
        One title per shape.
    heading : str
        The panel's title.
    window : (3,) float, optional
        (half-width, z low, z high) nm shared with other panels
        (:func:`shape_window`); by default fitted to these shapes.
    clim : (2,) float, optional
        Colour limits shared with other panels (:func:`field_limits`); by
        default fitted to these shapes.
    colorbar : bool
        A colour bar beside the panel, saying the range is fitted.

    Returns
    -------
    (list of Axes, LineCollection or None)
    """
    sub = ax.figure
    ax.remove()
    prof = [_profile(sh, color_by) for sh in shapes]
    window = plot.sequence_window(prof) if window is None else window
    half, zlo, zhi = window
    rows, cols = _shape_grid(sub, len(prof), (zhi - zlo) / (2.0 * half))
    grid = sub.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)
    axes = list(grid.ravel()[:len(prof)])
    for a in grid.ravel()[len(prof):]:
        a.set_axis_off()
    clim = field_limits(prof, color_by) if clim is None else clim
    one_line = cols == 1 or 2.0 * half > (zhi - zlo)
    labels = [lab.replace("\n", ", ") for lab in labels] if one_line else list(labels)
    arts = plot.plot_shape_sequence(prof, axes=axes, color_by=color_by, titles=labels,
                                    window=window, clim=clim, max_shapes=max(8, len(prof)))
    for k, a in enumerate(axes):
        a.tick_params(labelsize=style.NOTE_SIZE)
        a.title.set_fontsize(style.NOTE_SIZE)
        narrow = 2 * half < 0.4 * (zhi - zlo)  # a tall, narrow window: three upright labels
        a.xaxis.set_major_locator(MaxNLocator(nbins=2) if narrow else MaxNLocator(nbins=4))
        if narrow:
            a.tick_params(axis="x", labelrotation=90)
        row, col = divmod(k, cols)
        bottom = row == rows - 1 or k + cols >= len(prof)  # no panel below it
        a.set_ylabel(style.label("z") if col == 0 else "")
        a.tick_params(labelleft=col == 0, labelbottom=bottom)
        if not bottom:
            a.set_xlabel("")
    lc = next((x for x in arts if isinstance(x, LineCollection)), None)
    if lc is not None and colorbar:
        lo, hi = lc.get_clim()
        cb = sub.colorbar(lc, ax=axes, aspect=20, shrink=0.8, fraction=0.05)
        cb.set_label(f"{style.label(color_by)}\n{style.range_note(lo, hi)}", fontsize=style.NOTE_SIZE)
    sub.suptitle(heading, fontsize=style.TITLE_SIZE)
    return axes, lc


def timecourse(ax, res, key, label, **kw):
    """``key`` of a run's time series against t; axis labels from the style."""
    t = [r["t"] for r in res["rows"]]
    y = [numpy.nan if r[key] is None else r[key] for r in res["rows"]]
    ax.set_xlabel(style.label("t"))
    ax.set_ylabel(style.label(key))
    return ax.plot(t, y, label=label, **kw)


def sym(key, value, unit=True):
    """``"$\\zeta$ = 0.01"``: a scene key's symbol (style.SCENE_KEYS) and a value with its unit."""
    s, u = style.SCENE_KEYS.get(key, (key, None))
    return f"{s} = {value:g}" + (f" {u}" if unit and u else "")


def legend(ax, **kw):
    """A legend at the style's note size, outside the data when ``outside``."""
    outside = kw.pop("outside", False)
    if outside:
        kw.setdefault("loc", "upper left")
        kw.setdefault("bbox_to_anchor", (1.01, 1.0))
        kw.setdefault("borderaxespad", 0.0)
    return ax.legend(fontsize=style.NOTE_SIZE - 1, **kw)


#: The last figure each script drew in this process, by stem (the tests' visual checks read it).
DRAWN = {}


def save(fig, outdir, stem, data):
    """Write ``stem.png`` and ``stem.json`` into outdir; return their paths."""
    DRAWN[stem] = fig
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    png = outdir / f"{stem}.png"
    fig.savefig(png, dpi=110)
    js = outdir / f"{stem}.json"
    js.write_text(json.dumps(data, indent=1, default=_json_default) + "\n")
    return png, js


def _json_default(o):
    if isinstance(o, (numpy.floating, numpy.integer)):
        return o.item()
    if isinstance(o, numpy.bool_):
        return bool(o)
    if isinstance(o, numpy.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def header(args, stem):
    return {"figure": stem, "quick": bool(args.quick), "command": f"python examples/paper/{stem}.py"
            + (" --quick" if args.quick else ""), "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def fmt(v, nd=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{nd}g}"


def ensure_path():
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))


# ------------------------------------------------------------------ PS studies
def at_time(res, t, key):
    """``key`` of the time-series row at time t (None if the run stopped before)."""
    for r in res["rows"]:
        if abs(r["t"] - t) < 1e-6 or r["t"] > t:
            return r[key]
    return None


def area_coordinate(final):
    r, z = final["r"], final["z"]
    ds = numpy.hypot(numpy.diff(r), numpy.diff(z))
    return numpy.concatenate([[0.0], numpy.cumsum(numpy.pi * (r[:-1] + r[1:]) * ds)])


def coat_mean(final, key, area):
    """Area-weighted mean of a field over the first ``area`` nm^2 of membrane."""
    a = area_coordinate(final)
    v = numpy.asarray(final[key], float)
    m = a <= area
    if m.sum() < 2:
        return float(v[0])
    aa, vv = a[m], v[m]
    return float(numpy.trapezoid(vv, aa) / (aa[-1] - aa[0]))


def neck_info(final):
    """(neck radius, |H| r at the neck) of a shape with an overhang, else (None, None).

    |H| r = 0 for a catenoid-like (minimal-surface) neck, 1/2 for a cylinder."""
    r, psi = final["r"], final["psi"]
    seg = 0.5 * (psi[:-1] + psi[1:]) if psi.size == r.size else psi
    back = numpy.flatnonzero(numpy.cos(seg) < 0.0)
    if back.size == 0:
        return None, None
    start = back[0]
    fwd = numpy.flatnonzero(numpy.cos(seg[start:]) >= 0.0)
    end = start + (fwd[0] if fwd.size else seg.size - start)
    end = min(end, r.size - 1)
    return float(r[end]), float(abs(final["H"][end]) * r[end])


def ps_numbers(res, scene):
    n = numbers(res)
    area = scene.curvature.area
    fin = res["final"]
    if numpy.isfinite(fin["phi"]).any():
        n["phi_coat_mean"] = round(coat_mean(fin, "phi", area), 5)
    n["C_coat_mean"] = round(coat_mean(fin, "C", area), 6)
    rn, hr = neck_info(fin)
    n["neck_final"] = None if rn is None else round(rn, 2)
    n["neck_H_r_final"] = None if hr is None else round(hr, 3)
    for t in (480.0,):
        n[f"z_max_{t:g}s"] = at_time(res, t, "z_max")
        n[f"phi_pole_{t:g}s"] = at_time(res, t, "phi_pole")
    n["pinch_off"] = res["stop_reason"].startswith("pinch-off")
    return n


def outcome(n):
    if not n["converged"] and not n["pinch_off"]:
        return "failed"
    if n["pinch_off"]:
        return "pinch-off"
    return "overhang" if n["first_overhang_t"] is not None else "no overhang"


OUTCOME_STYLE = {"overhang": ("tab:red", "o"), "no overhang": ("tab:blue", "o"),
                 "pinch-off": ("tab:purple", "D"), "failed": ("0.5", "X")}


def phase_map(ax, entries, xlabel, ylabel, xlog=True):
    """entries: list of (x, y_label, numbers); categorical y, outcome colours,
    annotated with the first-overhang time and the final neck radius (or the
    final height without an overhang); the legend outside the points."""
    ylabels = list(dict.fromkeys(e[1] for e in entries))
    seen = set()
    for x, ylab, n in entries:
        o = outcome(n)
        col, mk = OUTCOME_STYLE[o]
        y = ylabels.index(ylab)
        ax.scatter([x], [y], s=110, c=col, marker=mk, label=None if o in seen else o, zorder=3)
        seen.add(o)
        t = n["first_overhang_t"]
        txt = f"overhang {t:g} s" if t is not None else f"{style.symbol('z_max')} {n['z_max']:.0f} nm"
        if n.get("neck_final") is not None:
            txt += f"\nneck {n['neck_final']:.0f} nm"
        ax.annotate(txt, (x, y), textcoords="offset points", xytext=(0, 9), ha="center",
                    fontsize=style.NOTE_SIZE - 1)
    if xlog:
        ax.set_xscale("log")
    ax.set_yticks(range(len(ylabels)), ylabels)
    ax.set_ylim(-0.5, len(ylabels) - 0.2)
    xs = [e[0] for e in entries]
    if xlog:
        ax.set_xlim(min(xs) / 3.0, max(xs) * 3.0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=style.NOTE_SIZE - 1, loc="upper center", bbox_to_anchor=(0.5, -0.18),
              ncol=len(seen), borderaxespad=0.0, handletextpad=0.3, columnspacing=1.0)
