"""The ``energymin`` command line.

    energymin run SCENE.toml [-o OUTDIR] [--nodes N] [--quiet]
    energymin check SCENE.toml
    energymin plot OUTDIR

Exit codes: 0 done; 1 ran but did not converge; 2 bad input (the message
names the file, the key and what is allowed, and nothing is written).
"""

import argparse
import sys
from pathlib import Path

from . import __version__

EXIT_OK, EXIT_NOT_CONVERGED, EXIT_BAD_INPUT = 0, 1, 2


def _load(path, nodes=None):
    from .scene import load_scene, with_changes

    scene = load_scene(path)
    if nodes is not None:
        scene = with_changes(scene, {"mesh.nodes": nodes})
    return scene


def _cmd_check(args):
    from .scene import describe

    scene = _load(args.scene)
    print(describe(scene))
    return EXIT_OK


def _cmd_run(args):
    from .run import run_scene

    scene = _load(args.scene, args.nodes)
    outdir = Path(args.output) if args.output else Path(Path(args.scene).stem + "_out")
    say = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    say(f"energymin {__version__}: {scene.name} ({scene.mesh.nodes} nodes)")
    eq, summary = run_scene(scene, outdir, progress=say)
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
    return EXIT_OK


def _cmd_plot(args):
    from .plot import plot_run

    for path in plot_run(args.outdir):
        print(path)
    return EXIT_OK


def build_parser():
    parser = argparse.ArgumentParser(prog="energymin", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"energymin {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="solve a scene and write its output folder")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", help="output folder (default: <scene>_out)")
    p.add_argument("--nodes", type=int, help="override mesh.nodes")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("check", help="validate a scene and print what it models")
    p.add_argument("scene")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("plot", help="draw the figures of a finished run (PNG)")
    p.add_argument("outdir")
    p.set_defaults(func=_cmd_plot)
    return parser


def main(argv=None):
    """Entry point; returns the exit code."""
    from .scene import SceneError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except SceneError as err:
        print(f"energymin: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except FileNotFoundError as err:
        print(f"energymin: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
