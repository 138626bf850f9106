"""The ``energymin`` command line.

    energymin run SCENE.toml [-o OUTDIR] [--nodes N | --accuracy E] [--quiet] [--resume] [--overwrite]
    energymin check SCENE.toml
    energymin plot OUTDIR [--x KEY] [--y KEY]
    energymin sweep SWEEP.toml [-o DIR] [--workers N] [--scheduler ADDRESS] [--overwrite] [--quiet]
    energymin bench [--problems P,..] [--nodes N,..] [--repeats R] [--plot PNG] [--markdown MD]
                    [--gtol G,..] [--history M,..] [--distribution D,..] [--method M,..] [--precondition P,..]
    energymin compare A B [--scene SCENE.toml] [--length-unit X] [--columns r,z] [--flip-z] [--psi-sign -1]
                          [--H-sign -1] [--order auto|pole-first|edge-first] [--tolerance T] [--plot PNG] [--json FILE]
    energymin bvp SCENE.toml [-o OUTDIR] [--nodes N] [--tol T] [--max-nodes M] [--edge paper|frame] [--overwrite] [--quiet]

Exit codes (every command; docs/reliability.md has the table): 0 done; 1 ran
but did not converge, or stopped on an event the scene did not ask for (the
message says which); 2 bad input or environment: one line on stderr naming
the file, key or option and what was wrong, and nothing written; 130
interrupted (Ctrl-C: nothing half-written, a kinetics run keeps its
checkpoint for --resume). Never a Python traceback: an unexpected exception
is one "internal error" line and exit 1. An existing output folder is
replaced only with --overwrite and only when it is an energymin folder holding
nothing else (docs/reliability.md).
"""

import argparse
import errno
import itertools
import os
import sys
from pathlib import Path

from energymin import __version__
from energymin.app import collector

EXIT_OK, EXIT_NOT_CONVERGED, EXIT_BAD_INPUT = 0, 1, 2
#: Ctrl-C (SIGINT): the shell's convention, 128 + 2.
EXIT_INTERRUPTED = 130


class UsageError(ValueError):
    """Bad input or environment found by the command line itself (exit 2).

    The message names the option or file and what is allowed.
    """


def _nearest_existing(path):
    """The path itself or its nearest ancestor that exists."""
    path = Path(os.path.abspath(path))
    while not os.path.lexists(path) and path != path.parent:
        path = path.parent
    return path


def check_output_folder(path, option="-o"):
    """Refuse, before any work, an output location that cannot be written.

    Whether an existing folder may be used or replaced is
    :func:`energymin.output.folders.check_output_dir`'s rule (applied when the command
    claims the folder); this adds what that rule does not see: a parent on
    the way that is a file, and a location that is not writable.

    Parameters
    ----------
    path : str or os.PathLike
        The output folder a command will create (or replace).
    option : str
        The option that named it, for the message.

    Raises
    ------
    UsageError
        A parent on the way is a file, or the nearest existing folder is not
        writable (read-only file system, permissions).
    """
    shown = path
    path = Path(os.path.abspath(path))  # "" and "." are the current folder
    if os.path.lexists(path):
        return  # an existing path: folders.check_output_dir decides
    base = _nearest_existing(path)
    if not base.is_dir():
        raise UsageError(f"{option} {shown}: {base} is a file, not a folder")
    # The folder is staged as a sibling and renamed into place (energymin.output.folders):
    # the first existing ancestor, in which the missing parents are made, must
    # be writable.
    if not os.access(base, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {shown}: cannot write in {base} ({_not_writable_reason(base)})")


def _not_writable_reason(folder):
    try:
        st = os.statvfs(folder)
        if st.f_flag & os.ST_RDONLY:
            return "read-only file system"
    except (OSError, AttributeError):
        pass
    return "permission denied"


def check_output_file(path, option, figure=False):
    """Refuse, before any work, an output file that cannot be written (see folders.output_file_problem)."""
    from energymin.output.folders import output_file_problem  # lazy: each command loads only what it uses (start-up time)

    problem = output_file_problem(path, figure)
    if problem is not None:
        raise UsageError(f"{option} {path}: {problem}")
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise UsageError(f"{option} {path}: cannot write in {parent} ({_not_writable_reason(parent)})")


def _load(path, nodes=None):
    from energymin.scene import load_scene, with_changes  # lazy: each command loads only what it uses (start-up time)

    scene = load_scene(path)
    if nodes is not None:
        scene = with_changes(scene, {"mesh.nodes": nodes})
    return scene


def _cmd_check(args):
    from energymin.scene import describe  # lazy: each command loads only what it uses (start-up time)

    scene = _load(args.scene)
    print(describe(scene))
    return EXIT_OK


def _cmd_run(args):
    scene = _load(args.scene, args.nodes)
    if args.accuracy is not None:
        from energymin.scene.accuracy import settings_for  # lazy: each command loads only what it uses (start-up time)
        from energymin.scene import with_changes  # lazy: each command loads only what it uses (start-up time)

        try:
            changes = settings_for(args.accuracy)
        except ValueError as exc:
            print(f"energymin: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        scene = with_changes(scene, changes)
        if not args.quiet:
            print(f"--accuracy {args.accuracy:g}: {', '.join(f'{k} = {v:g}' for k, v in changes.items())}"
                  " (docs/accuracy.md)", file=sys.stderr)
    outdir = Path(args.output) if args.output else Path(Path(args.scene).stem + "_out")
    check_output_folder(outdir, "-o" if args.output else "output folder")
    say = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    say(f"energymin {__version__}: {scene.name} ({scene.mesh.nodes} nodes)")
    if getattr(scene, "time", None) is not None:
        return _run_kinetics(scene, outdir, args, say)
    if args.resume:
        say("--resume: a static scene has nothing to resume; solving it")
    with collector.command_imports():  # after the checks: a bad scene or folder is refused without them
        from energymin.app.run import run_scene  # lazy: each command loads only what it uses (start-up time)
    eq, summary = run_scene(scene, outdir, progress=say, overwrite=args.overwrite)
    e = summary["energy"]
    say(
        f"{'converged' if eq.converged else 'NOT converged'} in {summary['iterations']} iterations, "
        f"{summary['wall_time_s']:.2f} s; pole height {summary['pole_height']:.6g} nm, "
        f"z_max {summary['z_max']:.6g} nm, energy {e['total']:.6g} pN nm"
        + (f", pole force {summary['pole_force']:.6g} pN" if summary["pole_force"] is not None else "")
    )
    say(f"wrote {outdir}")
    if not eq.converged:
        print(f"energymin: {scene.name} did not converge: {eq.message}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    if summary["crosses_itself"]:
        print(f"energymin: {scene.name}: the profile crosses itself (an overlapping membrane, "
              "not an embedded surface); see summary.json", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _run_kinetics(scene, outdir, args, say):
    with collector.command_imports():
        from energymin.app.simulate import run_kinetics  # lazy: each command loads only what it uses (start-up time)
        from energymin.output.checkpoint import work_folder  # lazy: each command loads only what it uses (start-up time)
        from energymin.output.names import CHECKPOINT_FILE as CHECKPOINT  # lazy: each command loads only what it uses (start-up time)
        from energymin.output.provenance import finished_run  # lazy: each command loads only what it uses (start-up time)

    if (args.resume and not args.overwrite and not (work_folder(outdir) / CHECKPOINT).exists()
            and finished_run(outdir, scene)):  # raises when it is a run of another scene
        say(f"{outdir} is already a finished run of this scene; nothing to resume")
        return EXIT_OK
    run, summary = run_kinetics(scene, outdir, resume=args.resume, progress=not args.quiet,
                                overwrite=args.overwrite)
    k, ev = summary["kinetics"], summary["events"]
    say(
        f"{k['steps']} steps to t = {k['t_end']:g} s in {k['wall_time_s']:.1f} s "
        f"({k['iterations_total']} iterations); {ev['stop_reason']}"
        + (f"; first overhang at t = {ev['first_overhang_t']:g} s" if ev["first_overhang_t"] is not None else "")
    )
    say(f"wrote {outdir}")
    if not run.ok:
        print(f"energymin: {scene.name}: {run.stop_reason}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _cmd_plot(args):
    with collector.command_imports():
        from energymin.output.plot import PlotInputError, plot_run, plot_sweep  # lazy: each command loads only what it uses (start-up time)

    folder = Path(args.outdir)
    if not folder.is_dir():
        raise UsageError(f"{folder}: no such run or sweep folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{folder}: cannot write the figures there ({_not_writable_reason(folder)})")
    try:
        if (folder / "sweep.csv").is_file():
            print(plot_sweep(folder, x=args.x, y=args.y))
            return EXIT_OK
        if args.x is not None or args.y is not None:
            raise UsageError(f"--x / --y: only for a sweep folder; {folder} has no sweep.csv")
        paths = plot_run(folder)
    except PlotInputError as err:
        raise UsageError(str(err)) from None
    for path in paths:
        print(path)
    return EXIT_OK


def _cmd_sweep(args):
    from energymin.app.sweep import load_sweep, run_sweep  # lazy: each command loads only what it uses (start-up time)

    sweep = load_sweep(args.sweep)  # validated before anything is written
    if args.workers is not None and args.workers < 1:
        print(f"energymin: sweep: --workers must be >= 1 (got {args.workers})", file=sys.stderr)
        return EXIT_BAD_INPUT
    outdir = Path(args.output) if args.output else Path(Path(args.sweep).stem + "_out")
    check_output_folder(outdir, "-o" if args.output else "sweep folder")
    if args.scheduler is not None:
        from energymin.app.sweep import check_scheduler  # lazy: each command loads only what it uses (start-up time)

        check_scheduler(args.scheduler)  # before anything is written
    say = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    say(f"energymin {__version__}: sweep {sweep.name} ({len(sweep.points)} points) into {outdir}")
    rows = run_sweep(sweep, outdir, workers=args.workers, scheduler=args.scheduler,
                     progress=not args.quiet, say=say, overwrite=args.overwrite)
    failed = [r for r in rows if r["status"] != "done"]
    say(f"{len(rows) - len(failed)} done, {len(failed)} failed; wrote {outdir / 'sweep.csv'}")
    for r in failed:
        print(f"energymin: {r['folder']}: {r['reason']}", file=sys.stderr)
    return EXIT_NOT_CONVERGED if failed else EXIT_OK


def _bench_settings(args):
    """The cartesian product of the solver-setting axes given, as dotted changes.

    Each value is validated as the scene schema would (the message names the key).
    """

    from energymin.verify.reference_problems import tether  # lazy: each command loads only what it uses (start-up time)
    from energymin.scene import SceneError, with_changes  # lazy: each command loads only what it uses (start-up time)

    axes = []
    for opt, key, kind in (
        ("gtol", "solver.gtol", float),
        ("history", "solver.history", int),
        ("distribution", "mesh.distribution", str),
        ("method", "solver.method", str),
        ("precondition", "solver.precondition", str),
    ):
        raw = getattr(args, opt)
        if raw:
            try:
                values = [kind(v.strip()) for v in raw.split(",") if v.strip()]
            except ValueError:
                raise ValueError(f"--{opt}: comma-separated {kind.__name__} values (got {raw!r})") from None
            axes.append([(key, v) for v in values])
    settings = [dict(combo) for combo in itertools.product(*axes)] if axes else [{}]
    for st in settings:
        try:
            with_changes(tether(50), st)
        except SceneError as exc:
            raise ValueError(str(exc)) from None
    return settings


def _cmd_bench(args):
    with collector.command_imports():
        from energymin.verify import bench  # lazy: each command loads only what it uses (start-up time)
        from energymin.verify.reference_problems import PROBLEMS  # lazy: each command loads only what it uses (start-up time)

    problems = [v.strip() for v in args.problems.split(",") if v.strip()]
    try:
        nodes = [int(v) for v in args.nodes.split(",") if v.strip()]
    except ValueError:
        nodes = []
    unknown = [p for p in problems if p not in PROBLEMS]
    if (unknown or not problems or not nodes or min(nodes) < 20 or max(nodes) > 5000
            or not 1 <= args.repeats <= 1000):
        print(
            f"energymin: bench: --problems from {','.join(PROBLEMS)} (got {args.problems!r}), "
            f"--nodes integers in [20, 5000] (got {args.nodes!r}), --repeats in [1, 1000] (got {args.repeats})",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    try:
        settings = _bench_settings(args)
    except ValueError as exc:
        print(f"energymin: bench: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not 80 <= args.reference_nodes <= 5000 or not (0 < args.reference_gtol <= 1e-2):
        raise UsageError(f"bench: --reference-nodes must be in [80, 5000] (got {args.reference_nodes}), "
                         f"--reference-gtol in (0, 0.01] (got {args.reference_gtol:g})")
    for option in ("plot", "markdown"):
        if getattr(args, option):
            check_output_file(getattr(args, option), f"--{option}", figure=option == "plot")
    axes = "".join(
        f" --{opt} {getattr(args, opt)}" for opt in ("gtol", "history", "distribution", "method")
        if getattr(args, opt)
    )
    command = (
        f"energymin bench --problems {','.join(problems)} --nodes {','.join(map(str, nodes))} "
        f"--repeats {args.repeats} --reference-nodes {args.reference_nodes} --reference-gtol {args.reference_gtol:g}"
        + axes
    )
    text, rows = bench.report(
        problems, nodes, args.repeats, args.reference_nodes, command, args.plot,
        reference_gtol=args.reference_gtol, settings=settings,
    )
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text)
    return EXIT_OK if all(r["converged"] for r in rows) else EXIT_NOT_CONVERGED


def _cmd_compare(args):
    with collector.command_imports():
        from energymin.verify.compare import cli  # lazy: each command loads only what it uses (start-up time)

    for option in ("plot", "json"):
        if getattr(args, option):
            try:
                check_output_file(getattr(args, option), f"--{option}", figure=option == "plot")
            except UsageError as exc:
                raise UsageError(f"compare: {exc}") from None
    return cli(args)


def _cmd_bvp(args):
    with collector.command_imports():
        from energymin.verify.bvp import EDGE_ALIASES, BvpError, check_static  # lazy: each command loads only what it uses (start-up time)
        from energymin.verify.bvp_run import BvpFailed, run_bvp  # lazy: each command loads only what it uses (start-up time)

    scene = _load(args.scene, args.nodes)
    edge = args.edge
    if edge in EDGE_ALIASES:
        print(f"energymin: bvp: --edge {edge} is deprecated; use --edge {EDGE_ALIASES[edge]} (the same condition)",
              file=sys.stderr)
        edge = EDGE_ALIASES[edge]
    edge = edge or scene.membrane.edge
    try:
        check_static(scene)
    except BvpError as err:
        print(f"energymin: bvp: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not (args.tol > 0) or args.max_nodes < 10:
        print(f"energymin: bvp: --tol must be > 0 (got {args.tol:g}), --max-nodes >= 10 (got {args.max_nodes})",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    outdir = Path(args.output) if args.output else Path(Path(args.scene).stem + "_bvp_out")
    check_output_folder(outdir, "-o" if args.output else "output folder")
    say = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    say(f"energymin {__version__}: bvp {scene.name} (guess: {scene.mesh.nodes} nodes; tol {args.tol:g}; edge {edge})")
    from energymin.output import folders  # lazy: each command loads only what it uses (start-up time)

    with folders.claim_output_dir(outdir, overwrite=args.overwrite, kind="bvp"):
        try:
            res, summary = run_bvp(scene, outdir, tol=args.tol, max_nodes=args.max_nodes, edge=edge,
                                   progress=say, overwrite=args.overwrite)
        except BvpFailed as err:
            print(f"energymin: bvp: {scene.name}: {err}", file=sys.stderr)
            return EXIT_NOT_CONVERGED
    say(
        f"{'converged' if res.converged else 'NOT converged'}: {summary['bvp_mesh_nodes']} mesh nodes, "
        f"residual {summary['bvp_residual']:.3g}, {summary['wall_time_s']:.2f} s; "
        f"pole height {summary['pole_height']:.8g} nm, energy {summary['energy']['total']:.8g} pN nm"
        + (f", pole force {summary['pole_force']:.8g} pN" if summary["pole_force"] is not None else "")
    )
    say(f"wrote {outdir}")
    if not res.converged:
        print(f"energymin: bvp: {scene.name} did not converge: {res.message} "
              f"(max residual {summary['bvp_residual']:.3g}, {summary['bvp_mesh_nodes']} mesh nodes; "
              f"try a larger --max-nodes or a looser --tol)", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


_OVERWRITE_HELP = ("replace an existing energymin output folder (and discard a kinetics run's OUTDIR.partial); "
                   "a folder holding anything energymin did not write is never replaced")


def build_parser():
    parser = argparse.ArgumentParser(prog="energymin", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"energymin {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="solve a scene and write its output folder")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", help="output folder (default: <scene>_out)")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--nodes", type=int, help="override mesh.nodes")
    size.add_argument(
        "--accuracy", type=float, metavar="E",
        help="relative error wanted, in [0.0001, 1): sets mesh.nodes and solver.gtol to the loosest "
        "measured preset at least that accurate (1%%, 0.1%% or 0.01%%, docs/accuracy.md)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.add_argument("--resume", action="store_true",
                   help="kinetics: continue from the last checkpoint in OUTDIR.partial "
                   "(made from the same scene and energymin version)")
    p.add_argument("--overwrite", action="store_true", help=_OVERWRITE_HELP)
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("check", help="validate a scene and print what it models")
    p.add_argument("scene")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("plot", help="draw the figures of a finished run (PNG)")
    p.add_argument("outdir")
    p.add_argument("--x", help="sweep folder: the parameter on the x axis (dotted key)")
    p.add_argument("--y", help="sweep folder: the parameter on the y axis (dotted key)")
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("sweep", help="run a parameter sweep (one run folder per point, sweep.csv)")
    p.add_argument("sweep", help="sweep file (TOML)")
    p.add_argument("-o", "--output", help="sweep folder (default: <sweep>_out)")
    p.add_argument("--workers", type=int, help="local worker processes (default: os.cpu_count())")
    p.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://host:port)")
    p.add_argument("--overwrite", action="store_true",
                   help="discard an existing energymin sweep folder and start again (default: continue it, "
                   "keeping points computed from the same scene)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("bench", help="time reference problems against node count; print a markdown table")
    p.add_argument(
        "--problems", default="tether,small_force,confined_force,bleb,bud,sphere,cylinder",
        help="comma-separated (default: all)",
    )
    p.add_argument("--nodes", default="50,100,200,400,800", help="comma-separated node counts")
    p.add_argument("--repeats", type=int, default=5, help="fresh solves per node count (default 5)")
    p.add_argument("--reference-nodes", type=int, default=1600, help="fine reference without a closed form")
    p.add_argument("--reference-gtol", type=float, default=1e-8, help="solver.gtol of the reference solves")
    p.add_argument("--plot", help="write error vs nodes / time (PNG)")
    p.add_argument("--markdown", help="also write the table to this file")
    p.add_argument("--gtol", help="solver.gtol values to compare (comma-separated)")
    p.add_argument("--history", help="solver.history (L-BFGS memory) values to compare")
    p.add_argument("--distribution", help="mesh.distribution values to compare (adaptive,uniform)")
    p.add_argument("--method", help="solver.method values to compare (lbfgs,trust-krylov,newton,lbfgs-newton)")
    p.add_argument("--precondition", help="solver.precondition values to compare (gauss-newton,hessian,diagonal)")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("compare", help="compare two profiles (run folders or other codes' files)")
    p.add_argument("a", metavar="A", help="run folder or profile file (CSV / text)")
    p.add_argument("b", metavar="B", help="run folder or profile file (CSV / text)")
    p.add_argument("--scene", help="scene (TOML) whose energy both are evaluated with (default: a run folder's)")
    p.add_argument("--length-unit", type=float, metavar="X", help="nm per length unit of both inputs")
    p.add_argument("--length-unit-a", type=float, metavar="X", help="nm per length unit of A")
    p.add_argument("--length-unit-b", type=float, metavar="Y", help="nm per length unit of B")
    p.add_argument("--columns", help="the files' column names in order, e.g. s,r,z (_ skips one; default: header, else r,z)")
    p.add_argument("--flip-z", action="store_true",
                   help="the files' z points into the cell: z -> -z (profile files, not run folders)")
    p.add_argument("--psi-sign", type=int, choices=(1, -1), metavar="{1,-1}",
                   help="-1: the files' psi is measured the other way (psi -> -psi)")
    p.add_argument("--H-sign", dest="H_sign", type=int, choices=(1, -1), metavar="{1,-1}",
                   help="-1: the files' H and C have the opposite sign (H = +(psi' + sin psi/r)/2): H, C -> -H, -C")
    p.add_argument("--order", choices=("auto", "pole-first", "edge-first"), default="auto",
                   help="row order of the files (default auto: the end with the smaller r is the pole)")
    p.add_argument("--tolerance", type=float, metavar="T",
                   help="exit 1 when pole height, normal distance / z_max or energy differ by more (relative)")
    p.add_argument("--plot", metavar="FILE.png", help="overlay the two profiles (PNG)")
    p.add_argument("--json", metavar="FILE", help="write the numbers as JSON")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("bvp", help="solve a static scene's shape equations (scipy solve_bvp) from the energymin shape")
    p.add_argument("scene", help="scene file (TOML), static (no [time])")
    p.add_argument("-o", "--output", help="output folder (default: <scene>_bvp_out)")
    p.add_argument("--nodes", type=int, help="override mesh.nodes of the energymin guess")
    p.add_argument("--tol", type=float, default=1e-6, help="solve_bvp relative residual tolerance (default 1e-6)")
    p.add_argument("--max-nodes", type=int, default=100000, help="largest collocation mesh (default 100000)")
    p.add_argument("--edge", choices=("paper", "frame", "energymin"), default=None,
                   help="edge condition: paper (lambda(S) = lambda0) or frame (a frame tension lambda0); "
                   "default: the scene's membrane.edge ('energymin' is a deprecated name of frame)")
    p.add_argument("--overwrite", action="store_true", help=_OVERWRITE_HELP)
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_cmd_bvp)
    return parser


def _os_error_text(err):
    """One line for an OSError: the file, then what the system said."""
    what = err.strerror or str(err)
    if err.errno == errno.ENOSPC:
        what = "no space left on the device"
    elif err.errno == errno.EROFS:
        what = "read-only file system"
    name = err.filename if err.filename is not None else None
    if name is not None and err.filename2 is not None:
        name = f"{name} -> {err.filename2}"
    return f"{name}: {what}" if name is not None else what


def _interrupted_text(args):
    """What Ctrl-C left behind (nothing half-written; a kinetics checkpoint kept)."""
    text = "interrupted (Ctrl-C); nothing half-written was left"
    out = getattr(args, "output", None) or (
        Path(args.scene).stem + "_out" if getattr(args, "command", None) == "run" else None)
    if getattr(args, "command", None) == "run" and out is not None:
        partial = Path(out).with_name(Path(out).name + ".partial")
        if partial.is_dir():
            text += f"; the checkpoint in {partial} is kept: rerun with --resume to continue"
    elif getattr(args, "command", None) == "sweep":
        text += "; finished points are kept: rerun the same command to continue"
    return text


def _quiet_stdout():
    """After a broken pipe: point stdout at /dev/null so the exit flush cannot fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no file descriptor (captured in tests)
        pass


def _say_error(text):
    try:
        print(f"energymin: {text}", file=sys.stderr)
    except (OSError, ValueError):  # stderr closed too: nothing more can be said
        pass


def main(argv=None):
    """Entry point; returns the exit code (see the module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0, 1, 2 or 130 (Ctrl-C); never raises for anything a user can cause.
    """
    from energymin.output.folders import OutputError  # lazy: each command loads only what it uses (start-up time)
    from energymin.scene import SceneError  # lazy: each command loads only what it uses (start-up time)

    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help / --version (0) or a bad option (2, message printed)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit flush
        return code
    except (SceneError, UsageError) as err:
        _say_error(err)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _say_error(_interrupted_text(args))
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _quiet_stdout()
        _say_error("the output pipe was closed before the output was complete (broken pipe)")
        return EXIT_BAD_INPUT
    except OutputError as err:  # an output folder that may not be used (energymin.output.folders)
        _say_error(err)
        return EXIT_BAD_INPUT
    except OSError as err:  # missing, unreadable or unwritable files; a full or read-only disk
        _say_error(_os_error_text(err))
        return EXIT_BAD_INPUT
    except ModuleNotFoundError as err:  # an environment without energymin's dependencies
        _say_error(f"the Python module {err.name!r} is not installed in {sys.executable}: "
                   "install energymin with its dependencies (pip install .)")
        return EXIT_BAD_INPUT
    except MemoryError:
        _say_error("out of memory (try fewer nodes, or fewer sweep workers)")
        return EXIT_BAD_INPUT
    except Exception as err:  # the last resort: one line, never a traceback
        _say_error(f"internal error: {type(err).__name__}: {err} -- this is a bug in energymin "
                   f"{__version__}; please report it with the command and the input files")
        return EXIT_NOT_CONVERGED


def console():
    """The process entry of the ``energymin`` script and ``python -m energymin``: :func:`main`, then exit.

    The process runs one command and ends, so the modules that command imports are
    left out of the garbage collector's later scans (:mod:`energymin.app.collector`).
    """
    collector.command_process()
    sys.exit(main())


if __name__ == "__main__":
    console()
