"""Shared helpers of the paper-reproduction scripts (examples/paper/fig*.py).

Every figure script builds its scenes from the three base scenes in
``scenes/`` (one calibration for the whole set: docs/paper.md) with
``energymin.scene.with_changes``, runs them through energymin's Python API
(``equilibrium.solve``, ``simulate.simulate``), draws its panels with
matplotlib (Agg) and writes ``figN.png`` and ``figN.json`` (the measured
numbers its claims need) into the output folder.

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
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402

import energymin  # noqa: E402
from energymin.physics import closed_forms  # noqa: E402
from energymin.solvers import equilibrium  # noqa: E402
from energymin.scene import load_scene, scene_to_dict, with_changes  # noqa: E402
from energymin.output.provenance import scene_hash  # noqa: E402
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
    return f", rho {rho:g}/nm^2, delta {delta:g} nm"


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
def new_figure(rows, cols, size):
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def crop_radius(shapes, frac=0.05, margin=1.4):
    """Radius beyond which none of the shapes is lifted above frac of its height."""
    reach = 0.0
    for sh in shapes:
        r, z = numpy.asarray(sh["r"]), numpy.asarray(sh["z"])
        top = numpy.max(numpy.abs(z))
        if top > 0:
            up = numpy.abs(z) > frac * top
            reach = max(reach, float(r[up].max()))
    return margin * reach if reach > 0 else 500.0


def draw_shapes(ax, shapes, labels, half=None, color_by="phi", clim=(0.0, 1.0), cmap="viridis"):
    """Mirrored profiles side by side, coloured by ``color_by``; returns the last LineCollection."""
    half = half or crop_radius(shapes)
    lc = None
    zlo, zhi = 0.0, 1.0
    for k, (sh, lab) in enumerate(zip(shapes, labels)):
        r, z = numpy.asarray(sh["r"], float), numpy.asarray(sh["z"], float)
        # keep the part of the profile inside the crop radius (up to the first exit)
        out = numpy.flatnonzero(r > half)
        n = out[0] if out.size else r.size
        r, z = r[:n], z[:n]
        c = numpy.asarray(sh.get(color_by, numpy.full(r.size, numpy.nan)), float)[:n]
        off = 2.3 * half * k
        xs = numpy.concatenate([-r[::-1], r[1:]]) + off
        zs = numpy.concatenate([z[::-1], z[1:]])
        cs = numpy.concatenate([c[::-1], c[1:]])
        zlo, zhi = min(zlo, zs.min()), max(zhi, zs.max())
        pts = numpy.stack([xs, zs], axis=1)
        segs = numpy.stack([pts[:-1], pts[1:]], axis=1)
        if numpy.isfinite(cs).all():
            lc = LineCollection(segs, cmap=cmap, linewidths=2.0)
            lc.set_array(0.5 * (cs[:-1] + cs[1:]))
            lc.set_clim(*clim)
            ax.add_collection(lc)
        else:
            ax.plot(xs, zs, "-", color="k", lw=1.5)
        ax.text(off, zhi if k == 0 else zs.max(), lab, ha="center", va="bottom", fontsize=8)
    pad = 0.12 * (zhi - zlo or 1.0)
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlim(-1.1 * half, 2.3 * half * (len(shapes) - 1) + 1.1 * half)
    ax.set_ylim(zlo - pad, zhi + 2.5 * pad)
    width = 2.3 * half * len(shapes)
    ax.set_aspect("equal" if (zhi - zlo) > 0.08 * width else "auto", adjustable="box")
    ax.set_xlabel("r (nm), profiles offset" + ("" if (zhi - zlo) > 0.08 * width else "; z exaggerated"))
    ax.set_ylabel("z (nm)")
    return lc


def timecourse(ax, res, key, label, **kw):
    t = [r["t"] for r in res["rows"]]
    y = [numpy.nan if r[key] is None else r[key] for r in res["rows"]]
    return ax.plot(t, y, label=label, **kw)


def save(fig, outdir, stem, data):
    """Write ``stem.png`` and ``stem.json`` into outdir; return their paths."""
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
    annotated with the first-overhang time and the final neck radius."""
    ylabels = list(dict.fromkeys(e[1] for e in entries))
    seen = set()
    for x, ylab, n in entries:
        o = outcome(n)
        col, mk = OUTCOME_STYLE[o]
        y = ylabels.index(ylab)
        ax.scatter([x], [y], s=140, c=col, marker=mk, label=None if o in seen else o, zorder=3)
        seen.add(o)
        t = n["first_overhang_t"]
        txt = f"t_oh={t:g}s" if t is not None else f"z={n['z_max']:.0f}nm"
        if n.get("neck_final") is not None:
            txt += f"\nneck {n['neck_final']:.0f}nm"
        ax.annotate(txt, (x, y), textcoords="offset points", xytext=(0, 10), ha="center", fontsize=7)
    if xlog:
        ax.set_xscale("log")
    ax.set_yticks(range(len(ylabels)), ylabels)
    ax.set_ylim(-0.6, len(ylabels) - 0.3)
    xs = [e[0] for e in entries]
    if xlog:
        ax.set_xlim(min(xs) / 2.5, max(xs) * 2.5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, loc="lower right")
