"""Regenerate the paper gallery: every figure script, one after the other.

    python examples/paper/make_all.py [--quick] [-o OUTDIR] [--only fig2,fig4] [--workers 2] [--cache DIR]

Writes calibrate_joint.png/json (the (rho, delta) map) and figN.png and
figN.json for fig2-fig6 and figS into OUTDIR (default docs/figures/paper)
and timings.json (wall time of each script, and how many of its runs were
solved and how many read from the cache).  ``--workers 2`` runs the
calibration scan's grid points in a pool of two processes (the figures run
in one).  ``--cache DIR`` keeps every run in DIR and reuses it
(paperlib, "the run cache"; calibrate_joint keeps its points there): a
second call with the same DIR redraws the figures without solving, and
then keeps the wall time of the call that solved them in timings.json.
Run it under ``nice``.
"""

import argparse
import importlib
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import paperlib as pl  # noqa: E402

FIGURES = ("calibrate_joint", "fig2", "fig3", "fig4", "fig5", "fig6", "figS")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("-o", "--output", default=str(pl.DEFAULT_OUT))
    ap.add_argument("--only", default=None, help="comma-separated subset, e.g. fig2,fig4")
    ap.add_argument("--workers", type=int, default=1, choices=(1, 2), help="processes for calibrate_joint's scan")
    ap.add_argument("--cache", default=None, help="folder that keeps every run (reused while unchanged)")
    args = ap.parse_args(argv)
    names = FIGURES if not args.only else tuple(n.strip() for n in args.only.split(","))
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    tpath = out / "timings.json"
    timings = json.loads(tpath.read_text()) if tpath.exists() else {}
    for name in names:
        mod = importlib.import_module(name)
        t0 = time.perf_counter()
        extra = ["--workers", str(args.workers)] if name == "calibrate_joint" else []
        extra += ["--cache", args.cache] if args.cache is not None else []
        pl.reset_counts()
        mod.main((["--quick"] if args.quick else []) + ["-o", str(out)] + extra)
        wall = time.perf_counter() - t0
        now = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        before = timings.get(name)
        if (pl.CACHE["read"] and not pl.CACHE["solved"] and before is not None
                and before.get("quick") == args.quick):
            # a redraw from the cache: keep the time of the call that solved the runs
            timings[name] = {**before, "redrawn": now, "redraw_wall_time_s": round(wall, 1)}
        else:
            timings[name] = {"wall_time_s": round(wall, 1), "quick": args.quick,
                             "workers": args.workers if name == "calibrate_joint" else 1,
                             "runs_solved": pl.CACHE["solved"], "runs_from_cache": pl.CACHE["read"],
                             "finished": now}
        tpath.write_text(json.dumps(timings, indent=1) + "\n")
        print(f"{name}: {wall:.1f} s -> {out / (name + '.png')}", flush=True)
    return timings


if __name__ == "__main__":
    main()
