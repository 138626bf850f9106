"""Benchmark: wall time, iterations and error of reference problems against node count.

    energymin bench [--problems tether,bleb,small_force] [--nodes 50,100,200,400,800]
                    [--repeats 5] [--reference-nodes 1600] [--plot FILE.png]
                    [--markdown FILE.md]

The problems and what each measures are in
:mod:`energymin.verify.reference_problems`; problems with a closed form are
compared with it, the others (bleb, bud) with a reference solved at
``reference_nodes`` (1600 by default) with a tighter solver tolerance
(``reference_gtol``, 1e-8), Richardson-extrapolated from N/4, N/2, N when
their convergence is clean (see :func:`reference_values`; the table says
which).

:func:`run_bench` times ``repeats`` fresh solves of the same scene
(:func:`energymin.verify.timing.time_calls` around
:func:`energymin.solvers.equilibrium.solve`) and returns one row (a dict) per
problem and node count; :func:`format_table` makes a markdown table of them,
:func:`plot_bench` draws error against nodes and against time, and
:func:`report` puts the machine facts
(:func:`energymin.verify.timing.machine_facts`) and the tables together.
Errors are relative and signed: value / reference - 1.
"""

import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy

from energymin.scene import with_changes
from energymin.solvers.equilibrium import solve
from energymin.verify.reference_problems import DEFAULT_PROBLEMS, PROBLEMS, as_problem
from energymin.verify.timing import format_header, load_1min, machine_facts, time_calls

__all__ = [
    "settings_label",
    "run_bench",
    "reference_values",
    "format_table",
    "scaling",
    "plot_bench",
    "report",
    "DEFAULT_NODES",
    "DEFAULT_REPEATS",
    "DEFAULT_REFERENCE_NODES",
    "DEFAULT_REFERENCE_GTOL",
    "TARGET_ERROR",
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


def _stderr(msg):
    print(msg, file=sys.stderr, flush=True)


def settings_label(settings):
    """A short label of solver settings: ``"gtol=1e-4, history=10"`` or ``"default"``."""
    if not settings:
        return "default"
    return ", ".join(f"{k.split('.')[-1]}={v:g}" if isinstance(v, float) else f"{k.split('.')[-1]}={v}"
                     for k, v in settings.items())


def _timed_solves(problem, nodes, repeats, settings=None):
    """The scene of ``problem`` at ``nodes`` (with ``settings``) and ``repeats`` timed fresh solves of it.

    Returns (scene or None for a discretisation problem, wall times, CPU times, equilibria).
    """
    scene = problem.scene(nodes)
    if problem.solves and settings:
        scene = with_changes(scene, dict(settings))
    run = scene if not problem.solves else (lambda: solve(scene))
    times, cpu, eqs = time_calls(run, repeats)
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
    for prob in (as_problem(p) for p in problems):
        prob_rows = []
        for setting, n in ((st, n) for st in (settings if prob.solves else ({},)) for n in nodes):
            load = load_1min()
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
                "hessians": int(getattr(eq, "hessians", 0)),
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


def plot_looks(rows):
    """A distinct look per plotted error series: colour per problem, marker per
    quantity, line style per settings label.

    Returns
    -------
    dict of (problem, label, quantity) -> dict of matplotlib line keywords
    """
    colours = ["C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9"]
    markers = "osD^v<>phX*"
    lines = ["-", "--", ":", "-."]
    groups = _groups(rows)
    problems = list(dict.fromkeys(name for name, _ in groups))
    labels = list(dict.fromkeys(label for _, label in groups))
    quantities = list(dict.fromkeys(q for rs in groups.values() for q in rs[0]["values"]))
    looks = {}
    for (name, label), rs in groups.items():
        for q in rs[0]["values"]:
            i, j, k = problems.index(name), quantities.index(q), labels.index(label)
            looks[(name, label, q)] = dict(
                color=colours[i % len(colours)], marker=markers[j % len(markers)],
                ls=lines[k % len(lines)], mfc="none" if k else None,
                # past 10 problems, 11 quantities or 4 settings the cycles repeat: a darker shade
                alpha=1.0 if (i < len(colours) and j < len(markers) and k < len(lines)) else 0.6,
            )
    return looks


def plot_bench(rows, path):
    """Log-log panels as PNG: |error| against nodes and against median wall
    time, iterations and energy evaluations against nodes.

    One line per problem, quantity and settings, each with its own look
    (:func:`plot_looks`: colour the problem, marker the quantity, line style
    the settings), and one legend for the figure, outside the panels. Drawn
    on a :class:`matplotlib.figure.Figure` with an Agg canvas (no pyplot).
    Returns the path written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: matplotlib only when a figure is drawn (start-up time)
    from matplotlib.figure import Figure  # lazy: matplotlib only when a figure is drawn (start-up time)
    from matplotlib.ticker import NullFormatter  # lazy: matplotlib only when a figure is drawn (start-up time)

    fig = Figure(figsize=(14, 9), layout="constrained")
    FigureCanvasAgg(fig)
    (ax_n, ax_t), (ax_i, ax_e) = fig.subplots(2, 2)
    looks = plot_looks(rows)
    for (name, label), rs in _groups(rows).items():
        tag = name if label == "default" else f"{name} [{label}]"
        nodes = [r["nodes"] for r in rs]
        for q in rs[0]["values"]:
            err = numpy.array([abs(r["errors"][q]) for r in rs])
            err = numpy.where(err > 0, err, numpy.nan)
            look = looks[(name, label, q)]
            ax_n.loglog(nodes, err, label=f"{tag}: {_label(name, q)}", **look)
            ax_t.loglog([r["median_s"] for r in rs], err, **look)
        if any(r["iterations"] for r in rs):
            look = dict(looks[(name, label, next(iter(rs[0]["values"])))], marker="o")
            ax_i.loglog(nodes, [max(r["iterations"], 1) for r in rs], **look)
            ax_e.loglog(nodes, [max(r["evaluations"], 1) for r in rs], **look)
    for ax, xlabel in ((ax_n, "nodes $N$"), (ax_t, "median wall time $t$ (s)")):
        ax.axhline(TARGET_ERROR, color="0.5", ls="--", lw=0.8)
        ax.axhline(0.1 * TARGET_ERROR, color="0.5", ls="-.", lw=0.8)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(r"relative error $|q/q_\mathrm{ref} - 1|$")
    for ax, ylabel in ((ax_i, "minimiser iterations"), (ax_e, "energy and gradient evaluations")):
        ax.set_xlabel("nodes $N$")
        ax.set_ylabel(ylabel)
    node_counts = sorted({r["nodes"] for r in rows})
    for ax in (ax_n, ax_i, ax_e):
        ax.set_xticks(node_counts, [str(n) for n in node_counts])
        ax.xaxis.set_minor_formatter(NullFormatter())
    for ax in (ax_n, ax_t, ax_i, ax_e):
        ax.grid(True, which="both", lw=0.3)
    ax_t.axvline(0.3, color="0.5", ls=":", lw=0.8)
    fig.legend(*ax_n.get_legend_handles_labels(), loc="outside right upper", fontsize="x-small",
               title="problem [settings]: quantity\n(iterations: the problem's colour)", title_fontsize="x-small")
    ax_n.set_title("(a) error against nodes (dashed 1%, dash-dot 0.1%)")
    ax_t.set_title("(b) error against median wall time (dotted: 0.3 s)")
    ax_i.set_title("(c) minimiser iterations (all stages)")
    ax_e.set_title("(d) energy evaluations")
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
