"""Seed Fig. 6: PS kinetics plus a pressure or plus a point force.

    python examples/paper/fig6.py [--quick] [-o OUTDIR]

The scene is scenes/ps.toml (WT, k_lin 0.05 pN/nm) alone, with the Fig. 3
pressure p = 5e-5 pN/nm^2, or with the Fig. 2 point force F = 10 pN, at
zeta = 0.01, 0.1, 1.  Panels: (a-c) the shape at the end of the run for each
load, one panel per zeta, coloured by phi; (d) the phase map; (e) z_max and
(f) phi at the pole against time.  Writes fig6.png and fig6.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "fig6"
ZETAS = (0.01, 0.1, 1.0)
LOADS = {"PS": {}, "PS + p": {"pressure.value": 5e-5}, "PS + F": {"force.value": 10.0}}


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    zetas = (0.1,) if q else ZETAS
    base = pl.base("ps", q)
    runs, nums = {}, []
    for zeta in zetas:
        for load, ch in LOADS.items():
            sc = with_changes(base, {"linkers.zeta": zeta, **ch})
            res = pl.kinetics(sc)
            runs[(zeta, load)] = res
            n = pl.ps_numbers(res, sc)
            n.update({"zeta": zeta, "load": load, "outcome": pl.outcome(n)})
            nums.append(n)
    data["runs"] = nums
    data["loads"] = LOADS

    fig, ax = pl.new_figure(2, 3, (15, 8.5))
    lc = None
    for j, zeta in enumerate(ZETAS):
        a = ax[0, j]
        if zeta not in zetas:
            a.set_axis_off()
            continue
        lc = pl.draw_shapes(a, [runs[(zeta, ld)]["final"] for ld in LOADS],
                            [f"{ld}\nt={runs[(zeta, ld)]['rows'][-1]['t']:g}s" for ld in LOADS])
        a.set_title(f"({'abc'[j]}) zeta = {zeta:g}: shape at the end")
    if lc is not None:
        fig.colorbar(lc, ax=ax[0, 2], shrink=0.7).set_label("phi")
    pl.phase_map(ax[1, 0], [(n["zeta"], n["load"], n) for n in nums], "zeta", "load")
    ax[1, 0].set_title("(d) phase map")
    for (zeta, load), res in runs.items():
        ls = {"PS": "-", "PS + p": "--", "PS + F": ":"}[load]
        col = f"C{zetas.index(zeta)}"
        pl.timecourse(ax[1, 1], res, "z_max", f"{load} zeta={zeta:g}", ls=ls, color=col)
        pl.timecourse(ax[1, 2], res, "phi_pole", f"{load} zeta={zeta:g}", ls=ls, color=col)
    ax[1, 1].set(title="(e) z_max", xlabel="t (s)", ylabel="z_max (nm)", yscale="log")
    ax[1, 2].set(title="(f) phi at the pole", xlabel="t (s)", ylabel="phi_c", ylim=(-0.02, 1.02))
    ax[1, 1].legend(fontsize=6, ncol=2)
    fig.suptitle("Fig. 6: WT PS kinetics plus pressure (5e-5 pN/nm^2) or point force (10 pN), k_lin 0.05 pN/nm, "
                 f"rho 1e-5/nm^2{' [quick]' if q else ''}")
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    from fig4 import report

    report(main(), keys=("zeta", "load"))
