"""Seed Fig. 5: linker stiffness k_lin against the linker ratio zeta (WT PS kinetics).

    python examples/paper/fig5.py [--quick] [-o OUTDIR]

The scene is scenes/ps.toml with k_lin = 0.05, 0.1, 0.5 pN/nm.  Panels: (a-c)
the shape at the end of the run (16 min or the pinch-off) for each k_lin, one
panel per zeta, coloured by phi; (d) the phase map; (e) the area-weighted mean
phi over the coat at the end; (f) z_max against time.  Writes fig5.png and
fig5.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "fig5"
ZETAS = (0.01, 0.1, 1.0)
KLINS = (0.05, 0.1, 0.5)


def draw(runs, nums, zetas, klins, base, quick):
    """The figure: (a-c) the shapes at the end, one panel per zeta, in one
    window and one colour scale; (d) the phase map; (e) mean phi on the coat
    against k_lin; (f) z_max against t."""
    st = pl.style
    fig, ax = pl.new_panels(2, 3, (15, 9.5))
    finals = [r["final"] for r in runs.values()]
    window, clim = pl.shape_window(finals), pl.field_limits(finals)
    for j, zeta in enumerate(ZETAS):
        a = ax[0, j]
        if zeta not in zetas:
            a.set_axis_off()
            continue
        pl.draw_shapes(a, [runs[(zeta, k)]["final"] for k in klins],
                       [f"{pl.sym('linkers.stiffness', k, unit=False)}\n$t$ = {runs[(zeta, k)]['rows'][-1]['t']:g} s"
                        for k in klins],
                       f"({'abc'[j]}) {pl.sym('linkers.zeta', zeta)}: shapes at the end "
                       f"({st.symbol('linkers.stiffness')} in pN/nm)",
                       window=window, clim=clim, colorbar=zeta == zetas[-1])
    pl.phase_map(ax[1, 0], [(n["zeta"], f"{n['k_lin']:g}", n) for n in nums], st.label("linkers.zeta"),
                 st.label("linkers.stiffness"))
    pl.title(ax[1, 0], "(d) phase map")
    for j, zeta in enumerate(zetas):
        rows = [n for n in nums if n["zeta"] == zeta]
        ax[1, 1].plot([n["k_lin"] for n in rows], [n["phi_coat_mean"] for n in rows], "o-", color=f"C{j}",
                      label=pl.sym("linkers.zeta", zeta))
        for k in klins:
            ls = {0.05: "-", 0.1: "--", 0.5: ":"}[k]
            pl.timecourse(ax[1, 2], runs[(zeta, k)], "z_max",
                          f"{pl.sym('linkers.zeta', zeta)}, {pl.sym('linkers.stiffness', k, unit=False)}",
                          ls=ls, color=f"C{j}")
    pl.title(ax[1, 1], r"(e) mean $\phi$ on the coat at the end")
    # the axis fitted to the data (the values sit near 0, a 0-1 axis would hide them)
    ax[1, 1].set(xlabel=st.label("linkers.stiffness"), ylabel=r"mean $\phi$ on the coat", xscale="log")
    ax[1, 1].set_xticks(list(klins), [f"{k:g}" for k in klins])
    ax[1, 1].minorticks_off()
    pl.legend(ax[1, 1])
    pl.title(ax[1, 2], r"(f) $z_\mathrm{max}$")
    pl.legend(ax[1, 2], outside=True, title=f"{st.symbol('linkers.stiffness')} in pN/nm",
              title_fontsize=st.NOTE_SIZE - 1)
    fig.suptitle("Fig. 5: linker stiffness against the linker ratio, WT PS kinetics: "
                 f"{pl.sym('membrane.kappa_kBT', base.membrane.kappa / pl.KBT)}, "
                 f"{pl.sym('membrane.tension', base.membrane.tension)}"
                 f"{pl.calibration_label()}{' [quick]' if quick else ''}; "
                 "the shapes share one window and one colour scale", fontsize=st.TITLE_SIZE + 1)
    return fig


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    zetas = (0.01, 1.0) if q else ZETAS
    klins = (0.05, 0.5) if q else KLINS
    base = pl.base("ps", q)
    runs, nums = {}, []
    for zeta in zetas:
        for k in klins:
            sc = with_changes(base, {"linkers.zeta": zeta, "linkers.stiffness": k})
            res = pl.kinetics(sc)
            runs[(zeta, k)] = res
            n = pl.ps_numbers(res, sc)
            n.update({"zeta": zeta, "k_lin": k, "outcome": pl.outcome(n)})
            nums.append(n)
    data["runs"] = nums

    fig = draw(runs, nums, zetas, klins, base, q)
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    from fig4 import report

    report(main(), keys=("zeta", "k_lin"))
