"""The joint calibration of the linker density rho and the Bell length delta.

    python examples/paper/calibrate_joint.py [--quick] [-o OUTDIR] [--workers N]
        [--points SPEC] [--cache DIR] [--replot JSON]

The seed states neither the linker density rho nor the Bell length delta.
This script scans both, rho from 1e-6 to 1e-3 /nm^2 (7 values, half a decade
apart) and delta from 0.1 to 5 nm (6 values, steps of about 1 nm: the Bell
factor exp(f delta / kBT) is linear in delta in its exponent), and tests every
grid point against the qualitative statements of the seed's Figs. 2-4, each
written once below as a yes/no function of the runs (``CONSTRAINTS``):

- Fig. 2, zeta = 0.001: at 10 pN and at 15 pN the linkers at the pole detach
  "almost instantly" (phi_c below 0.1 within the first 60 s); at a small
  force (2 pN) the detachment is incomplete (phi_c stays above 0.1 for 16 min);
- Fig. 4: the WT PS kinetics bud (an overhang within 16 min) at zeta = 0.01,
  0.1 and 1 (k_lin 0.05 pN/nm);
- Fig. 4: the slow kinetics leave a protrusion without an overhang at every
  zeta (0.01, 0.1, 1);
- Fig. 3, p = 5e-5 pN/nm^2: the detaching pressure rises as zeta falls and
  smaller zeta gives a smaller deformation: at zeta = 1 the linkers give way
  (phi_c below 0.1, or a bleb with no equilibrium on the patch), at
  zeta = 0.001 they hold for 16 min, and the pole height at zeta = 0.001 is
  the smaller.

The runs are the paper's base scenes (``scenes/``) with only (rho, delta),
the swept quantity and the resolution changed (``SCAN``: 60 nodes, 40 s
steps; the chosen point is rerun at the figures' 100 nodes and 20 s).  The chosen
point (``CHOSEN``, carried by all three base scenes) is picked by a rule
fixed before the scan: among the grid points where every constraint holds,
the one farthest (in grid steps) from the nearest point where one fails; ties
go to the smaller delta, then to the larger rho (towards the measured Bell
lengths and ERM densities, docs/paper.md).  Writes calibrate_joint.png (one
panel per constraint and the region where all hold) and calibrate_joint.json.

``--quick`` runs two points only, the chosen (1e-5, 5 nm) and the old
calibration's (1e-5, 0.5 nm), at the test resolution; ``--workers 2`` runs grid points in a process pool of two
(the default is one process).

``--points`` runs a subset, in the order given (comma-separated): ``all``
(the coarse and the fine grid; the default is ``all,code``), ``chosen`` (the chosen point
and its eight fine-grid neighbours), ``old-feasible`` (the points where all
eight held on the old-model map, ``OLD_FEASIBLE``, and their fine-grid
neighbours: the boundary of that region), ``code`` (the seed lab's own
values, ``CODE_POINT``), ``fine``, ``coarse``, ``cached`` (every point in
``--cache`` made by the same scenes and engine), or ``RHO:DELTA``.  On a
subset the rule is applied to the fine-grid points that were run, the others
unknown (neither holding nor failing; the JSON says ``"subset": true``).
``--cache DIR`` keeps each finished point there (one JSON per point, keyed
by the SHA-256 of its runs' scenes and of the energymin source a run depends
on, ``paperlib.engine_hash``) and reuses
it, so a scan stopped part way loses no finished point.
"""

from __future__ import annotations

import hashlib
import json
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Tuple

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

import paperlib as pl  # noqa: E402
from energymin.scene import scene_to_dict, with_changes  # noqa: E402
from energymin.output import style  # noqa: E402
from energymin.output.provenance import scene_hash  # noqa: E402

STEM = "calibrate_joint"

#: The grid: rho (1/nm^2) and delta (nm).
DENSITIES = tuple(float(f"{v:.3g}") for v in 10.0 ** numpy.linspace(-6.0, -3.0, 7))
BOND_LENGTHS = (0.1, 1.0, 2.0, 3.0, 4.0, 5.0)
#: The fine grid, 1/8 decade in rho and 0.5 nm in delta, over the band where
#: the coarse grid (at 578377a) found 7 of the 8 statements holding but no
#: point with all 8: from (1e-5, 3 nm), where only the 10 pN detachment
#: fails, to (3.16e-5, 5 nm), where only the same one fails.
FINE_DENSITIES = tuple(float(f"{1e-5 * 10 ** (k / 8):.3g}") for k in range(5))
FINE_BOND_LENGTHS = (3.0, 3.5, 4.0, 4.5, 5.0)
#: quick mode: the chosen point (all hold, also at the quick resolution) and the old one (detachment fails)
QUICK_POINTS = ((1e-5, 5.0), (1e-5, 0.5))
#: the point used by every paper scene (scenes/*.toml); the scan checks it against its rule
CHOSEN = (1e-5, 5.0)
#: the point the old-model scan's rule picked (model at 578377a), carried until this revision
OLD_CHOSEN = (1.33e-5, 4.5)
#: where all eight statements held on the old-model scan (model at 578377a:
#: edge = "frame", Bell's law in |z|, pressure on the whole patch;
#: calibrate_joint_578377a.json)
OLD_FEASIBLE = ((1.33e-5, 4.5), (1.78e-5, 5.0))
#: the seed lab's own values (armahapa/Microparticle_formation @ d51047f,
#: dyn_code.m:74,78 and bud_sage_microparticle_dyn.m:163): saturation density
#: sig0 = 1e-4 /nm^2 halved in the shape equations (rho = 5e-5 /nm^2), bond
#: length del = 1 nm (docs/paper.md, "What the seed's own code uses")
CODE_POINT = (5e-5, 1.0)

#: phi_c below this counts as detached
DETACHED = 0.1
#: "almost instantly": detached within this time (s)
INSTANT = 60.0
P_FIG3 = 5e-5

#: Resolution of the scan: 60 nodes and 40 s steps (the figures use 100 nodes
#: and 20 s).  The chosen point is rerun at the figures' resolution and its
#: verdicts compared (``chosen_at_figure_resolution`` in the JSON).
SCAN = {"mesh.nodes": 60, "time.step": 40.0}
#: The detachment runs last 60 s in 20 s steps at every resolution (the first
#: minute is all their test reads).  Once detached, a tether above
#: f0 = 3.8 pN has no equilibrium: a step may fail after that, so a failing
#: step ends the run at once (no halvings) and the iterations are capped, a
#: cost limit that cannot change a verdict already reached.
DETACH_RUN = {"linkers.zeta": 0.001, "time.duration": INSTANT, "time.step": 20.0, "time.max_halvings": 0,
              "solver.maxiter": 3000}
#: The runs made at every grid point: name -> (base scene, changes).
RUNS = {
    "force_10pN": ("force", {**DETACH_RUN, "force.value": 10.0}),
    "force_15pN": ("force", {**DETACH_RUN, "force.value": 15.0}),
    "force_2pN": ("force", {"linkers.zeta": 0.001, "force.value": 2.0}),
    "wt_0.01": ("ps", {"linkers.zeta": 0.01, "lipids.preset": "wt"}),
    "wt_0.1": ("ps", {"linkers.zeta": 0.1, "lipids.preset": "wt"}),
    "wt_1": ("ps", {"linkers.zeta": 1.0, "lipids.preset": "wt"}),
    "slow_0.01": ("ps", {"linkers.zeta": 0.01, "lipids.preset": "slow"}),
    "slow_0.1": ("ps", {"linkers.zeta": 0.1, "lipids.preset": "slow"}),
    "slow_1": ("ps", {"linkers.zeta": 1.0, "lipids.preset": "slow"}),
    "pressure_0.001": ("pressure", {"linkers.zeta": 0.001, "pressure.value": P_FIG3}),
    "pressure_1": ("pressure", {"linkers.zeta": 1.0, "pressure.value": P_FIG3}),
}


# ------------------------------------------------------------------ the constraints
def detached_within(run, t_max):
    """phi at the pole fell below DETACHED at or before t_max (s)."""
    return run["t_detached"] is not None and run["t_detached"] <= t_max + 1e-9


def holds_whole_run(run):
    """phi at the pole never fell below DETACHED and the run reached its end."""
    return run["t_detached"] is None and run["completed"]


def buds(run):
    """An overhang (psi past the vertical) within the run (a pinch-off after it counts)."""
    return run["first_overhang_t"] is not None


def no_overhang(run):
    """The run reached its end (16 min) without an overhang."""
    return run["first_overhang_t"] is None and run["completed"]


#: how a run reports a bleb that has outgrown the patch (membrane.edge = "paper":
#: above the Laplace pressure of any bleb, no equilibrium once the linkers let go)
NO_EQUILIBRIUM = "no equilibrium on this patch"


def gave_way(run):
    """The layer did not hold the load: phi_c fell below DETACHED, or the run
    stopped because the bleb has no equilibrium on the patch."""
    return run["t_detached"] is not None or NO_EQUILIBRIUM in run["stop_reason"]


def pressure_order(lo, hi):
    """Fig. 3: at zeta = 1 (hi) the linkers give way, at zeta = 0.001 (lo) they hold,
    and the low-zeta bleb is the lower one (an unbounded one is higher)."""
    higher = NO_EQUILIBRIUM in hi["stop_reason"] or lo["pole_height_end"] < hi["pole_height_end"]
    return gave_way(hi) and holds_whole_run(lo) and higher


@dataclass(frozen=True)
class Constraint:
    key: str
    figure: str
    statement: str
    runs: Tuple[str, ...]
    test: Callable


CONSTRAINTS = (
    Constraint("detach_10pN", "Fig. 2", "zeta 0.001, 10 pN: detached within 60 s", ("force_10pN",),
               lambda r: detached_within(r["force_10pN"], INSTANT)),
    Constraint("detach_15pN", "Fig. 2", "zeta 0.001, 15 pN: detached within 60 s", ("force_15pN",),
               lambda r: detached_within(r["force_15pN"], INSTANT)),
    Constraint("incomplete_2pN", "Fig. 2", "zeta 0.001, 2 pN: not detached in 16 min", ("force_2pN",),
               lambda r: holds_whole_run(r["force_2pN"])),
    Constraint("wt_bud_0.01", "Fig. 4", "WT, zeta 0.01: overhang in 16 min", ("wt_0.01",),
               lambda r: buds(r["wt_0.01"])),
    Constraint("wt_bud_0.1", "Fig. 4", "WT, zeta 0.1: overhang in 16 min", ("wt_0.1",),
               lambda r: buds(r["wt_0.1"])),
    Constraint("wt_bud_1", "Fig. 4", "WT, zeta 1: overhang in 16 min", ("wt_1",),
               lambda r: buds(r["wt_1"])),
    Constraint("slow_shallow", "Fig. 4", "slow, zeta 0.01-1: no overhang in 16 min",
               ("slow_0.01", "slow_0.1", "slow_1"),
               lambda r: all(no_overhang(r[k]) for k in ("slow_0.01", "slow_0.1", "slow_1"))),
    Constraint("pressure_zeta", "Fig. 3", "p 5e-5: zeta 1 gives way, zeta 0.001 holds, lower",
               ("pressure_0.001", "pressure_1"),
               lambda r: pressure_order(r["pressure_0.001"], r["pressure_1"])),
)


def verdicts(runs):
    """{constraint key: bool} for one grid point's runs (name -> record)."""
    return {c.key: bool(c.test(runs)) for c in CONSTRAINTS}


# ------------------------------------------------------------------ the runs
def record(res):
    """The compact numbers of one run that the constraints and the JSON need."""
    rows = res["rows"]
    t_det = next((r["t"] for r in rows if r["phi_pole"] is not None and r["phi_pole"] < DETACHED), None)
    last = rows[-1]
    return {
        "t_end": last["t"],
        "completed": res["stop_reason"] == "completed",
        "converged": res["ok"],
        "stop_reason": res["stop_reason"],
        "t_detached": t_det,
        "phi_pole_end": None if last["phi_pole"] is None else round(float(last["phi_pole"]), 5),
        "phi_pole_first_step": round(float(rows[1]["phi_pole"]), 5) if len(rows) > 1 else None,
        "pole_height_end": round(float(last["pole_height"]), 3),
        "z_max_end": round(float(last["z_max"]), 3),
        "first_overhang_t": res["first_overhang_t"],
        "neck_end": None if last["neck_radius"] is None else round(float(last["neck_radius"]), 2),
        "wall_time_s": round(res["wall_time_s"], 2),
    }


def point_scenes(point, quick, resolution=None):
    """{run name: scene} of all RUNS at one (rho, delta).

    resolution: changes applied before the runs' own (default: SCAN in full
    mode, the paperlib quick resolution in quick mode)."""
    rho, delta = point
    res_changes = {} if quick else dict(SCAN if resolution is None else resolution)
    return {name: pl.base(scene, quick, {**res_changes, "linkers.density": rho, "linkers.bond_length": delta,
                                         **changes})
            for name, (scene, changes) in RUNS.items()}


def point_key(scenes):
    """Cache key of one point: its runs' scenes and the engine source a run
    depends on (:func:`paperlib.engine_hash`: the drawing modules left out)."""
    text = json.dumps({name: scene_hash(scene_to_dict(sc)) for name, sc in sorted(scenes.items())}
                      | {"engine": pl.engine_hash()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def run_point(point, quick, resolution=None, cache=None):
    """All RUNS at one (rho, delta): {"density", "bond_length", "runs", "verdicts", "wall_time_s"}.

    resolution: as for :func:`point_scenes`.  cache: a folder; a point found
    there under the same key (:func:`point_key`) is read, not rerun, and a
    point run is written there (atomically: a finished point or none)."""
    rho, delta = point
    scenes = point_scenes(point, quick, resolution)
    path = None
    if cache is not None:
        path = Path(cache) / f"rho{rho:g}_delta{delta:g}_{point_key(scenes)}.json"
        if path.exists():
            out = json.loads(path.read_text())
            pl.log(f"rho {rho:g} delta {delta:g}: from the cache ({path.name})")
            return out
    t0 = time.perf_counter()
    runs = {name: record(pl.kinetics(sc)) for name, sc in scenes.items()}
    v = verdicts(runs)
    pl.log(f"rho {rho:g} delta {delta:g}: {sum(v.values())}/{len(v)} hold "
           f"({', '.join(k for k, ok in v.items() if not ok) or 'all'}), {time.perf_counter() - t0:.1f} s")
    out = {"density": rho, "bond_length": delta, "runs": runs, "verdicts": v, "all_hold": all(v.values()),
           "wall_time_s": round(time.perf_counter() - t0, 1)}
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".part")
        tmp.write_text(json.dumps(out, indent=1, default=pl._json_default) + "\n")
        tmp.replace(path)
    return out


def cached_points(cache, quick=False):
    """The (rho, delta) of every point in ``cache`` whose key matches today's scenes and engine."""
    found = []
    for f in sorted(Path(cache).glob("rho*_delta*_*.json")):
        d = json.loads(f.read_text())
        pt = (d["density"], d["bond_length"])
        if f.name == f"rho{pt[0]:g}_delta{pt[1]:g}_{point_key(point_scenes(pt, quick))}.json":
            found.append(pt)
    return found


def grid_points():
    """The coarse grid, then the fine grid's points not on it."""
    pts = [(r, d) for r in DENSITIES for d in BOND_LENGTHS]
    return pts + [pt for pt in ((r, d) for r in FINE_DENSITIES for d in FINE_BOND_LENGTHS) if pt not in pts]


def fine_neighbours(point):
    """The point and its (up to) eight neighbours on the fine grid."""
    i, j = FINE_DENSITIES.index(point[0]), FINE_BOND_LENGTHS.index(point[1])
    return [(FINE_DENSITIES[a], FINE_BOND_LENGTHS[b]) for a in range(max(i - 1, 0), min(i + 2, len(FINE_DENSITIES)))
            for b in range(max(j - 1, 0), min(j + 2, len(FINE_BOND_LENGTHS)))]


def select_points(spec, cache=None):
    """The points named by a ``--points`` spec, in order, each once."""
    out = []
    for item in (w.strip() for w in spec.split(",") if w.strip()):
        if item == "all":
            pts = grid_points()
        elif item == "coarse":
            pts = [(r, d) for r in DENSITIES for d in BOND_LENGTHS]
        elif item == "fine":
            pts = [(r, d) for r in FINE_DENSITIES for d in FINE_BOND_LENGTHS]
        elif item == "chosen":
            pts = [CHOSEN] + fine_neighbours(CHOSEN)
        elif item == "old-feasible":
            pts = [q for p in OLD_FEASIBLE for q in [p] + fine_neighbours(p)]
        elif item == "code":
            pts = [CODE_POINT]
        elif item == "cached":
            if cache is None:
                raise ValueError("--points cached needs --cache DIR")
            pts = cached_points(cache)
        else:
            try:
                rho, delta = (float(v) for v in item.split(":"))
            except ValueError:
                raise ValueError(f"--points: {item!r} is not all, coarse, fine, chosen, old-feasible, code, "
                                 "cached or RHO:DELTA (e.g. 1.33e-5:4.5)") from None
            if not (0 < rho <= 1 and 0 < delta <= 100):
                raise ValueError(f"--points: {item!r}: rho must be in (0, 1] /nm^2 and delta in (0, 100] nm")
            pts = [(float(f"{rho:.3g}"), delta)]
        for p in pts:
            if p not in out:
                out.append(p)
    return out


def _run_point(args):
    point, quick, cache = args
    return run_point(point, quick, cache=cache)


def scan(points, quick, workers=1, cache=None):
    """run_point over points, serially or in a process pool of ``workers``."""
    jobs = [(p, quick, cache) for p in points]
    if workers <= 1:
        return [_run_point(j) for j in jobs]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_run_point, jobs))


# ------------------------------------------------------------------ the choice
def margins(ok, known=None):
    """Distance (grid steps, Euclidean) from each point to the nearest failing point.

    ok : (n_rho, n_delta) bool.  Points beyond the grid are not known, so the
    grid's border is not a boundary; a grid where nothing fails gives inf.
    known : (n_rho, n_delta) bool, optional; points not run (False) neither
    hold nor fail (default: all known).
    """
    known = numpy.ones(ok.shape, bool) if known is None else known
    bad = numpy.argwhere(known & ~ok)
    idx = numpy.indices(ok.shape).reshape(2, -1).T
    if bad.size == 0:
        return numpy.full(ok.shape, numpy.inf)
    d = numpy.sqrt(((idx[:, None, :] - bad[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    return d.reshape(ok.shape)


def pick(densities, bond_lengths, ok, known=None):
    """The rule: the all-hold point farthest from a failing one; ties to the
    smaller delta, then the larger rho.  Returns ((rho, delta), margin) or (None, None).
    known: as for :func:`margins`; only known points are candidates."""
    known = numpy.ones(ok.shape, bool) if known is None else known
    m = margins(ok, known)
    cand = [(-m[i, j], bond_lengths[j], -densities[i], i, j) for i in range(len(densities))
            for j in range(len(bond_lengths)) if ok[i, j] and known[i, j]]
    if not cand:
        return None, None
    _, _, _, i, j = min(cand)
    return (densities[i], bond_lengths[j]), float(m[i, j])


# ------------------------------------------------------------------ the map
def _edges(densities, bond_lengths):
    lr = numpy.log10(densities)
    half = 0.5 * (lr[1] - lr[0]) if len(lr) > 1 else 0.25
    xe = 10.0 ** numpy.concatenate([lr - half, [lr[-1] + half]])
    bl = numpy.asarray(bond_lengths, float)
    mid = 0.5 * (bl[1:] + bl[:-1]) if bl.size > 1 else numpy.array([])
    ye = numpy.concatenate([[bl[0] - (mid[0] - bl[0] if bl.size > 1 else 0.5)], mid,
                            [bl[-1] + (bl[-1] - mid[-1] if bl.size > 1 else 0.5)]])
    return xe, ye


def _layer(a, by, densities, bond_lengths, key, **kw):
    grid = numpy.full((len(bond_lengths), len(densities)), numpy.nan)
    for i, rho in enumerate(densities):
        for j, d in enumerate(bond_lengths):
            p = by.get((rho, d))
            if p is not None:
                grid[j, i] = float(p["all_hold"] if key == "all" else p["verdicts"][key])
    xe, ye = _edges(densities, bond_lengths)
    a.pcolormesh(xe, ye, numpy.ma.masked_invalid(grid), cmap="RdYlGn", vmin=0, vmax=1, **kw)


#: the old-model scan (model at 578377a), kept beside the new one
OLD_SCAN = pl.DEFAULT_OUT / "calibrate_joint_578377a.json"


#: How a constraint's statement reads on the figure: symbols with units, not
#: the JSON's plain words (which stay as they are, for the readers of the data).
_DISPLAY = ((re.compile(r"(?<![\\\w])zeta (\S+)"), r"$\\zeta$ = \1"),
            (re.compile(r"\bp (\S+):"), r"$p$ = \1 pN/nm$^2$:"),
            (re.compile(r"(?<![\\\w])zeta\b"), r"$\\zeta$"))


def display(statement):
    """A constraint's statement with its symbols in mathtext ("zeta 0.01" -> "$\\zeta$ = 0.01")."""
    for pattern, repl in _DISPLAY:
        statement = pattern.sub(repl, statement)
    return statement


def draw(points, densities, bond_lengths, chosen, quick, fine=None, old=None):
    """One panel per constraint and one for all; the fine grid drawn over the coarse one.

    old: the points of the old-model scan (same layout); if given, two more
    panels: all hold on the old model, and how many verdicts differ per point.
    The markers' legend sits in the panel slot left free, outside the data."""
    by = {(p["density"], p["bond_length"]): p for p in points}
    panels = [(c.key, f"{c.figure}: {display(c.statement)}", by) for c in CONSTRAINTS] + [
        ("all", f"all {len(CONSTRAINTS)} hold (number: how many hold)", by)]
    if old:
        old_by = {(p["density"], p["bond_length"]): p for p in old}
        panels.append(("all", "old model (578377a): all hold (number: how many)", old_by))
        diff = {}
        for pt, p in by.items():
            if pt in old_by:
                n = sum(p["verdicts"][k] != old_by[pt]["verdicts"][k] for k in p["verdicts"])
                diff[pt] = {"all_hold": n == 0, "verdicts": {"all": n == 0}, "n_changed": n}
        panels.append(("all", "verdicts changed from the old model (number: how many)", diff))
    ncol = 4 if old else 3
    nrow = -(-(len(panels) + 1) // ncol)  # one slot left for the legend
    fig, ax = pl.new_figure(nrow, ncol, (4.5 * ncol, 3.7 * nrow))
    for k, (key, title, data) in enumerate(panels):
        a = ax[k // ncol, k % ncol]
        _layer(a, data, densities, bond_lengths, key, edgecolors="w", linewidth=0.8)
        if fine is not None:
            _layer(a, data, fine[0], fine[1], key, edgecolors="0.3", linewidth=0.3)
        if key == "all":  # how many of the statements hold (or changed), per point
            fine_pts = set() if fine is None else {(r, d) for r in fine[0] for d in fine[1]}
            coarse_pts = {(r, d) for r in densities for d in bond_lengths}
            for (rho, d), p in data.items():
                small = (rho, d) in fine_pts
                n = p["n_changed"] if "n_changed" in p else sum(p["verdicts"].values())
                if small or (rho, d) in coarse_pts:
                    a.text(rho, d, str(n), ha="center", va="center", fontsize=5 if small else 8, color="k")
                else:  # off the grid (the seed code's point): beside its marker
                    a.text(rho * 1.25, d, f"{n}", ha="left", va="center", fontsize=8, color="k")
        a.set_xscale("log")
        a.xaxis.set_minor_formatter(NullFormatter())  # decades only (a narrow quick map labels every minor tick)
        a.set_title(title, fontsize=style.TITLE_SIZE - 1)
        a.set_xlabel(style.label("linkers.density"))
        a.set_ylabel(style.label("linkers.bond_length"))
        a.plot([1e-5], [0.5], "kx", ms=9, mew=2, label="old calibration (1e-5, 0.5)")
        a.plot([CODE_POINT[0]], [CODE_POINT[1]], "k^", ms=8, mfc="none", mew=1.5,
               label=f"seed's code ({CODE_POINT[0]:g}, {CODE_POINT[1]:g})")
        if chosen is not None:
            a.plot([chosen[0]], [chosen[1]], "k*", ms=14, mfc="gold", label=f"chosen ({chosen[0]:g}, {chosen[1]:g})")
        if chosen != OLD_CHOSEN:
            a.plot([OLD_CHOSEN[0]], [OLD_CHOSEN[1]], "k*", ms=11, mfc="none", mew=1.2,
                   label=f"old-model pick ({OLD_CHOSEN[0]:g}, {OLD_CHOSEN[1]:g})")
    spare = [ax[k // ncol, k % ncol] for k in range(len(panels), ax.size)]
    for a in spare:
        a.set_axis_off()
    handles, labels = ax[0, 0].get_legend_handles_labels()
    where = spare[0]
    where.legend(handles, labels, loc="center", fontsize=style.NOTE_SIZE + 1,
                 title=f"{style.label('linkers.density')}, {style.label('linkers.bond_length')}",
                 title_fontsize=style.NOTE_SIZE + 1)
    where.text(0.5, 0.12, "green: the seed's statement holds\nred: it fails\nblank: not run",
               transform=where.transAxes, ha="center", va="top", fontsize=style.NOTE_SIZE + 1)
    fig.suptitle(f"Joint calibration of the linker density {style.symbol('linkers.density')} and the Bell length "
                 f"{style.symbol('linkers.bond_length')} against the seed's statements"
                 f"{' [quick]' if quick else ''}")
    return fig


def replot(json_path, output):
    """Redraw calibrate_joint.png from a saved calibrate_joint.json, without solving.

    Parameters
    ----------
    json_path : path
        A ``calibrate_joint.json`` written by :func:`main`.
    output : path
        Folder for the PNG (the JSON is not rewritten).

    Returns
    -------
    Path of the PNG.
    """
    data = json.loads(Path(json_path).read_text())
    old = None
    if data.get("old_model_scan"):
        old_path = pl.HERE.parents[1] / data["old_model_scan"]
        if old_path.exists():
            old = json.loads(old_path.read_text())["points"]
    fine = None
    if data.get("fine_densities"):
        fine = (tuple(data["fine_densities"]), tuple(data["fine_bond_lengths"]))
    chosen = tuple(data["chosen"]) if data.get("chosen") else None
    fig = draw(data["points"], tuple(data["densities"]), tuple(data["bond_lengths"]), chosen,
               data["quick"], fine=fine, old=old)
    pl.DRAWN[STEM] = fig
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    png = out / f"{STEM}.png"
    fig.savefig(png, dpi=110)
    return png


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.strip().split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="two points at the test resolution")
    ap.add_argument("-o", "--output", default=str(pl.DEFAULT_OUT))
    ap.add_argument("--workers", type=int, default=1, choices=(1, 2),
                    help="grid points run in parallel (at most 2 on this machine)")
    ap.add_argument("--points", default="all,code",
                    help="comma-separated: all, coarse, fine, chosen, old-feasible, code, cached, RHO:DELTA")
    ap.add_argument("--cache", default=None, help="folder that keeps each finished point (reused if unchanged)")
    ap.add_argument("--replot", default=None, metavar="JSON",
                    help="redraw the PNG from a saved calibrate_joint.json into -o, without solving")
    args = ap.parse_args(argv)
    if args.replot:
        pl.log(f"wrote {replot(args.replot, args.output)}")
        return json.loads(Path(args.replot).read_text())
    q = args.quick
    data = pl.header(args, STEM)
    if q:
        densities = tuple(sorted({p[0] for p in QUICK_POINTS}))
        bond_lengths = tuple(sorted({p[1] for p in QUICK_POINTS}))
        points = list(QUICK_POINTS)
    else:
        densities, bond_lengths = DENSITIES, BOND_LENGTHS
        try:
            points = select_points(args.points, args.cache)
        except ValueError as e:
            ap.error(str(e))
    subset = not q and not set(grid_points()) <= set(points)
    if not q:
        data["command"] += f" --points {args.points}"
    t0 = time.perf_counter()
    results = scan(points, q, args.workers, args.cache)
    data["wall_time_s"] = round(time.perf_counter() - t0, 1)
    data["workers"] = args.workers
    data["points_spec"] = None if q else args.points
    data["subset"] = subset
    data["densities"], data["bond_lengths"] = densities, bond_lengths
    data["constraints"] = [{"key": c.key, "figure": c.figure, "statement": c.statement, "runs": c.runs}
                           for c in CONSTRAINTS]
    data["thresholds"] = {"detached_phi": DETACHED, "instant_s": INSTANT, "pressure": P_FIG3}
    data["resolution"] = "quick (paperlib.QUICK)" if q else SCAN
    data["scenes"] = {name: scene_to_dict(sc) for name, sc in point_scenes(CHOSEN, q).items()}
    data["points"] = results
    by = {(p["density"], p["bond_length"]): p for p in results}
    data["all_hold"] = [[p["density"], p["bond_length"]] for p in results if p["all_hold"]]
    data["most_holding"] = max(sum(p["verdicts"].values()) for p in results)
    rule, margin, grid_used = None, None, None
    if not q:
        # the fine grid first, then the coarse one; where no point satisfies all
        # the statements, the points satisfying the most of them stand in.
        # Points not run are unknown (neither holding nor failing).
        need = len(CONSTRAINTS) if data["all_hold"] else data["most_holding"]
        for name, dens, bls in (("fine", FINE_DENSITIES, FINE_BOND_LENGTHS), ("coarse", densities, bond_lengths)):
            known = numpy.array([[(r, d) in by for d in bls] for r in dens])
            ok = numpy.array([[(r, d) in by and sum(by[(r, d)]["verdicts"].values()) >= need for d in bls]
                              for r in dens])
            rule, margin = pick(dens, bls, ok, known)
            if rule is not None:
                grid_used = name
                break
        data["fine_densities"], data["fine_bond_lengths"] = FINE_DENSITIES, FINE_BOND_LENGTHS
    data["rule_pick"] = rule
    data["rule_margin_grid_steps"] = margin
    data["rule_grid"] = grid_used
    data["chosen"] = CHOSEN
    data["chosen_is_rule_pick"] = None if q else (rule is not None and tuple(rule) == CHOSEN)
    if not q and not data["chosen_is_rule_pick"]:
        pl.log(f"WARNING: the rule picks {rule}, the scenes carry {CHOSEN}")
    if not q and CHOSEN in by:
        # the chosen point again at the figures' resolution (paperlib.FULL: 100 nodes, 20 s)
        fine = run_point(CHOSEN, False, resolution=pl.FULL, cache=args.cache)
        data["chosen_at_figure_resolution"] = fine
        data["chosen_verdicts_agree"] = fine["verdicts"] == by[CHOSEN]["verdicts"]
    old = None
    if not q and OLD_SCAN.exists():
        old = json.loads(OLD_SCAN.read_text())["points"]
        old_by = {(p["density"], p["bond_length"]): p for p in old}
        data["old_model_scan"] = str(OLD_SCAN.relative_to(pl.HERE.parents[1]))
        data["verdicts_changed"] = [
            {"density": pt[0], "bond_length": pt[1],
             "changed": {k: [old_by[pt]["verdicts"][k], v] for k, v in p["verdicts"].items()
                         if v != old_by[pt]["verdicts"][k]}}
            for pt, p in by.items() if pt in old_by]
    fig = draw(results, densities, bond_lengths, CHOSEN, q,
               fine=None if q else (FINE_DENSITIES, FINE_BOND_LENGTHS), old=old)
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    d = main()
    for p in d["points"]:
        fails = [k for k, v in p["verdicts"].items() if not v]
        print(f"rho {p['density']:<8g} delta {p['bond_length']:<4g} {'ALL' if p['all_hold'] else '   '} "
              f"fails: {', '.join(fails) or '-'}  ({p['wall_time_s']} s)")
    print("rule pick:", d["rule_pick"], "margin", d["rule_margin_grid_steps"], "grid steps; chosen", d["chosen"],
          "; wall", d["wall_time_s"], "s")
