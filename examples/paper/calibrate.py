"""The calibration of the linker density rho used by every paper scene.

    python examples/paper/calibrate.py [--quick] [-o OUTDIR]

The seed states neither the linker density nor the Bell length.  The paper
set fixes delta = 0.5 nm (the package default, docs/model.md) and picks rho
from one criterion: the seed's Fig. 4 wild-type bud at zeta = 0.1
(scenes/ps.toml, k_lin 0.05 pN/nm) must overhang within the 16 min run.
This script scans rho over 1e-6 to 4e-4 /nm^2 on that scene and reports, for
each density, whether and when the bud overhangs; rho = 1e-5 /nm^2 (the value
examples/wt_bud found) is then used unchanged in every figure.  Writes
calibrate.png and calibrate.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "calibrate"
CHOSEN = 1e-5


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    dens = (1e-5, 4e-4) if q else (1e-6, 3e-6, 1e-5, 2e-5, 3e-5, 5e-5, 1e-4, 4e-4)
    base = pl.base("ps", q)
    assert base.linkers.density == CHOSEN, "scenes/ps.toml must carry the chosen density"
    out, runs = [], {}
    for rho in dens:
        sc = with_changes(base, {"linkers.density": rho})
        res = pl.kinetics(sc)
        runs[rho] = res
        n = pl.ps_numbers(res, sc)
        n.update({"density": rho, "outcome": pl.outcome(n)})
        out.append(n)
    data["scan"] = out
    data["chosen_density"] = CHOSEN
    budding = [n["density"] for n in out if n["first_overhang_t"] is not None]
    data["largest_budding_density"] = max(budding) if budding else None
    data["smallest_non_budding_density"] = min((n["density"] for n in out if n["first_overhang_t"] is None),
                                               default=None)

    fig, ax = pl.new_figure(1, 2, (14, 4.5))
    lc = pl.draw_shapes(ax[0, 0], [runs[r]["final"] for r in dens],
                        [f"{r:g}\nt={runs[r]['rows'][-1]['t']:g}s" for r in dens])
    if lc is not None:
        fig.colorbar(lc, ax=ax[0, 0], shrink=0.7).set_label("phi")
    ax[0, 0].set_title("shape at the end, by linker density (1/nm^2)")
    for k, r in enumerate(dens):
        pl.timecourse(ax[0, 1], runs[r], "z_max", f"rho={r:g}", color=f"C{k % 10}")
    ax[0, 1].set(title="z_max (WT, zeta 0.1, k_lin 0.05 pN/nm)", xlabel="t (s)", ylabel="z_max (nm)")
    ax[0, 1].legend(fontsize=7)
    fig.suptitle(f"Linker-density calibration: chosen rho = {CHOSEN:g} /nm^2{' [quick]' if q else ''}")
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    from fig4 import report

    d = main()
    report({"runs": d["scan"]}, keys=("density",))
    print("largest budding density:", d["largest_budding_density"],
          "smallest non-budding:", d["smallest_non_budding_density"])
