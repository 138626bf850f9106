"""Seed Fig. 6: PS kinetics plus a pressure or plus a point force.

    python examples/paper/fig6.py [--quick] [-o OUTDIR]

The seed's settings: zeta = 1 and k_lin = 0.1 pN/nm (docs/paper.md, settings
table).  The scene is scenes/ps.toml (WT) with those two keys, alone, with the
Fig. 3 pressure p = 5e-5 pN/nm^2 (on the coat, as in Fig. 3), or with the
Fig. 2 point force F = 10 pN.
Panels: (a) the shape at the end of each run, coloured by phi; (b) z_max,
(c) phi at the pole and (d) the area-weighted mean phi on the coat against
time.  Writes fig6.png and fig6.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy  # noqa: E402

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "fig6"
#: the seed's Fig. 6 settings
SETTINGS = {"linkers.zeta": 1.0, "linkers.stiffness": 0.1}
#: Fig. 3's pressure where Fig. 3 puts it (scenes/pressure.toml: on the coat, docs/paper.md)
_P3 = pl.base("pressure", False).pressure
LOADS = {"PS": {}, "PS + p": {"pressure.value": 5e-5, "pressure.area": _P3.area},
         "PS + F": {"force.value": 10.0}}


def coat_phi_series(res, area):
    """(t, area-weighted mean phi over the coat) of the saved shapes."""
    out = []
    for sh in res["shapes"]:
        if sh.get("phi") is None:
            continue
        out.append((sh["t"], pl.coat_mean({k: numpy.asarray(sh[k], float) for k in ("r", "z", "phi")}, "phi", area)))
    return out


def draw(runs, nums, base, quick):
    """The figure: (a) the shapes at the end; (b) z_max, (c) pole phi and (d)
    mean coat phi against t."""
    st = pl.style
    fig, ax = pl.new_panels(2, 2, (12, 9))
    # the buds and the tether differ 10x in height: two windows, one colour scale
    sub = ax[0, 0].figure
    ax[0, 0].remove()
    buds, pulled = [ld for ld in LOADS if "force.value" not in LOADS[ld]], [ld for ld in LOADS if "force.value" in LOADS[ld]]
    clim = pl.field_limits([runs[ld]["final"] for ld in LOADS])
    left, right = sub.subfigures(1, 2, width_ratios=[2, 1.3])
    for part, loads, head in ((left, buds, "(a) shapes at the end"), (right, pulled, "(a') its own window")):
        pl.draw_shapes(part.subplots(), [runs[ld]["final"] for ld in loads],
                       [f"{ld}\n$t$ = {runs[ld]['rows'][-1]['t']:g} s" for ld in loads], head, clim=clim,
                       colorbar=part is right)
    for k, (load, res) in enumerate(runs.items()):
        n = nums[k]
        lab = f"{load} ({n['outcome']}" + (f" at {n['first_overhang_t']:g} s)" if n["first_overhang_t"] else ")")
        pl.timecourse(ax[0, 1], res, "z_max", lab, color=f"C{k}")
        pl.timecourse(ax[1, 0], res, "phi_pole", load, color=f"C{k}")
        ser = coat_phi_series(res, base.curvature.area)
        ax[1, 1].plot([t for t, _ in ser], [v for _, v in ser], "o-", ms=3, color=f"C{k}", label=load)
    pl.title(ax[0, 1], r"(b) $z_\mathrm{max}$")
    ax[0, 1].set_yscale("log")
    pl.title(ax[1, 0], r"(c) $\phi_\mathrm{pole}$")
    ax[1, 0].set_ylim(-0.02, 1.02)
    pl.title(ax[1, 1], r"(d) mean $\phi$ on the coat (saved shapes)")
    ax[1, 1].set(xlabel=st.label("t"), ylabel=r"mean $\phi$ on the coat", ylim=(-0.02, 1.02))
    pl.legend(ax[0, 1], loc="lower right")
    for a in (ax[1, 0], ax[1, 1]):
        pl.legend(a)
    p3 = LOADS["PS + p"]
    fig.suptitle(f"Fig. 6: WT PS kinetics plus a pressure ({pl.sym('pressure.value', p3['pressure.value'])} on the "
                 f"coat) or a point force ({pl.sym('force.value', LOADS['PS + F']['force.value'])}):\n"
                 f"{pl.sym('linkers.zeta', base.linkers.zeta)}, {pl.sym('linkers.stiffness', base.linkers.stiffness)}"
                 f"{pl.calibration_label()}{' [quick]' if quick else ''}; "
                 r"$\phi_\mathrm{pole}$: bound linker fraction at the pole (the seed's $\phi_c$)",
                 fontsize=st.TITLE_SIZE + 1)
    return fig


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    base = pl.base("ps", q, SETTINGS)
    runs, nums = {}, []
    for load, ch in LOADS.items():
        sc = with_changes(base, ch)
        res = pl.kinetics(sc)
        runs[load] = res
        n = pl.ps_numbers(res, sc)
        n.update({"zeta": sc.linkers.zeta, "k_lin": sc.linkers.stiffness, "load": load, "outcome": pl.outcome(n)})
        nums.append(n)
    data["runs"] = nums
    data["loads"] = LOADS
    data["settings"] = SETTINGS

    fig = draw(runs, nums, base, q)
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    from fig4 import report

    report(main(), keys=("load",))
