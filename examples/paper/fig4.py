"""Seed Fig. 4: PS kinetics (WT / fast / slow) against the linker ratio zeta.

    python examples/paper/fig4.py [--quick] [-o OUTDIR]

The scene is scenes/ps.toml (k_lin 0.05 pN/nm, coat 50265 nm^2, 16 min).
Panels: (a-c) the shape at the end of the run (16 min, or the pinch-off) for
zeta = 0.01, 0.1, 1, one panel per preset, coloured by phi; (d) the phase map
(outcome, first-overhang time, final neck radius); (e) z_max against time;
(f) phi at the pole against time.  Writes fig4.png and fig4.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "fig4"
ZETAS = (0.01, 0.1, 1.0)
PRESETS = ("wt", "fast", "slow")


def draw(runs, nums, zetas, presets, base, quick):
    """The figure: (a-c) the shapes at the end, one panel per preset, in one
    window and one colour scale; (d) the phase map; (e, f) z_max and pole phi
    against t."""
    st = pl.style
    fig, ax = pl.new_panels(2, 3, (15, 9.5))
    finals = [r["final"] for r in runs.values()]
    window, clim = pl.shape_window(finals), pl.field_limits(finals)
    for k, preset in enumerate(PRESETS):
        a = ax[0, k]
        if preset not in presets:
            a.set_axis_off()
            continue
        pl.draw_shapes(a, [runs[(preset, z)]["final"] for z in zetas],
                       [f"{pl.sym('linkers.zeta', z)}\n$t$ = {runs[(preset, z)]['rows'][-1]['t']:g} s" for z in zetas],
                       f"({'abc'[k]}) {preset}: shapes at the end", window=window, clim=clim,
                       colorbar=preset == presets[-1])
    pl.phase_map(ax[1, 0], [(n["zeta"], n["preset"], n) for n in nums], st.label("linkers.zeta"),
                 st.label("lipids.preset"))
    pl.title(ax[1, 0], "(d) phase map")
    for (preset, zeta), res in runs.items():
        ls = {"wt": "-", "fast": "--", "slow": ":"}[preset]
        col = f"C{zetas.index(zeta)}"
        pl.timecourse(ax[1, 1], res, "z_max", f"{preset}, {pl.sym('linkers.zeta', zeta)}", ls=ls, color=col)
        pl.timecourse(ax[1, 2], res, "phi_pole", f"{preset}, {pl.sym('linkers.zeta', zeta)}", ls=ls, color=col)
    pl.title(ax[1, 1], r"(e) $z_\mathrm{max}$ (lines as in (f))")
    pl.title(ax[1, 2], r"(f) $\phi_\mathrm{pole}$")
    ax[1, 2].set_ylim(-0.02, 1.02)
    pl.legend(ax[1, 2], outside=True)
    fig.suptitle("Fig. 4: PS kinetics (presets wt, fast, slow) against the linker ratio: "
                 f"{pl.sym('membrane.kappa_kBT', base.membrane.kappa / pl.KBT)}, "
                 f"{pl.sym('membrane.tension', base.membrane.tension)}, "
                 f"{pl.sym('linkers.stiffness', base.linkers.stiffness)}"
                 f"{pl.calibration_label()}, coat {base.curvature.area:g} nm$^2$"
                 f"{' [quick]' if quick else ''}\n"
                 r"$\phi_\mathrm{pole}$: bound linker fraction at the pole (the seed's $\phi_c$); "
                 "the shapes share one window and one colour scale", fontsize=st.TITLE_SIZE + 1)
    return fig


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    zetas = (0.01, 1.0) if q else ZETAS
    presets = ("wt", "slow") if q else PRESETS
    base = pl.base("ps", q)
    runs, nums = {}, []
    for preset in presets:
        for zeta in zetas:
            sc = with_changes(base, {"linkers.zeta": zeta, "lipids.preset": preset})
            res = pl.kinetics(sc)
            runs[(preset, zeta)] = res
            n = pl.ps_numbers(res, sc)
            n.update({"preset": preset, "zeta": zeta, "outcome": pl.outcome(n)})
            nums.append(n)
    data["runs"] = nums

    fig = draw(runs, nums, zetas, presets, base, q)
    pl.save(fig, args.output, STEM, data)
    return data


def report(d, keys=("preset", "zeta")):
    for n in d["runs"]:
        tag = " ".join(f"{k} {n[k]}" for k in keys)
        print(f"{tag}: {n['outcome']:<11} t_oh {pl.fmt(n['first_overhang_t'])} neck_oh {pl.fmt(n['neck_at_overhang'])} "
              f"neck_end {pl.fmt(n['neck_final'])} Hr {pl.fmt(n['neck_H_r_final'])} z_max {n['z_max']:.1f} "
              f"phi_pole {pl.fmt(n['phi_pole'])} phi_coat {pl.fmt(n.get('phi_coat_mean'))} t_end {n['t_end']:g} "
              f"wall {n['wall_time_s']:.1f}s [{n['stop_reason']}]")


if __name__ == "__main__":
    report(main())
