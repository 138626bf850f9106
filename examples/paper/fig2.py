"""Seed Fig. 2: a point force at the pole of a membrane held by linkers.

    python examples/paper/fig2.py [--quick] [-o OUTDIR]

Panels: (a) shapes after 16 min at 10 pN for zeta = 0.001-1, coloured by phi;
(b, c) phi and height at the pole against time at 10 pN; (d) phi at the pole
against time at zeta = 0.001 for rising force; (e) pole height z_c against
force (coupled model after 16 min, and the linker-free membrane: force control
below f0 = 2 pi sqrt(kappa lambda0), pole-height control for the tether branch,
Derenyi et al. 2002); (f) phi_c against force, with the uncoupled Bell steady
state phi_eq(f = F) dashed.  Writes fig2.png and fig2.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy  # noqa: E402

import paperlib as pl  # noqa: E402
from energymin.physics import closed_forms  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "fig2"


def relax_time(res, frac=0.05):
    """First time phi_pole is within frac of its total change from the final value."""
    phi = numpy.array([r["phi_pole"] for r in res["rows"]], float)
    t = numpy.array([r["t"] for r in res["rows"]], float)
    change = abs(phi[0] - phi[-1])
    if change < 1e-6:
        return 0.0
    inside = numpy.abs(phi - phi[-1]) <= frac * change
    # first index after which it stays inside
    for k in range(len(t)):
        if inside[k:].all():
            return float(t[k])
    return float(t[-1])


def draw(runs, sweep, fc, pc, zetas, forces, base, f0, quick):
    """The figure: (a) shapes at 10 pN, (b, c) pole phi and height against t,
    (d) pole phi at the smallest zeta for every force, (e, f) pole height and
    phi after 16 min against F."""
    st = pl.style
    fig, ax = pl.new_panels(2, 3, (15, 9))
    F10 = 10.0
    sel = [runs[(z, F10)] for z in zetas]
    ends = sorted({r["rows"][-1]["t"] for r in sel})
    when = f"$t$ = {ends[0]:g} s" if len(ends) == 1 else "at the end of each run"
    pl.draw_shapes(ax[0, 0], [r["final"] for r in sel],
                   [f"{pl.sym('linkers.zeta', z)}\n{r['rows'][-1]['pole_height']:.0f} nm" for z, r in zip(zetas, sel)],
                   f"(a) shapes at {pl.sym('force.value', F10)}, {when};\n"
                   f"{st.symbol('pole_height')} above each"
                   + (" (every run stopped on a runaway)" if all(r["stop_reason"].startswith("runaway") for r in sel)
                      else ""))
    for z, r in zip(zetas, sel):
        pl.timecourse(ax[0, 1], r, "phi_pole", pl.sym("linkers.zeta", z))
        pl.timecourse(ax[0, 2], r, "pole_height", pl.sym("linkers.zeta", z))
    pl.title(ax[0, 1], rf"(b) $\phi_\mathrm{{pole}}$ at {pl.sym('force.value', F10)}")
    ax[0, 1].set_ylim(-0.02, 1.02)
    pl.title(ax[0, 2], rf"(c) $z_\mathrm{{pole}}$ at {pl.sym('force.value', F10)}")
    pl.legend(ax[0, 1], outside=True)
    pl.legend(ax[0, 2], outside=True)
    for F in forces:
        pl.timecourse(ax[1, 0], runs[(zetas[0], F)], "phi_pole", f"{F:g}")
    pl.title(ax[1, 0], rf"(d) $\phi_\mathrm{{pole}}$ at {pl.sym('linkers.zeta', zetas[0])}")
    pl.legend(ax[1, 0], outside=True, title=st.label("force.value"), title_fontsize=st.NOTE_SIZE - 1)
    for k, z in enumerate(zetas):
        rows = [s for s in sweep if s["zeta"] == z]
        col = f"C{k}"
        ax[1, 1].plot([s["force"] for s in rows], [s["pole_height"] for s in rows], "o-", color=col,
                      label=pl.sym("linkers.zeta", z))
        ax[1, 2].plot([s["force"] for s in rows], [s["phi_pole"] for s in rows], "o-", color=col,
                      label=pl.sym("linkers.zeta", z))
        bad = [s for s in rows if not s["converged"]]
        for a, key in ((ax[1, 1], "pole_height"), (ax[1, 2], "phi_pole")):
            a.plot([s["force"] for s in bad], [s[key] for s in bad], "kx", ms=9, mew=1.8,
                   label="runaway or failed\n(last step)" if k == len(zetas) - 1 and bad else None)
        fgrid = numpy.linspace(0, max(forces), 200)
        ax[1, 2].plot(fgrid, pl.phi_eq_force(fgrid, with_changes(base, {"linkers.zeta": z})), "--", color=col)
    ax[1, 2].plot([], [], "--", color="0.3", label=r"uncoupled $\phi_\mathrm{eq}(f = F)$")
    ok = [c for c in fc if c["converged"] and c["force"] < f0]
    ax[1, 1].plot([c["force"] for c in ok], [c["pole_height"] for c in ok], "ks", mfc="none",
                  label="no linkers,\nforce control")
    pcs = [c for c in pc if c["converged"]]
    ax[1, 1].plot([c["pole_force"] for c in pcs], [c["height"] for c in pcs], "k:", marker="^", mfc="none",
                  label="no linkers,\npole-height control")
    ax[1, 1].axvline(f0, **{**st.MARK, "color": "0.5"},
                     label=rf"$f_0 = 2\pi\sqrt{{\kappa\lambda_0}}$" + f" = {f0:.2f} pN")
    rp = (base.membrane.area / numpy.pi) ** 0.5
    ax[1, 1].axhline(rp, **{**st.MARK, "ls": ":"}, label=f"flat patch radius\n{rp:.0f} nm")
    pl.title(ax[1, 1], r"(e) $z_\mathrm{pole}$ at the end of the run")
    ax[1, 1].set(xlabel=st.label("force.value"), ylabel=st.label("pole_height"), yscale="log")
    pl.legend(ax[1, 1], outside=True)
    pl.title(ax[1, 2], r"(f) $\phi_\mathrm{pole}$ at the end of the run")
    ax[1, 2].set(xlabel=st.label("force.value"), ylabel=st.label("phi_pole"), ylim=(-0.02, 1.02))
    pl.legend(ax[1, 2], outside=True)
    fig.suptitle("Fig. 2: a point force at the pole, with linkers: "
                 f"{pl.sym('membrane.kappa_kBT', base.membrane.kappa / pl.KBT)}, "
                 f"{pl.sym('membrane.tension', base.membrane.tension)}, "
                 f"{pl.sym('linkers.stiffness', base.linkers.stiffness)}"
                 f"{pl.calibration_label()}{' [quick]' if quick else ''}; 16 min or until a runaway\n"
                 f"{pl.POLE_NOTE}", fontsize=st.TITLE_SIZE + 1)
    return fig


def main(argv=None):
    args = pl.parse_args(__doc__, argv)
    q = args.quick
    data = pl.header(args, STEM)
    zetas = (0.001, 1.0) if q else pl.ZETAS
    forces = (2.0, 10.0) if q else (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0)
    base = pl.base("force", q)
    kappa, lam = base.membrane.kappa, base.membrane.tension
    f0 = closed_forms.tether_force(kappa, lam)
    data["f0_pN"] = f0
    data["tether_radius_nm"] = closed_forms.tether_radius(kappa, lam)

    # force x zeta, 16 min of kinetics each
    runs = {}
    for zeta in zetas:
        for F in forces:
            sc = with_changes(base, {"linkers.zeta": zeta, "force.value": F})
            runs[(zeta, F)] = pl.kinetics(sc)
    sweep = []
    for (zeta, F), res in runs.items():
        n = pl.numbers(res)
        sc = with_changes(base, {"linkers.zeta": zeta})
        n.update({"zeta": zeta, "force": F,
                  "phi_eq_of_own_z": float(pl.phi_eq(n["pole_height"], sc)),
                  "phi_eq_uncoupled": float(pl.phi_eq_force(F, sc)),
                  "phi_relax_time_s": relax_time(res),
                  "phi_pole_initial": res["rows"][0]["phi_pole"]})
        lk = sc.linkers
        koff = lk.zeta * lk.k_on * numpy.exp(lk.stiffness * n["pole_height"] * lk.bond_length / pl.KBT)
        n["linker_time_s_at_end"] = float(1.0 / (lk.k_on + koff))
        n["pole_height_480s"] = pl.at_time(res, 480.0, "pole_height")
        sweep.append(n)
    data["sweep"] = sweep
    data["patch_radius_nm"] = (base.membrane.area / numpy.pi) ** 0.5

    # zeta = 1 above ~10 pN: is the tether still growing, and does its growth
    # rate depend on the time step (quasi-static splitting)?
    growth = []
    Fg = 10.0 if q else 12.0
    for dt in ((60.0, 120.0) if q else (10.0, 20.0)):
        sc = with_changes(base, {"linkers.zeta": 1.0, "force.value": Fg, "time.duration": 400.0 if not q else 240.0,
                                 "time.step": dt})
        res = pl.kinetics(sc)
        h = [(r["t"], r["pole_height"]) for r in res["rows"]]
        rate = (h[-1][1] - h[len(h) // 2][1]) / (h[-1][0] - h[len(h) // 2][0])
        growth.append({"force": Fg, "step_s": dt, "pole_height_vs_t": h, "late_growth_nm_per_s": rate,
                       "converged": res["ok"]})
    data["tether_growth_zeta1"] = growth

    # the linker-free membrane (pure bending and tension)
    free = with_changes(base, {"linkers": None, "time": None})
    fc = []
    for F in ((1.0, 3.0) if q else (0.5, 1.0, 2.0, 3.0, 3.5, 10.0, 15.0)):
        # above f0 there is no static equilibrium: cap the iterations so the
        # failure is reported quickly (maxiter is a cost limit, not physics)
        cap = {} if F < f0 else {"solver.maxiter": 3000}
        eq = pl.solve(with_changes(free, {"force.value": F, **cap}))
        fc.append({"force": F, "converged": bool(eq.converged), "pole_height": eq.pole_height,
                   "message": eq.message})
    data["no_linkers_force_control"] = fc
    pc = []
    for h in ((200.0, 1000.0) if q else (50.0, 150.0, 300.0, 600.0, 1000.0, 1500.0, 2000.0, 3000.0)):
        eq = pl.solve(with_changes(free, {"force": None, "pole.height": h}))
        pc.append({"height": h, "converged": bool(eq.converged), "pole_force": eq.pole_force})
    data["no_linkers_pole_control"] = pc

    fig = draw(runs, sweep, fc, pc, zetas, forces, base, f0, q)
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    d = main()
    for s in d["sweep"]:
        print(f"zeta {s['zeta']:<6g} F {s['force']:<5g} z_c {s['pole_height']:9.1f} phi_c {s['phi_pole']:.4f} "
              f"phi_eq(F) {s['phi_eq_uncoupled']:.4f} relax {s['phi_relax_time_s']:g} s  {s['stop_reason']}")
    print("tether growth:", [(g["step_s"], round(g["late_growth_nm_per_s"], 2)) for g in d["tether_growth_zeta1"]])
    print("no linkers, force control:", [(c["force"], c["converged"], round(c["pole_height"], 1))
                                         for c in d["no_linkers_force_control"]])
    print("no linkers, pole control:", [(c["height"], c["converged"], round(c["pole_force"], 3))
                                        for c in d["no_linkers_pole_control"]])
