"""Seed Figs. S2-S4: curvature feedback, bending modulus and tension, noise on phi.

    python examples/paper/figS.py [--quick] [-o OUTDIR]

All on scenes/ps.toml (WT, zeta 0.1, k_lin 0.05 pN/nm, 16 min):
S2 curvature feedback alpha or beta = 10, 50, 100 nm on the scramblase or flippase;
S3 kappa = 10, 90, 150 kBT (lambda0 0.001) and lambda0 = 0.001, 0.01, 0.1 pN/nm
(kappa 90); S4 an initial fluctuation of phi (std 0.1) and spatio-temporal
noise (0.01 and 0.03 per sqrt(s)), seed 1.  Panels: the shape at the end of
each run (coloured by phi) and z_max against time per group; writes figS.png
and figS.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "figS"
GROUPS = {
    "S2 feedback": [("none", {}), ("alpha 10", {"lipids.alpha": 10.0}), ("alpha 50", {"lipids.alpha": 50.0}),
                    ("alpha 100", {"lipids.alpha": 100.0}), ("beta 10", {"lipids.beta": 10.0}),
                    ("beta 50", {"lipids.beta": 50.0}), ("beta 100", {"lipids.beta": 100.0})],
    "S3 kappa": [("kappa 10 kBT", {"membrane.kappa_kBT": 10.0}), ("kappa 90 kBT", {}),
                 ("kappa 150 kBT", {"membrane.kappa_kBT": 150.0})],
    "S3 tension": [("lambda0 0.001", {}), ("lambda0 0.01", {"membrane.tension": 0.01}),
                   ("lambda0 0.1", {"membrane.tension": 0.1})],
    "S4 noise": [("no noise", {}), ("initial 0.1", {"noise.initial": 0.1, "noise.seed": 1}),
                 ("amplitude 0.01", {"noise.amplitude": 0.01, "noise.seed": 1}),
                 ("amplitude 0.03", {"noise.amplitude": 0.03, "noise.seed": 1})],
}
QUICK_GROUPS = {
    "S2 feedback": ["none", "beta 50"],
    "S3 kappa": ["kappa 10 kBT", "kappa 90 kBT"],
    "S3 tension": ["lambda0 0.001", "lambda0 0.1"],
    "S4 noise": ["no noise", "amplitude 0.03"],
}


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    base = pl.base("ps", q)
    cache = {}  # identical scenes (the reference) run once
    groups = {}
    for g, items in GROUPS.items():
        chosen = [it for it in items if not q or it[0] in QUICK_GROUPS[g]]
        out = []
        for label, ch in chosen:
            key = tuple(sorted(ch.items()))
            if key not in cache:
                sc = with_changes(base, ch)
                res = pl.kinetics(sc)
                n = pl.ps_numbers(res, sc)
                n["outcome"] = pl.outcome(n)
                cache[key] = (res, n)
            res, n = cache[key]
            out.append((label, ch, res, n))
        groups[g] = out
    data["groups"] = {g: [{"label": lab, "changes": ch, **n} for lab, ch, _, n in out] for g, out in groups.items()}

    fig, ax = pl.new_figure(2, 4, (20, 8.5))
    lc = None
    for j, (g, out) in enumerate(groups.items()):
        lc = pl.draw_shapes(ax[0, j], [o[2]["final"] for o in out],
                            [f"{o[0]}\nt={o[2]['rows'][-1]['t']:g}s" for o in out])
        ax[0, j].set_title(f"{g}: shape at the end")
        for k, (lab, _, res, n) in enumerate(out):
            pl.timecourse(ax[1, j], res, "z_max", f"{lab} ({n['outcome']})", color=f"C{k}")
        ax[1, j].set(title=f"{g}: z_max", xlabel="t (s)", ylabel="z_max (nm)")
        ax[1, j].legend(fontsize=7)
    if lc is not None:
        fig.colorbar(lc, ax=ax[0, 3], shrink=0.7).set_label("phi")
    fig.suptitle("Figs. S2-S4 on the Fig. 4 WT scene (zeta 0.1, k_lin 0.05 pN/nm, rho 1e-5/nm^2)"
                 f"{' [quick]' if q else ''}")
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    d = main()
    for g, out in d["groups"].items():
        for n in out:
            print(f"{g:12s} {n['label']:15s} {n['outcome']:<11} t_oh {pl.fmt(n['first_overhang_t'])} "
                  f"neck_end {pl.fmt(n['neck_final'])} z_max {n['z_max']:.1f} phi_pole {pl.fmt(n['phi_pole'])} "
                  f"phi_coat {pl.fmt(n.get('phi_coat_mean'))} t_end {n['t_end']:g} [{n['stop_reason']}]")
