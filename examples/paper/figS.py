"""Seed Figs. S2-S4: curvature feedback, bending modulus and tension, noise on phi.

    python examples/paper/figS.py [--quick] [-o OUTDIR]

At the seed's settings (docs/paper.md, settings table), all on scenes/ps.toml
(WT, 16 min):

- S2, zeta = 1, beta = 1 nm (flippase feedback e^(beta H)), alpha > beta
  (scramblase feedback e^(alpha H): 2, 10, 50 nm; the seed's alpha values are
  not known here, these span alpha H = 0.03-0.8 on a 63 nm bud), beside the
  run without feedback (alpha = beta = 0), at k_lin = 0.05, 0.1, 0.5 pN/nm;
- S3, zeta 0.1, k_lin 0.1 pN/nm: kappa = 10, 90, 150 kBT (lambda0 0.001) and
  lambda0 = 0.001, 0.01, 0.1 pN/nm (kappa 90);
- S4, zeta 0.1, k_lin 0.1 pN/nm: an initial fluctuation of phi (std 0.1) and
  spatio-temporal noise (0.01 and 0.03 per sqrt(s)), seed 1.

Panels: per group, the shape at the end of each run (coloured by phi) and
z_max against time.  Writes figS.png and figS.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "figS"
#: the seed's settings of each figure (changes to scenes/ps.toml)
S2_BASE = {"linkers.zeta": 1.0}
S34_BASE = {"linkers.zeta": 0.1, "linkers.stiffness": 0.1}
S2_KLIN = (0.05, 0.1, 0.5)
S2_ALPHA = (2.0, 10.0, 50.0)
S2_BETA = 1.0


def _s2(k):
    items = [("no feedback", {"linkers.stiffness": k})]
    items += [(f"alpha {a:g}, beta {S2_BETA:g}", {"linkers.stiffness": k, "lipids.alpha": a, "lipids.beta": S2_BETA})
              for a in S2_ALPHA]
    return [(lab, {**S2_BASE, **ch}) for lab, ch in items]


GROUPS = {
    **{f"S2 k_lin {k:g}": _s2(k) for k in S2_KLIN},
    "S3 kappa": [(lab, {**S34_BASE, **ch}) for lab, ch in
                 [("kappa 10 kBT", {"membrane.kappa_kBT": 10.0}), ("kappa 90 kBT", {}),
                  ("kappa 150 kBT", {"membrane.kappa_kBT": 150.0})]],
    "S3 tension": [(lab, {**S34_BASE, **ch}) for lab, ch in
                   [("lambda0 0.001", {}), ("lambda0 0.01", {"membrane.tension": 0.01}),
                    ("lambda0 0.1", {"membrane.tension": 0.1})]],
    "S4 noise": [(lab, {**S34_BASE, **ch}) for lab, ch in
                 [("no noise", {}), ("initial 0.1", {"noise.initial": 0.1, "noise.seed": 1}),
                  ("amplitude 0.01", {"noise.amplitude": 0.01, "noise.seed": 1}),
                  ("amplitude 0.03", {"noise.amplitude": 0.03, "noise.seed": 1})]],
}
QUICK_GROUPS = {
    "S2 k_lin 0.1": ["no feedback", "alpha 50, beta 1"],
    "S3 kappa": ["kappa 10 kBT", "kappa 90 kBT"],
    "S3 tension": ["lambda0 0.001", "lambda0 0.1"],
    "S4 noise": ["no noise", "amplitude 0.03"],
}


def draw(groups, quick):
    """Per group, the shapes at the end (one window and one colour scale for
    the whole figure) above z_max against t."""
    st = pl.style
    cols = 3
    rows = 2 * ((len(groups) + cols - 1) // cols)
    fig, ax = pl.new_panels(rows, cols, (6 * cols, 4.0 * rows))
    finals = [o[2]["final"] for out in groups.values() for o in out]
    window, clim = pl.shape_window(finals), pl.field_limits(finals)
    for j, (g, out) in enumerate(groups.items()):
        a_shape, a_time = ax[2 * (j // cols), j % cols], ax[2 * (j // cols) + 1, j % cols]
        pl.draw_shapes(a_shape, [o[2]["final"] for o in out],
                       [f"{_symbols(o[0])}\n$t$ = {o[2]['rows'][-1]['t']:g} s" for o in out],
                       f"{_symbols(g)}: shapes at the end", window=window, clim=clim, colorbar=j % cols == cols - 1)
        for k, (lab, _, res, n) in enumerate(out):
            pl.timecourse(a_time, res, "z_max", f"{_symbols(lab)} ({n['outcome']})", color=f"C{k}")
        pl.title(a_time, rf"{_symbols(g)}: $z_\mathrm{{max}}$")
        pl.legend(a_time)
    for j in range(len(groups), cols * rows // 2):
        ax[2 * (j // cols), j % cols].set_axis_off()
        ax[2 * (j // cols) + 1, j % cols].set_axis_off()
    fig.suptitle(f"Figs. S2-S4, WT PS kinetics: S2 at {pl.sym('linkers.zeta', S2_BASE['linkers.zeta'])}, "
                 f"{pl.sym('lipids.beta', S2_BETA)}; S3-S4 at {pl.sym('linkers.zeta', S34_BASE['linkers.zeta'])}, "
                 f"{pl.sym('linkers.stiffness', S34_BASE['linkers.stiffness'])}"
                 f"{pl.calibration_label()}{' [quick]' if quick else ''}; "
                 "all shapes in one window and one colour scale", fontsize=st.TITLE_SIZE + 1)
    return fig


#: The run labels' words and their symbols (style.SCENE_KEYS).
_WORDS = (("alpha", r"$\alpha$"), ("beta", r"$\beta$"), ("kappa", r"$\kappa$"), ("lambda0", r"$\lambda_0$"),
          ("kBT", r"$k_BT$"), ("k_lin", r"$k_\mathrm{lin}$"))


def _symbols(label):
    """A run's label with symbols for its parameters ("alpha 10, beta 1" -> "$\\alpha$ 10, $\\beta$ 1")."""
    for word, sym in _WORDS:
        label = label.replace(word, sym)
    return label


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    base = pl.base("ps", q)
    cache = {}  # identical scenes (the reference) run once
    groups = {}
    for g, items in GROUPS.items():
        chosen = [it for it in items if not q or it[0] in QUICK_GROUPS.get(g, ())]
        if not chosen:
            continue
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

    fig = draw(groups, q)
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    d = main()
    for g, out in d["groups"].items():
        for n in out:
            print(f"{g:12s} {n['label']:15s} {n['outcome']:<11} t_oh {pl.fmt(n['first_overhang_t'])} "
                  f"neck_end {pl.fmt(n['neck_final'])} z_max {n['z_max']:.1f} phi_pole {pl.fmt(n['phi_pole'])} "
                  f"phi_coat {pl.fmt(n.get('phi_coat_mean'))} t_end {n['t_end']:g} [{n['stop_reason']}]")
