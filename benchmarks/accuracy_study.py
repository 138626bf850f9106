"""The speed-accuracy study behind docs/accuracy.md.

    python benchmarks/accuracy_study.py [--quick] [-o DIR] [--figures DIR]
    python benchmarks/accuracy_study.py --replot docs/figures/accuracy/rows.json

Two runs of :func:`energymin.verify.bench.run_bench`:

1. *resolution*: every reference problem at 50-800 nodes with the default
   solver and with ``solver.gtol = 1e-4`` (5 repeats): error against nodes
   (orders of convergence) and against time (the Pareto front);
2. *settings*: the solving problems at 100 and 400 nodes with L-BFGS
   history 5/10/20/40, uniform instead of adaptive nodes, the diagonal
   preconditioner, and the trust-region Newton-Krylov method (3 repeats).

Writes DIR/resolution.md, DIR/settings.md (the bench tables) and
DIR/summary.md (orders, Pareto fronts, the cheapest setting for 1% and 0.1%
per problem) under ``-o DIR`` (default ``accuracy_study``), and the data of
every run, FIG/rows.json, with the two figures drawn from it,
FIG/resolution.png (:func:`plot_resolution`) and FIG/settings.png
(:func:`plot_settings`), under ``--figures FIG`` (default
docs/figures/accuracy for a full run, the ``-o`` folder for ``--quick``, so
that a smoke run never replaces the documented figures).

``--replot FIG/rows.json`` redraws the two figures from the data, next to
it (or under ``--figures``), without solving anything: a change to a figure
never needs the study to be rerun.
"""

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

import numpy

from energymin.output import style
from energymin.verify import bench
from energymin.verify.reference_problems import DEFAULT_PROBLEMS
from energymin.verify.timing import format_header, machine_facts

RESOLUTION_NODES = (50, 100, 200, 400, 800)
SETTINGS_NODES = (100, 400)
SETTINGS = (
    {},
    {"solver.history": 5},
    {"solver.history": 10},
    {"solver.history": 40},
    {"mesh.distribution": "uniform"},
    {"solver.precondition": "diagonal"},
    {"solver.method": "trust-krylov"},
)
SOLVING = ("tether", "small_force", "confined_force", "bleb", "bud")


def worst_error(row):
    return max(abs(e) for e in row["errors"].values())


def order(rows):
    """Least-squares order of |error| against nodes, per quantity."""
    out = {}
    for q in rows[0]["errors"]:
        n = numpy.array([r["nodes"] for r in rows], float)
        e = numpy.array([abs(r["errors"][q]) for r in rows])
        ok = e > 0
        out[q] = float(-numpy.polyfit(numpy.log(n[ok]), numpy.log(e[ok]), 1)[0]) if ok.sum() >= 2 else math.nan
    return out


def pareto(rows):
    """Rows not beaten on both median time and worst error, fastest first."""
    rows = sorted(rows, key=lambda r: r["median_s"])
    front, best = [], math.inf
    for r in rows:
        if worst_error(r) < best:
            front.append(r)
            best = worst_error(r)
    return front


def cheapest(rows, target):
    ok = [r for r in rows if r["converged"] and worst_error(r) < target]
    return min(ok, key=lambda r: r["median_s"]) if ok else None


def summary(res_rows, set_rows):
    out = ["## Orders of convergence (default solver, least squares over the node counts)", ""]
    out.append("| problem | quantity | order | errors at " + ", ".join(map(str, RESOLUTION_NODES)) + " nodes |")
    out.append("|---|---|---:|---|")
    for (name, label), rs in bench._groups(res_rows).items():
        if label != "default":
            continue
        for q, p in order(rs).items():
            errs = ", ".join(f"{100 * r['errors'][q]:+.3f}%" for r in rs)
            out.append(f"| {name} | {q} | {p:.2f} | {errs} |")
    out += ["", "## Pareto front of worst error against median time (all runs of both studies)", ""]
    out.append("| problem | nodes | settings | median (s) | worst error |")
    out.append("|---|---:|---|---:|---:|")
    allrows = res_rows + set_rows
    for name in dict.fromkeys(r["problem"] for r in allrows):
        for r in pareto([r for r in allrows if r["problem"] == name and r["converged"]]):
            out.append(f"| {name} | {r['nodes']} | {r['label']} | {r['median_s']:.3f} | {100 * worst_error(r):.3f}% |")
    out += ["", "## Cheapest run within 1% and 0.1% (all runs)", ""]
    out.append("| problem | target | nodes | settings | median (s) | worst error |")
    out.append("|---|---|---:|---|---:|---:|")
    for name in dict.fromkeys(r["problem"] for r in allrows):
        for target in (0.01, 0.001):
            r = cheapest([r for r in allrows if r["problem"] == name], target)
            if r is None:
                out.append(f"| {name} | {100 * target:g}% | - | not reached | - | - |")
            else:
                out.append(f"| {name} | {100 * target:g}% | {r['nodes']} | {r['label']} | {r['median_s']:.3f} | "
                           f"{100 * worst_error(r):.3f}% |")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------
# The data file and the two figures
# ---------------------------------------------------------------------------

#: Where a full run writes rows.json and the figures (the repository's docs).
FIGURES_DIR = Path(__file__).resolve().parents[1] / "docs" / "figures" / "accuracy"

#: One colour per reference problem, the same in every panel (matplotlib's
#: "tab10" cycle, in the order of :data:`DEFAULT_PROBLEMS`).
PROBLEM_COLOURS = {name: f"C{i}" for i, name in enumerate(DEFAULT_PROBLEMS)}
#: One marker per measured quantity (no problem measures two of one kind).
QUANTITY_MARKERS = {"tube_radius": "o", "pole_force": "s", "pole_height": "^", "energy": "D"}
#: Legend words of the quantities: symbol and unit from energymin.output.style.
QUANTITY_LABELS = {
    "tube_radius": r"tube radius $R_\mathrm{tube}$ (nm)",
    "pole_force": r"pole force $f$ (pN)",
    "pole_height": "pole height " + style.label("pole_height"),
    "energy": "energy " + style.label("energy"),
}
#: Resolution figure: the two solver settings, told apart by line and fill.
RESOLUTION_LOOKS = {
    "default": dict(ls="-", fillstyle="full", text=r"default ($g_\mathrm{tol} = 10^{-6}$): solid, filled"),
    "gtol=0.0001": dict(ls="--", fillstyle="none", text=r"$g_\mathrm{tol} = 10^{-4}$: dashed, open"),
}
#: Settings figure: one colour and one marker per setting (no two alike).
SETTING_LOOKS = {
    "default": ("C0", "o", "default (history 40, adaptive nodes,\nGauss-Newton preconditioner, L-BFGS)"),
    "history=5": ("C1", "s", "L-BFGS history 5"),
    "history=10": ("C2", "^", "L-BFGS history 10"),
    "history=20": ("C8", "P", "L-BFGS history 20"),
    "history=40": ("C3", "v", "L-BFGS history 40 (as the default)"),
    "distribution=uniform": ("C4", "D", "uniform nodes"),
    "precondition=diagonal": ("C5", "X", "diagonal preconditioner"),
    "method=trust-krylov": ("C6", "*", "trust-region Newton-Krylov"),
}
#: |errors| below this are rounding (the cylinder's exact energy): not drawn on a log axis.
ROUNDING = 1e-12
TARGETS = ((0.01, "1%"), (0.001, "0.1%"))


def _quantity_label(q):
    return QUANTITY_LABELS.get(q, q)


def _problem_look(name):
    return PROBLEM_COLOURS.get(name, "k")


def _setting_look(label, k):
    if label in SETTING_LOOKS:
        return SETTING_LOOKS[label]
    spare = "h8p<>d"  # settings not in the table (a changed study): still distinct
    return (f"C{(7 + k) % 10}", spare[k % len(spare)], label)


def _log_axes(ax, x_ticks=None):
    """The one treatment of every log-log panel: decades labelled, minor ticks bare, a light grid."""
    from matplotlib.ticker import LogLocator, NullFormatter  # lazy: matplotlib only when a figure is drawn

    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(base=10, numticks=12))
        axis.set_minor_locator(LogLocator(base=10, subs=numpy.arange(2, 10), numticks=12))
        axis.set_minor_formatter(NullFormatter())
    if x_ticks is not None:
        ax.set_xticks(x_ticks, [str(n) for n in x_ticks])
    ax.grid(True, which="major", lw=0.4, color="0.85")
    ax.tick_params(labelsize=style.NOTE_SIZE + 1)


def _targets(ax, note=True):
    for value, text in TARGETS:
        ax.axhline(value, **style.MARK)
        if note:
            ax.annotate(text, (1.0, value), xycoords=("axes fraction", "data"), xytext=(-3, 2),
                        textcoords="offset points", ha="right", va="bottom", fontsize=style.NOTE_SIZE, color="0.35")


def _abs_errors(rs, q):
    e = numpy.array([abs(r["errors"][q]) for r in rs], float)
    return numpy.where(e > ROUNDING, e, numpy.nan)


ERROR_LABEL = r"relative error $|q/q_\mathrm{ref} - 1|$"
WORST_LABEL = r"worst relative error $\max_q |q/q_\mathrm{ref} - 1|$"
NODES_LABEL = r"nodes $N$"
TIME_LABEL = r"median wall time $t$ (s)"


def provenance(facts):
    """One line of a figure: when and at which code the data were measured, and the load then.

    Parameters
    ----------
    facts : dict or None
        :func:`energymin.verify.timing.machine_facts` of the run (rows.json's ``"facts"``).

    Returns
    -------
    str
        Empty when nothing is known.
    """
    if not facts:
        return ""
    parts = []
    if "date" in facts:
        parts.append(f"run {facts['date']}")
    if "energymin" in facts:
        parts.append(f"energymin {facts['energymin']}")
    start = facts.get("load average (1, 5, 15 min) at start")
    end = facts.get("load average (1, 5, 15 min) at end")
    if start or end:
        parts.append(f"load average (1, 5, 15 min) {start or '?'} at the start, {end or '?'} at the end: "
                     "wall times include that load")
    return "; ".join(parts)


def plot_resolution(rows, note=""):
    """The resolution study: error against nodes and time, iterations, evaluations.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`energymin.verify.bench.run_bench` (the study's
        "resolution" runs: every problem, several node counts, the settings
        ``{}`` and ``{"solver.gtol": 1e-4}``).
    note : str
        A line under the panels (:func:`provenance`).

    Returns
    -------
    matplotlib.figure.Figure
        Four log-log panels and one legend outside them. Colour: problem;
        marker: quantity; solid line and filled marker: default settings,
        dashed and open: gtol 1e-4; the iteration and evaluation lines
        carry the marker "." (so no two series look alike). Errors
        below :data:`ROUNDING` (exact to rounding) are left out and named in
        the legend; the time panel shows only problems that solve.
    """
    from matplotlib.lines import Line2D  # lazy: matplotlib only when a figure is drawn

    fig = style.new_figure(13.0, 8.0)
    (ax_n, ax_t), (ax_i, ax_e) = fig.subplots(2, 2, sharey="row")
    node_counts = sorted({r["nodes"] for r in rows})
    groups = bench._groups(rows)
    looks = dict(RESOLUTION_LOOKS)
    hidden, not_solving = [], []
    for k, ((name, label), rs) in enumerate(groups.items()):
        if label not in looks:  # a setting the table does not know: a line style of its own
            looks[label] = dict(ls=(0, (1, 1 + k)), fillstyle="left", text=label)
        look = looks[label]
        colour = _problem_look(name)
        solves = any(r["iterations"] for r in rs)
        nodes = [r["nodes"] for r in rs]
        for q in rs[0]["errors"]:
            err = _abs_errors(rs, q)
            kw = dict(color=colour, marker=QUANTITY_MARKERS.get(q, "o"), ls=look["ls"], fillstyle=look["fillstyle"],
                      markersize=5, lw=1.2, gid=f"{name}|{q}|{label}")
            if numpy.isnan(err).all():
                worst = max(abs(r["errors"][q]) for r in rs)
                hidden.append(f"{name} {q}: exact to rounding (|error| <= {worst:.0e})")
                continue
            ax_n.plot(nodes, err, **kw)
            if solves:
                ax_t.plot([r["median_s"] for r in rs], err, **kw)
        if solves:
            # marker "." (not a quantity's): no iteration line looks like an error line
            kw = dict(color=colour, marker=".", markersize=8, ls=look["ls"], fillstyle=look["fillstyle"], lw=1.2,
                      gid=f"{name}|runs|{label}")
            ax_i.plot(nodes, [max(r["iterations"], 1) for r in rs], **kw)
            ax_e.plot(nodes, [max(r["evaluations"], 1) for r in rs], **kw)
        elif name not in not_solving:
            not_solving.append(name)
    for ax in (ax_n, ax_i, ax_e):
        _log_axes(ax, node_counts)
        ax.set_xlabel(NODES_LABEL)
    _log_axes(ax_t)
    ax_t.set_xlabel(TIME_LABEL)
    ax_n.set_ylabel(ERROR_LABEL)
    ax_i.set_ylabel("minimiser iterations (all stages)")
    ax_e.set_ylabel("energy and gradient evaluations")
    ax_e.yaxis.set_tick_params(labelleft=True)
    _targets(ax_n)
    _targets(ax_t)
    ax_n.set_ylim(top=max(ax_n.get_ylim()[1], 3 * TARGETS[0][0]))  # room for the "1%" note
    ax_t.yaxis.set_tick_params(labelleft=True)
    ax_n.set_title("(a) error against nodes", fontsize=style.TITLE_SIZE)
    ax_t.set_title("(b) error against median wall time of a fresh solve", fontsize=style.TITLE_SIZE)
    ax_i.set_title("(c) minimiser iterations", fontsize=style.TITLE_SIZE)
    ax_e.set_title("(d) energy evaluations", fontsize=style.TITLE_SIZE)
    notes = hidden + ([f"{', '.join(not_solving)}: no solve, not in (b)-(d)"] if not_solving else [])

    handles = [Line2D([], [], ls="none", label="colour: problem")]
    for name in dict.fromkeys(r["problem"] for r in rows):
        handles.append(Line2D([], [], color=_problem_look(name), lw=4, label=name.replace("_", " ")))
    quantities = list(dict.fromkeys(q for r in rows for q in r["errors"]))
    handles.append(Line2D([], [], ls="none", label="marker: quantity"))
    for q in quantities:
        handles.append(Line2D([], [], color="0.3", ls="none", marker=QUANTITY_MARKERS.get(q, "o"),
                              label=_quantity_label(q)))
    handles.append(Line2D([], [], ls="none", label="line: settings"))
    for label in dict.fromkeys(r.get("label", "default") for r in rows):
        look = looks[label]
        handles.append(Line2D([], [], color="0.3", ls=look["ls"], marker="o", fillstyle=look["fillstyle"],
                              label=look["text"]))
    handles.append(Line2D([], [], **style.MARK, label="1% and 0.1%"))
    if notes:
        handles.append(Line2D([], [], ls="none", label="not drawn"))
        handles += [Line2D([], [], ls="none", label=text) for text in notes]
    legend = fig.legend(handles=handles, loc="outside right upper", fontsize=style.NOTE_SIZE + 1, frameon=False,
                        handlelength=2.6)
    for text in legend.get_texts():
        if text.get_text().endswith((": problem", ": quantity", ": settings")) or text.get_text() == "not drawn":
            text.set_fontweight("bold")
    if note:
        fig.supxlabel(note, fontsize=style.NOTE_SIZE, color="0.35")
    return fig


def plot_settings(rows, note=""):
    """The settings study: per problem, worst error against time and iterations against nodes.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`energymin.verify.bench.run_bench` for the solving
        problems with several settings at a few node counts.
    note : str
        A line under the title (:func:`provenance`).

    Returns
    -------
    matplotlib.figure.Figure
        One column per problem, two log-log rows: the worst relative error
        against median wall time (each line joins the node counts, fewest
        first), and minimiser iterations against nodes. Colour and marker:
        the setting (:data:`SETTING_LOOKS`, no two alike); one legend below
        the panels. Axes of a row share their limits. A run that did not
        converge is ringed in red.
    """
    from matplotlib.lines import Line2D  # lazy: matplotlib only when a figure is drawn

    problems = list(dict.fromkeys(r["problem"] for r in rows))
    labels = list(dict.fromkeys(r.get("label", "default") for r in rows))
    looks = {label: _setting_look(label, k) for k, label in enumerate(labels)}
    node_counts = sorted({r["nodes"] for r in rows})
    ncol = len(problems)
    width = max(3.0 * ncol, 6.0)
    fig = style.new_figure(width, 6.4)
    axes = numpy.asarray(fig.subplots(2, ncol, sharey="row", sharex="row", squeeze=False))
    failed = False
    for j, name in enumerate(problems):
        ax_t, ax_i = axes[0, j], axes[1, j]
        for label in labels:
            rs = sorted((r for r in rows if r["problem"] == name and r.get("label", "default") == label),
                        key=lambda r: r["nodes"])
            if not rs:
                continue
            colour, marker, _ = looks[label]
            kw = dict(color=colour, marker=marker, markersize=6, lw=1.0, gid=f"{name}|{label}")
            worst = numpy.array([worst_error(r) for r in rs])
            worst = numpy.where(worst > ROUNDING, worst, numpy.nan)
            ax_t.plot([r["median_s"] for r in rs], worst, **kw)
            ax_i.plot([r["nodes"] for r in rs], [max(r["iterations"], 1) for r in rs], **kw)
            if label == labels[0] and len(rs) > 1:  # which end of a line is which grid
                for r, w in zip(rs, worst):
                    ax_t.annotate(f"{r['nodes']}", (r["median_s"], w), xytext=(4, 4), textcoords="offset points",
                                  fontsize=style.NOTE_SIZE, color=colour)
            bad = [r for r in rs if not r["converged"]]
            if bad:
                failed = True
                ax_t.plot([r["median_s"] for r in bad], [worst_error(r) for r in bad], ls="none", marker="o",
                          markersize=12, fillstyle="none", color="red", gid="not converged")
        _log_axes(ax_t)
        _log_axes(ax_i, node_counts)
        _targets(ax_t, note=(j == ncol - 1))
        ax_t.set_title(name.replace("_", " "), fontsize=style.TITLE_SIZE)
        ax_t.set_xlabel(TIME_LABEL)
        ax_i.set_xlabel(NODES_LABEL)
    worst = [worst_error(r) for r in rows if worst_error(r) > ROUNDING]
    if worst:  # one range for the shared error axes: every point and both targets inside
        axes[0, 0].set_ylim(0.5 * min(worst + [TARGETS[-1][0]]), 2.0 * max(worst + [TARGETS[0][0]]))
    axes[0, 0].set_ylabel("worst relative error\n" + r"$\max_q |q/q_\mathrm{ref} - 1|$")
    axes[1, 0].set_ylabel("minimiser iterations")
    handles = [Line2D([], [], color=c, marker=m, lw=1.0, markersize=6, label=text) for c, m, text in looks.values()]
    if failed:
        handles.append(Line2D([], [], ls="none", marker="o", markersize=12, fillstyle="none", color="red",
                              label="did not converge"))
    handles.append(Line2D([], [], **style.MARK, label="1% and 0.1%"))
    fig.legend(handles=handles, loc="outside lower center", ncol=max(1, min(len(handles), int(width / 2.8))), fontsize=style.NOTE_SIZE + 1,
               frameon=False)
    fig.suptitle("Solver settings at " + " and ".join(map(str, node_counts)) + " nodes: each line joins a "
                 "setting's runs (node counts written by the first setting's points)" + (f"\n{note}" if note else ""),
                 fontsize=style.TITLE_SIZE)
    return fig


def _write_atomic(path, write):
    """Call ``write(temporary path)`` and move the result onto ``path``: never a half-written file."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as an ordinary new file (mkstemp's are private)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def write_figures(data, folder):
    """Draw both figures from ``data`` (the content of rows.json) into ``folder``.

    Both are drawn before either is written, so a failure leaves the old
    figures as they were. Returns the two paths.
    """
    folder = Path(folder)
    note = provenance(data.get("facts"))
    figs = {"resolution.png": plot_resolution(data["resolution"], note),
            "settings.png": plot_settings(data["settings"], note)}
    for fig in figs.values():
        fig.canvas.draw()  # lay out (constrained layout) now: errors surface before any file is touched
    return [_write_atomic(folder / name, lambda tmp, f=fig: f.savefig(tmp, dpi=style.DPI, format="png"))
            for name, fig in figs.items()]


def load_rows(path):
    """Read the study's rows.json.

    Returns
    -------
    dict
        ``"resolution"`` and ``"settings"`` (lists of rows), and
        ``"command"`` and ``"facts"`` when the file records them.

    Raises
    ------
    SystemExit
        The file is missing, not JSON, or lacks the two lists of rows (the
        message names the file and what is missing).
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise SystemExit(f"--replot: {path}: no such file (a rows.json written by this study)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SystemExit(f"--replot: {path}: not a readable JSON file ({exc})") from None
    if not isinstance(data, dict):
        raise SystemExit(f"--replot: {path}: expected an object with keys 'resolution' and 'settings'")
    for key in ("resolution", "settings"):
        rows = data.get(key)
        if not isinstance(rows, list) or not rows:
            raise SystemExit(f"--replot: {path}: key '{key}' missing or empty (a non-empty list of bench rows)")
        need = ("problem", "nodes", "median_s", "iterations", "evaluations", "converged", "errors")
        for i, r in enumerate(rows):
            missing = [k for k in need if not isinstance(r, dict) or k not in r]
            if missing:
                raise SystemExit(f"--replot: {path}: {key}[{i}] lacks {', '.join(missing)}")
    return data


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="two node counts, one repeat (a smoke run)")
    ap.add_argument("-o", "--output", default="accuracy_study", help="folder of the tables (default accuracy_study)")
    ap.add_argument("--figures", default=None,
                    help="folder of rows.json and the figures (default docs/figures/accuracy; with --quick, "
                         "the -o folder; with --replot, the folder of its rows.json)")
    ap.add_argument("--replot", metavar="ROWS_JSON", default=None,
                    help="redraw resolution.png and settings.png from a rows.json of this study; no solving")
    args = ap.parse_args(argv)
    if args.replot is not None:
        if args.quick:
            ap.error("--replot draws from saved data; --quick does not apply")
        data = load_rows(args.replot)
        folder = Path(args.figures) if args.figures else Path(args.replot).parent
        folder.mkdir(parents=True, exist_ok=True)
        for path in write_figures(data, folder):
            print(path)
        return
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    figures = Path(args.figures) if args.figures else (out if args.quick else FIGURES_DIR)
    figures.mkdir(parents=True, exist_ok=True)
    res_nodes = (50, 100) if args.quick else RESOLUTION_NODES
    set_nodes = (60,) if args.quick else SETTINGS_NODES
    repeats = 1 if args.quick else 5
    ref_nodes = 200 if args.quick else bench.DEFAULT_REFERENCE_NODES
    facts = machine_facts()
    res = bench.run_bench(DEFAULT_PROBLEMS, res_nodes, repeats, ref_nodes,
                          settings=({}, {"solver.gtol": 1e-4}))
    settings = SETTINGS[:2] + SETTINGS[-1:] if args.quick else SETTINGS
    sets = bench.run_bench(SOLVING, set_nodes, max(1, repeats - 2), ref_nodes, settings=settings)
    try:
        facts["load average (1, 5, 15 min) at end"] = "%.2f, %.2f, %.2f" % os.getloadavg()
    except OSError:  # pragma: no cover
        pass
    command = ("python benchmarks/accuracy_study.py" + (" --quick" if args.quick else "") + f" -o {args.output}"
               + (f" --figures {args.figures}" if args.figures else ""))
    data = {"command": command, "facts": facts, "resolution": res, "settings": sets}
    # the data first: a figure that fails to draw must not cost the runs
    _write_atomic(figures / "rows.json",
                  lambda tmp: Path(tmp).write_text(json.dumps(data, indent=1, default=str) + "\n"))
    (out / "resolution.md").write_text(format_header(facts, command) + "\n" + bench.format_table(res))
    (out / "settings.md").write_text(format_header(facts, command) + "\n" + bench.format_table(sets))
    (out / "summary.md").write_text(summary(res, sets))
    write_figures(data, figures)
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
