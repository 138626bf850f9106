"""Benchmark: wall time, iterations and error of reference problems against node count.

    energymin bench [--problems tether,bleb,small_force] [--nodes 50,100,200,400,800]
                    [--repeats 5] [--reference-nodes 1600] [--plot FILE.png]
                    [--markdown FILE.md]

Each reference problem is a function returning a :class:`~energymin.scene.Scene`
at a given node count, plus the quantities measured on its equilibrium and
what they are compared with:

* :func:`tether` - a tether held at a pole height of 3000 nm
  (examples/tether/tether.toml). Tube radius (:func:`tube_radius`) against
  R0 = sqrt(kappa/(4 lambda)) and the holding force against
  f0 = 2 pi sqrt(kappa lambda).
* :func:`small_force` - the same membrane under a point force of 0.05 pN
  (F/f0 = 0.004, the linear regime). Pole height against the clamped-disc
  closed form :func:`energymin.physics.closed_forms.point_force_height_disc` at the
  solved edge radius.
* :func:`bleb` - a pressure bleb with linkers at their steady state
  (examples/bleb/bleb.toml). No closed form: pole height and total energy
  against a reference solved at ``reference_nodes`` (1600 by default) with
  a tighter solver tolerance (``reference_gtol``, 1e-8), Richardson-
  extrapolated from N/4, N/2, N when their convergence is clean (see
  :func:`reference_values`; the table says which).

:func:`run_bench` times ``repeats`` fresh solves of the same scene
(``time.perf_counter`` around :func:`energymin.solvers.equilibrium.solve`) and
returns one row (a dict) per problem and node count; :func:`format_table`
makes a markdown table of them, :func:`machine_facts` records the machine,
and :func:`plot_bench` draws error against nodes and against time.
Errors are relative and signed: value / reference - 1.
"""

import hashlib
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path

import autograd
import numpy
import scipy

from energymin import __version__
from energymin.physics import closed_forms
from energymin.physics.profile import angles_from_points, build_profile
from energymin.solvers.equilibrium import solve
from energymin.scene import scene_from_dict, with_changes

__all__ = [
    "tether",
    "bleb",
    "small_force",
    "confined_force",
    "bud",
    "sphere",
    "cylinder",
    "Evaluated",
    "tube_radius",
    "BenchProblem",
    "settings_label",
    "DEFAULT_PROBLEMS",
    "PROBLEMS",
    "run_bench",
    "reference_values",
    "machine_facts",
    "format_header",
    "format_table",
    "scaling",
    "plot_bench",
    "report",
    "DEFAULT_NODES",
    "DEFAULT_REPEATS",
    "DEFAULT_REFERENCE_NODES",
    "DEFAULT_REFERENCE_GTOL",
    "ROW_KEYS",
]

DEFAULT_NODES = (50, 100, 200, 400, 800)
DEFAULT_REPEATS = 5
DEFAULT_REFERENCE_NODES = 1600
#: Solver tolerance of the fine reference solves (the timed runs use the
#: scene's default, 1e-6): at 1e-6 the bleb's pole height scatters by about
#: 1e-4 relative between 200 and 1600 nodes, as much as the discretisation.
DEFAULT_REFERENCE_GTOL = 1e-8
#: The accuracy the issue's target asks for (1%).
TARGET_ERROR = 0.01
#: Keys every row of :func:`run_bench` has.
ROW_KEYS = (
    "problem",
    "nodes",
    "repeats",
    "median_s",
    "min_s",
    "times_s",
    "cpu_median_s",
    "iterations",
    "evaluations",
    "converged",
    "scaled_gradient",
    "message",
    "values",
    "reference",
    "reference_kind",
    "errors",
    "stages",
    "load_1min",
)

# ---------------------------------------------------------------------------
# Reference problems
# ---------------------------------------------------------------------------

#: The tether membrane (examples/tether/tether.toml): about 90 kBT at 0.01 pN/nm.
TETHER_KAPPA = 370.26
TETHER_TENSION = 0.01
TETHER_AREA = 4.0e7
TETHER_HEIGHT = 3000.0
#: The small point force, pN (F/f0 = 0.004).
SMALL_FORCE = 0.05


def tether(nodes=200):
    """The tether of examples/tether/tether.toml at ``nodes`` nodes.

    kappa 370.26 pN nm, tension 0.01 pN/nm, area 4e7 nm^2, pole held at
    3000 nm. Closed forms: R0 = 96.21 nm, f0 = 12.09 pN.
    """
    return scene_from_dict(
        {
            "name": "tether",
            "membrane": {"kappa": TETHER_KAPPA, "tension": TETHER_TENSION, "area": TETHER_AREA},
            "mesh": {"nodes": int(nodes)},
            "pole": {"height": TETHER_HEIGHT},
        },
        source="energymin.verify.bench.tether",
    )


def bleb(nodes=200):
    """The pressure bleb of examples/bleb/bleb.toml at ``nodes`` nodes.

    kappa 90 kBT, tension 0.001 pN/nm, area 4e6 nm^2, pressure 5e-5 pN/nm^2,
    linkers (k_lin 0.1 pN/nm, rho 1e-6 /nm^2, delta 0.5 nm, zeta 0.01) at
    their steady state; the frame edge condition, as in the example (under
    the seed's lambda(S) = lambda0 this layer does not hold the bleb).
    """
    return scene_from_dict(
        {
            "name": "bleb",
            "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6, "edge": "frame"},
            "mesh": {"nodes": int(nodes)},
            "pressure": {"value": 5.0e-5},
            "linkers": {"stiffness": 0.1, "density": 1.0e-6, "bond_length": 0.5, "zeta": 0.01},
        },
        source="energymin.verify.bench.bleb",
    )


def small_force(nodes=200):
    """A point force of 0.05 pN on the tether membrane, no linkers.

    kappa 370.26 pN nm, tension 0.01 pN/nm, area 4e7 nm^2 (flat radius
    3568 nm, 26 bending-tension lengths). F/f0 = 0.004: linear response.
    """
    return scene_from_dict(
        {
            "name": "small_force",
            "membrane": {"kappa": TETHER_KAPPA, "tension": TETHER_TENSION, "area": TETHER_AREA},
            "mesh": {"nodes": int(nodes)},
            "force": {"value": SMALL_FORCE},
        },
        source="energymin.verify.bench.small_force",
    )


#: The linker confinement of :func:`confined_force`: k = rho phi k_lin with
#: bond length 0, so phi = 1/(1 + zeta) everywhere (the scene defaults rho
#: 4e-4 /nm^2, zeta 0.01; k_lin 0.1 pN/nm).
CONFINED_LINKERS = {"stiffness": 0.1, "bond_length": 0.0}


def confined_force(nodes=200):
    """The small force of :func:`small_force` on a membrane held by linkers.

    Bond length 0: the linkers do not unbind, phi = 1/(1 + zeta) uniformly,
    a uniform confinement k = rho phi k_lin = 3.96e-5 pN/nm^3 (confinement
    length (kappa/2k)^(1/4) = 55 nm). Closed form on an infinite membrane:
    :func:`energymin.physics.closed_forms.point_force_height_confined`.
    """
    return scene_from_dict(
        {
            "name": "confined_force",
            "membrane": {"kappa": TETHER_KAPPA, "tension": TETHER_TENSION, "area": TETHER_AREA},
            "mesh": {"nodes": int(nodes)},
            "force": {"value": SMALL_FORCE},
            "linkers": dict(CONFINED_LINKERS),
        },
        source="energymin.verify.bench.confined_force",
    )


def bud(nodes=200):
    """The coat bud of examples/bud/bud.toml at ``nodes`` nodes.

    kappa 90 kBT, tension 0.001 pN/nm, area 4e7 nm^2, C = 0.013 1/nm on a
    coat of 50265 nm^2: a bud with an overhang and an open neck.
    """
    return scene_from_dict(
        {
            "name": "bud",
            "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
            "mesh": {"nodes": int(nodes)},
            "curvature": {"value": 0.013, "area": 50265.0},
        },
        source="energymin.verify.bench.bud",
    )


#: Radius of the sphere and cylinder of the discretisation problems, nm.
SHAPE_RADIUS = 100.0


class Evaluated:
    """What a discretisation-only problem returns in place of an Equilibrium.

    Attributes
    ----------
    energy : float
        The discrete energy of the exact shape, pN nm.
    converged : bool
        Always True (nothing is solved).
    iterations, evaluations : int
        0 and 1.
    """

    def __init__(self, energy):
        self.energy = float(energy)
        self.converged = True
        self.iterations = 0
        self.evaluations = 1
        self.scaled_gradient = 0.0
        self.message = "energy of the exact shape (no minimisation)"
        self.stages = []


def sphere(nodes=200):
    """A closed sphere of radius 100 nm sampled at ``nodes`` nodes uniform in
    the polar angle; its discrete bending energy against 4 pi kappa.

    Returns a callable that evaluates it (a discretisation problem: no
    minimisation).
    """

    def evaluate():
        t = numpy.linspace(0.0, numpy.pi, int(nodes))
        r, z = SHAPE_RADIUS * numpy.sin(t), SHAPE_RADIUS * numpy.cos(t)
        r[0] = r[-1] = 0.0
        psi, lengths = angles_from_points(r, z)
        p = build_profile(psi, lengths, closed=True, psi_end=-numpy.pi)
        return Evaluated(TETHER_KAPPA * numpy.sum(p.H**2 * p.cell_area))

    return evaluate


def cylinder(nodes=200):
    """A tube of radius 100 nm and length 1000 nm capped by a hemisphere,
    ``nodes`` nodes split evenly; the discrete bending energy of the tube
    nodes against kappa pi L / (2 R). Exact to rounding by construction
    (c1 = 0, c2 = 1/R on the tube): a check, not a convergence study.
    """

    def evaluate():
        n_cap = max(2, int(nodes) // 2)
        n_tube = max(2, int(nodes) - n_cap - 1)
        t = numpy.linspace(0.0, numpy.pi / 2, n_cap + 1)
        r_cap, z_cap = SHAPE_RADIUS * numpy.sin(t), SHAPE_RADIUS * numpy.cos(t)
        r_cap[-1] = SHAPE_RADIUS
        z_tube = -numpy.linspace(0.0, 1000.0, n_tube + 1)[1:]
        r = numpy.concatenate([r_cap, numpy.full(n_tube, SHAPE_RADIUS)])
        z = numpy.concatenate([z_cap, z_tube])
        psi, lengths = angles_from_points(r, z)
        p = build_profile(psi, lengths, psi_end=-numpy.pi / 2)
        tube = numpy.arange(n_cap + 1, p.r.size - 1)
        ev = Evaluated(TETHER_KAPPA * numpy.sum(p.H[tube] ** 2 * p.cell_area[tube]))
        ev.tube_length = float(numpy.sum(p.cell_length[tube]))
        return ev

    return evaluate


def tube_radius(eq):
    """Median radius of the straight part of a tether, nm.

    The straight part is where the node tangent is within 0.01 rad of
    vertical (|psi + pi/2| < 0.01); it excludes the bulge below the cap and
    the neck above the base, both of which decay over a few tube radii.
    examples/tether/tether.py uses it too. NaN when no node is that straight.
    """
    p = eq.profile
    straight = numpy.abs(numpy.asarray(p.psi_node) + 0.5 * numpy.pi) < 0.01
    if not numpy.any(straight):
        return float("nan")
    return float(numpy.median(numpy.asarray(p.r)[straight]))


def _tether_measure(eq):
    return {"tube_radius": tube_radius(eq), "pole_force": float(eq.pole_force)}


def _tether_exact(scene, eq):
    m = scene.membrane
    return {
        "tube_radius": float(closed_forms.tether_radius(m.kappa, m.tension)),
        "pole_force": float(closed_forms.tether_force(m.kappa, m.tension)),
    }


def _small_force_measure(eq):
    return {"pole_height": eq.pole_height}


def _small_force_exact(scene, eq):
    m = scene.membrane
    r_edge = float(eq.profile.r[-1])
    return {"pole_height": closed_forms.point_force_height_disc(scene.force.value, m.kappa, m.tension, r_edge)}


def _confined_exact(scene, eq):
    m, lk = scene.membrane, scene.linkers
    k = lk.density * lk.stiffness / (1.0 + lk.zeta)
    return {"pole_height": float(closed_forms.point_force_height_confined(scene.force.value, m.kappa, m.tension, k))}


def _energy_measure(ev):
    return {"energy": ev.energy}


def _sphere_exact(scene, ev):
    return {"energy": float(closed_forms.sphere_bending_energy(TETHER_KAPPA))}


def _cylinder_exact(scene, ev):
    return {"energy": float(closed_forms.cylinder_bending_energy(TETHER_KAPPA, SHAPE_RADIUS, ev.tube_length))}


def _bleb_measure(eq):
    return {"pole_height": eq.pole_height, "energy": float(eq.energy["total"])}


@dataclass(frozen=True)
class BenchProblem:
    """A reference problem: its scene, what is measured and against what.

    Attributes
    ----------
    name : str
    scene : callable
        ``scene(nodes) -> Scene``.
    measure : callable
        ``measure(eq) -> dict`` of the measured quantities.
    exact : callable or None
        ``exact(scene, eq) -> dict`` of closed-form values with the same
        keys; None: the reference is a fine solution (:func:`reference_values`).
    labels : dict
        Quantity -> "label (unit)" for the table.
    reference_kind : str
        How the reference is obtained, for the table (closed-form problems).
    solves : bool
        False for a discretisation problem: ``scene(nodes)`` then returns a
        callable that evaluates the discrete energy of an exact shape
        (an :class:`Evaluated`), and solver settings do not apply.
    """

    name: str
    scene: object
    measure: object
    exact: object = None
    labels: dict = field(default_factory=dict)
    reference_kind: str = ""
    solves: bool = True


PROBLEMS = {
    "tether": BenchProblem(
        "tether",
        tether,
        _tether_measure,
        _tether_exact,
        {"tube_radius": "tube radius (nm)", "pole_force": "pole force (pN)"},
        "closed form: R0 = sqrt(kappa/(4 lambda)), f0 = 2 pi sqrt(kappa lambda)",
    ),
    "bleb": BenchProblem(
        "bleb",
        bleb,
        _bleb_measure,
        None,
        {"pole_height": "pole height (nm)", "energy": "total energy (pN nm)"},
    ),
    "small_force": BenchProblem(
        "small_force",
        small_force,
        _small_force_measure,
        _small_force_exact,
        {"pole_height": "pole height (nm)"},
        "closed form: linear clamped disc (closed_forms.point_force_height_disc) at the solved edge radius",
    ),
    "confined_force": BenchProblem(
        "confined_force",
        confined_force,
        _small_force_measure,
        _confined_exact,
        {"pole_height": "pole height (nm)"},
        "closed form: linear response of an infinite confined membrane (closed_forms.point_force_height_confined)",
    ),
    "bud": BenchProblem(
        "bud",
        bud,
        _bleb_measure,
        None,
        {"pole_height": "pole height (nm)", "energy": "total energy (pN nm)"},
    ),
    "sphere": BenchProblem(
        "sphere",
        sphere,
        _energy_measure,
        _sphere_exact,
        {"energy": "bending energy (pN nm)"},
        "closed form: 4 pi kappa",
        solves=False,
    ),
    "cylinder": BenchProblem(
        "cylinder",
        cylinder,
        _energy_measure,
        _cylinder_exact,
        {"energy": "tube bending energy (pN nm)"},
        "closed form: kappa pi L / (2 R)",
        solves=False,
    ),
}

#: Problems run by default (all of them).
DEFAULT_PROBLEMS = tuple(PROBLEMS)


def _problem(p):
    if isinstance(p, BenchProblem):
        return p
    try:
        return PROBLEMS[p]
    except KeyError:
        raise ValueError(f"unknown bench problem {p!r}; known: {', '.join(PROBLEMS)}") from None


# ---------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------


def _stderr(msg):
    print(msg, file=sys.stderr, flush=True)


def _load1():
    try:
        return float(os.getloadavg()[0])
    except OSError:  # pragma: no cover
        return float("nan")


def settings_label(settings):
    """A short label of solver settings: ``"gtol=1e-4, history=10"`` or ``"default"``."""
    if not settings:
        return "default"
    return ", ".join(f"{k.split('.')[-1]}={v:g}" if isinstance(v, float) else f"{k.split('.')[-1]}={v}"
                     for k, v in settings.items())


def _timed_solves(problem, nodes, repeats, settings=None):
    scene = problem.scene(nodes)
    if problem.solves and settings:
        scene = with_changes(scene, dict(settings))
    run = scene if not problem.solves else (lambda: solve(scene))
    times, cpu, eqs = [], [], []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        eq = run()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        eqs.append(eq)
    return (scene if problem.solves else None), times, cpu, eqs


def reference_values(values_by_nodes, finest):
    """Reference values of a problem without a closed form.

    Parameters
    ----------
    values_by_nodes : dict
        nodes -> dict of quantity values; must hold ``finest`` and may hold
        ``finest // 2`` and ``finest // 4``.
    finest : int

    Returns
    -------
    reference, kinds : dict, dict
        Per quantity: the reference value and how it was obtained. With the
        three levels N/4, N/2, N present and *clean* convergence (the two
        differences of one sign, shrinking by a factor 2 to 32, i.e. an
        observed order p = log2(d1/d2) in [1, 5]), the Richardson value
        q_N + d2 / (2^p - 1); otherwise the N-node value itself.
    """
    fine = values_by_nodes[finest]
    levels = [finest // 4, finest // 2, finest]
    ref, kinds = {}, {}
    for q, v in fine.items():
        ref[q], kinds[q] = v, f"{finest}-node solution"
        if all(n in values_by_nodes for n in levels):
            a, b, c = (values_by_nodes[n][q] for n in levels)
            d1, d2 = b - a, c - b
            if d2 != 0 and d1 * d2 > 0 and 2.0 <= d1 / d2 <= 32.0:
                p = math.log2(d1 / d2)
                ref[q] = c + d2 / (2.0**p - 1.0)
                kinds[q] = f"Richardson from {levels[0]}/{levels[1]}/{levels[2]} nodes (observed order {p:.2f})"
            else:
                kinds[q] += (
                    f" (convergence not clean: differences {d1:+.3g}, {d2:+.3g} "
                    f"from {levels[0]}->{levels[1]}->{levels[2]} nodes; no extrapolation)"
                )
    return ref, kinds


def run_bench(
    problems=DEFAULT_PROBLEMS,
    nodes=DEFAULT_NODES,
    repeats=DEFAULT_REPEATS,
    reference_nodes=DEFAULT_REFERENCE_NODES,
    progress=_stderr,
    reference_gtol=DEFAULT_REFERENCE_GTOL,
    settings=({},),
):
    """Time the reference problems at each node count.

    Parameters
    ----------
    problems : sequence of str or BenchProblem
        Names in :data:`PROBLEMS` (or problems).
    nodes : sequence of int
    repeats : int
        Fresh solves of the same scene per node count (no warm start).
    reference_nodes : int
        Node count N of the fine reference of problems without a closed
        form; N/4 and N/2 are solved too, for the Richardson check
        (:func:`reference_values`). Each once, not in the rows' times.
    reference_gtol : float or None
        ``solver.gtol`` of the reference solves (None: the scene's own).
    progress : callable or None
        Called with one line per solve batch (default: stderr).
    settings : sequence of dict
        Solver settings to compare, each a dict of dotted scene changes
        (``{"solver.gtol": 1e-4, "mesh.distribution": "uniform"}``; ``{}``
        the defaults). Every problem that solves is run at every node count
        with each; discretisation problems once. The reference of a problem
        without a closed form is solved once, with the defaults.

    Returns
    -------
    list of dict
        One row per problem and node count, keys :data:`ROW_KEYS`:
        ``median_s``, ``min_s`` and ``times_s`` the wall times, s, and
        ``cpu_median_s`` the median process CPU time (less sensitive to
        other load on the machine);
        ``iterations``, ``evaluations`` (L-BFGS, all stages and loops, of
        the last repeat; ``iterations_varied`` is added if they differed);
        ``converged`` true only if every repeat converged; ``values``,
        ``reference`` and ``errors`` (value / reference - 1) per quantity;
        ``reference_kind`` per quantity; ``reference_info`` (for fine
        references) the reference solve's nodes, time and convergence;
        ``stages`` the coarse-to-fine stages of the last repeat;
        ``load_1min`` the 1-minute load average before the batch;
        ``settings`` (dict) and ``label`` (:func:`settings_label`).
    """
    say = progress or (lambda msg: None)
    repeats = int(repeats)
    if repeats < 1:
        raise ValueError("repeats must be >= 1")
    nodes = [int(n) for n in nodes]
    rows = []
    for prob in (_problem(p) for p in problems):
        prob_rows = []
        for setting, n in ((st, n) for st in (settings if prob.solves else ({},)) for n in nodes):
            load = _load1()
            scene, times, cpu, eqs = _timed_solves(prob, n, repeats, setting)
            eq = eqs[-1]
            values = prob.measure(eq)
            row = {
                "problem": prob.name,
                "settings": dict(setting),
                "label": settings_label(setting),
                "nodes": n,
                "repeats": repeats,
                "median_s": float(statistics.median(times)),
                "min_s": float(min(times)),
                "times_s": [float(t) for t in times],
                "cpu_median_s": float(statistics.median(cpu)),
                "iterations": int(eq.iterations),
                "evaluations": int(eq.evaluations),
                "converged": all(e.converged for e in eqs),
                "scaled_gradient": float(eq.scaled_gradient),
                "message": eq.message,
                "stages": [dict(st) for st in eq.stages],
                "load_1min": load,
                "values": values,
            }
            its = sorted({e.iterations for e in eqs})
            if len(its) > 1:
                row["iterations_varied"] = its
            if prob.exact is not None:
                row["reference"] = prob.exact(scene, eq)
                row["reference_kind"] = {q: prob.reference_kind for q in values}
            prob_rows.append(row)
            say(
                f"bench {prob.name:12s} {row['label']:24s} {n:5d} nodes: median {row['median_s']:.3f} s "
                f"(min {row['min_s']:.3f}), {row['iterations']} iterations, "
                f"converged {row['converged']}"
            )
        if prob.exact is None:
            info, ref_values = [], {}
            for n in (reference_nodes // 4, reference_nodes // 2, reference_nodes):
                scene = prob.scene(n)
                if reference_gtol is not None:
                    scene = with_changes(scene, {"solver.gtol": reference_gtol})
                say(f"bench {prob.name:12s} {n:5d} nodes: reference solve (gtol {scene.solver.gtol:g})")
                t0 = time.perf_counter()
                eq = solve(scene)
                wall = time.perf_counter() - t0
                ref_values[n] = prob.measure(eq)
                info.append(
                    {
                        "nodes": n,
                        "gtol": scene.solver.gtol,
                        "wall_time_s": wall,
                        "iterations": int(eq.iterations),
                        "converged": bool(eq.converged),
                        "values": ref_values[n],
                    }
                )
                if not eq.converged:
                    say(f"bench {prob.name}: reference at {n} nodes did NOT converge: {eq.message}")
            ref, kinds = reference_values(ref_values, reference_nodes)
            if reference_gtol is not None:
                kinds = {q: k + f", solver.gtol {reference_gtol:g}" for q, k in kinds.items()}
            for row in prob_rows:
                row["reference"] = dict(ref)
                row["reference_kind"] = dict(kinds)
                row["reference_info"] = info
        for row in prob_rows:
            row["errors"] = {
                q: (v / row["reference"][q] - 1.0 if row["reference"][q] != 0 else float("nan"))
                for q, v in row["values"].items()
            }
        rows.extend(prob_rows)
    return rows


# ---------------------------------------------------------------------------
# Machine facts
# ---------------------------------------------------------------------------


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _blas():
    try:
        cfg = numpy.show_config(mode="dicts")
        deps = cfg.get("Build Dependencies", {})
        out = []
        for key in ("blas", "lapack"):
            d = deps.get(key, {})
            if d:
                out.append(f"{key}: {d.get('name', '?')} {d.get('version', '')}".strip())
        return "; ".join(out) or "unknown"
    except Exception:
        return "unknown"


def _threadpools():
    try:
        import threadpoolctl  # lazy: an optional speed-up; bench runs without it
    except ImportError:
        return "threadpoolctl not installed"
    info = threadpoolctl.threadpool_info()
    return "; ".join(
        f"{d.get('internal_api', '?')} {d.get('version', '')} ({d.get('num_threads', '?')} threads)" for d in info
    ) or "no thread pools"


def _code_state():
    """git HEAD, the package files that differ from it, and a hash of the package sources."""

    pkg = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for f in sorted(pkg.rglob("*.py")):
        digest.update(f.relative_to(pkg).as_posix().encode())
        digest.update(f.read_bytes())
    text = f"sources sha256 {digest.hexdigest()[:12]}"
    try:
        def git(*a):
            return subprocess.run(
                ["git", *a], cwd=pkg, capture_output=True, text=True, timeout=10, check=True
            ).stdout

        head = git("rev-parse", "--short", "HEAD").strip()
        dirty = [line[3:] for line in git("status", "--porcelain", "--", ".").splitlines() if line.strip()]
        text = f"git {head}" + (f", uncommitted: {', '.join(dirty)}" if dirty else ", clean") + "; " + text
    except Exception:
        pass
    return text


def machine_facts():
    """What the timings depend on: CPUs, load, library versions, thread settings.

    Returns
    -------
    dict of str -> str
    """

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        affinity = os.cpu_count()
    try:
        autograd_version = version("autograd")
    except Exception:  # pragma: no cover
        autograd_version = getattr(autograd, "__version__", "?")
    try:
        load = "%.2f, %.2f, %.2f" % os.getloadavg()
    except OSError:  # pragma: no cover
        load = "?"
    env = ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

    return {
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "energymin": f"{__version__} ({_code_state()})",
        "cpu": _cpu_model(),
        "cpus (nproc)": f"{affinity} usable of {os.cpu_count()}",
        "load average (1, 5, 15 min) at start": load,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "autograd": autograd_version,
        "BLAS": _blas(),
        "thread pools": _threadpools(),
        "environment": ", ".join(f"{k}={os.environ[k]}" for k in env if k in os.environ) or "none of " + ", ".join(env),
    }


def format_header(facts, command=None):
    """Markdown bullet list of the machine facts (and the command)."""
    lines = []
    if command:
        lines += ["Command:", "", f"    {command}", ""]
    lines += [f"- {k}: {v}" for k, v in facts.items()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------
# Tables, scaling, plot
# ---------------------------------------------------------------------------


def _fit_exponent(x, y):
    x, y = numpy.asarray(x, float), numpy.asarray(y, float)
    ok = (x > 0) & (y > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(numpy.polyfit(numpy.log(x[ok]), numpy.log(y[ok]), 1)[0])


def scaling(rows):
    """Per problem, the exponents a of median time ~ N^a and iterations ~ N^b.

    Also ``cpu_exponent``, the same for the median CPU time.

    Least-squares fit in log-log over all node counts of the rows.

    Returns
    -------
    dict
        (problem, settings label) -> {"time_exponent": a, "iteration_exponent": b}.
    """
    out = {}
    for key, rs in _groups(rows).items():
        n = [r["nodes"] for r in rs]
        out[key] = {
            "time_exponent": _fit_exponent(n, [r["median_s"] for r in rs]),
            "cpu_exponent": _fit_exponent(n, [r["cpu_median_s"] for r in rs]),
            "iteration_exponent": _fit_exponent(n, [r["iterations"] for r in rs]),
        }
    return out


def _groups(rows):
    """Rows grouped by (problem, settings label), in order of appearance."""
    out = {}
    for r in rows:
        out.setdefault((r["problem"], r.get("label", "default")), []).append(r)
    return out


def _label(name, q):
    prob = PROBLEMS.get(name)
    if prob is not None and q in prob.labels:
        return prob.labels[q]
    return q


def format_table(rows, target=TARGET_ERROR):
    """Markdown: one table per problem, one line per (problem, nodes) run.

    Columns: nodes, median and min wall time, median CPU time, iterations, evaluations,
    converged, the 1-minute load average before the batch, then each
    quantity's value and signed relative error. Under
    each table: the reference, the time and iteration exponents and, per
    quantity, the first node count within ``target`` and its median time.
    """
    out = []
    fits = scaling(rows)
    for (name, label), rs in _groups(rows).items():
        qs = list(rs[0]["values"])
        head = ["nodes", "median (s)", "min (s)", "CPU median (s)", "iterations", "evaluations", "converged", "load"]
        for q in qs:
            head += [_label(name, q), f"error {q}"]
        title = name if label == "default" else f"{name}, {label}"
        out.append(f"### {title} ({rs[0]['repeats']} repeats)")
        out.append("")
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "|".join("---:" for _ in head) + "|")
        for r in rs:
            cells = [
                str(r["nodes"]),
                f"{r['median_s']:.3f}",
                f"{r['min_s']:.3f}",
                f"{r['cpu_median_s']:.3f}",
                str(r["iterations"]) + (" (varied)" if "iterations_varied" in r else ""),
                str(r["evaluations"]),
                "yes" if r["converged"] else "**NO**",
                f"{r.get('load_1min', float('nan')):.2f}",
            ]
            for q in qs:
                cells += [f"{r['values'][q]:.7g}", f"{100 * r['errors'][q]:+.3f}%"]
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
        ref = rs[0]["reference"]
        kinds = rs[0]["reference_kind"]
        for q in qs:
            out.append(f"- reference {_label(name, q)} = {ref[q]:.8g}: {kinds[q]}")
        for info in rs[0].get("reference_info", []):
            vals = ", ".join(f"{k} {v:.8g}" for k, v in info["values"].items())
            out.append(
                f"- reference solve at {info['nodes']} nodes (gtol {info['gtol']:g}): {info['wall_time_s']:.2f} s, "
                f"{info['iterations']} iterations, converged {'yes' if info['converged'] else '**NO**'}; {vals}"
            )
        f = fits[(name, label)]
        out.append(
            f"- fit over {rs[0]['nodes']}-{rs[-1]['nodes']} nodes: median time ~ N^{f['time_exponent']:.2f} "
            f"(CPU ~ N^{f['cpu_exponent']:.2f}), "
            f"iterations ~ N^{f['iteration_exponent']:.2f}"
        )
        for q in qs:
            within = [r for r in rs if abs(r["errors"][q]) < target]
            if within:
                w = within[0]
                out.append(
                    f"- {_label(name, q)} within {100 * target:g}% from {w['nodes']} nodes: "
                    f"median {w['median_s']:.3f} s (min {w['min_s']:.3f} s)"
                )
            else:
                out.append(f"- {_label(name, q)}: not within {100 * target:g}% at any node count run")
        bad = [r for r in rs if not r["converged"]]
        for r in bad:
            out.append(f"- **not converged at {r['nodes']} nodes**: {r['message']}")
        out.append("")
    return "\n".join(out)


def plot_bench(rows, path):
    """Log-log panels as PNG: |error| against nodes and against median wall
    time, iterations and energy evaluations against nodes.

    One line per problem, quantity and settings. Drawn on a
    :class:`matplotlib.figure.Figure` with an Agg canvas (no pyplot).
    Returns the path written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: matplotlib only when a figure is drawn (start-up time)
    from matplotlib.figure import Figure  # lazy: matplotlib only when a figure is drawn (start-up time)
    from matplotlib.ticker import NullFormatter  # lazy: matplotlib only when a figure is drawn (start-up time)

    fig = Figure(figsize=(12, 9), layout="constrained")
    FigureCanvasAgg(fig)
    (ax_n, ax_t), (ax_i, ax_e) = fig.subplots(2, 2)
    markers = "osd^v<>phX*"
    k = 0
    for (name, label), rs in _groups(rows).items():
        tag = name if label == "default" else f"{name} [{label}]"
        nodes = [r["nodes"] for r in rs]
        for q in rs[0]["values"]:
            err = numpy.array([abs(r["errors"][q]) for r in rs])
            err = numpy.where(err > 0, err, numpy.nan)
            style = dict(marker=markers[k % len(markers)], label=f"{tag}: {q}")
            ax_n.loglog(nodes, err, **style)
            ax_t.loglog([r["median_s"] for r in rs], err, **style)
            k += 1
        if any(r["iterations"] for r in rs):
            ax_i.loglog(nodes, [max(r["iterations"], 1) for r in rs], marker="o", label=tag)
            ax_e.loglog(nodes, [max(r["evaluations"], 1) for r in rs], marker="o", label=tag)
    for ax, xlabel in ((ax_n, "nodes"), (ax_t, "median wall time (s)")):
        ax.axhline(TARGET_ERROR, color="0.5", ls="--", lw=0.8)
        ax.axhline(0.1 * TARGET_ERROR, color="0.5", ls="-.", lw=0.8)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("|relative error|")
    for ax, ylabel in ((ax_i, "iterations"), (ax_e, "energy + gradient evaluations")):
        ax.set_xlabel("nodes")
        ax.set_ylabel(ylabel)
    node_counts = sorted({r["nodes"] for r in rows})
    for ax in (ax_n, ax_i, ax_e):
        ax.set_xticks(node_counts, [str(n) for n in node_counts])
        ax.xaxis.set_minor_formatter(NullFormatter())
    for ax in (ax_n, ax_t, ax_i, ax_e):
        ax.grid(True, which="both", lw=0.3)
    ax_t.axvline(0.3, color="0.5", ls=":", lw=0.8)
    ax_n.legend(fontsize="x-small", ncol=2)
    ax_i.legend(fontsize="x-small")
    ax_n.set_title("error against nodes (dashed 1%, dash-dot 0.1%)")
    ax_t.set_title("error against median wall time (dotted: 0.3 s)")
    ax_i.set_title("minimiser iterations (all stages)")
    ax_e.set_title("energy evaluations")
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def report(
    problems=DEFAULT_PROBLEMS,
    nodes=DEFAULT_NODES,
    repeats=DEFAULT_REPEATS,
    reference_nodes=DEFAULT_REFERENCE_NODES,
    command=None,
    plot=None,
    progress=_stderr,
    reference_gtol=DEFAULT_REFERENCE_GTOL,
    settings=({},),
):
    """Machine facts, the runs and the tables as one markdown text.

    The facts (with the load average) are recorded before the first solve;
    the load average after the last is appended. Returns (text, rows).
    """
    facts = machine_facts()
    rows = run_bench(problems, nodes, repeats, reference_nodes, progress, reference_gtol, settings)
    try:
        facts["load average (1, 5, 15 min) at end"] = "%.2f, %.2f, %.2f" % os.getloadavg()
    except OSError:  # pragma: no cover
        pass
    text = format_header(facts, command) + "\n" + format_table(rows)
    if plot is not None:
        text += f"\nPlot: {plot_bench(rows, plot)}\n"
    return text, rows
