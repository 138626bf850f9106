"""Seed Fig. 3: a uniform pressure on a membrane held by linkers.

    python examples/paper/fig3.py [--quick] [-o OUTDIR] [--edge paper|frame] [--pressure-area A|patch]

The pressure acts where the base scene says (scenes/pressure.toml: on the
coat area only, ``[pressure] area``, under the seed's edge condition; the
reasons are in docs/paper.md, "Fig. 3: where the pressure acts").
Panels: (a) shapes after 16 min at p = 5e-5 pN/nm^2 for zeta = 0.001-1,
coloured by phi; (b, c) phi and height at the pole against time at 5e-5;
(d) phi at the pole against time at zeta = 0.01 for rising pressure;
(e) pole height and (f) phi_c after 16 min against p, with the uncoupled Bell
steady state phi_eq(z) at the linker-only height z = p/(rho k_lin phi) dashed.
``--edge`` and ``--pressure-area`` (nm^2, or ``patch`` for the whole patch)
replace the base scene's edge condition and pressure region, to compare the
alternatives (docs/paper.md); the gallery uses the scene's own.
Writes fig3.png and fig3.json.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy  # noqa: E402

import paperlib as pl  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

STEM = "fig3"
P0 = 5e-5


def half_time(res):
    """Time at which phi_pole has made half of its total fall (None without a fall)."""
    phi = numpy.array([r["phi_pole"] for r in res["rows"]], float)
    t = numpy.array([r["t"] for r in res["rows"]], float)
    drop = phi[0] - phi[-1]
    if drop < 1e-3:
        return None
    k = int(numpy.flatnonzero(phi <= phi[0] - 0.5 * drop)[0])
    return float(t[k])


def sphericity(final):
    """Relative spread std(H)/mean(H) over the lifted part (z > z_max/2)."""
    z, H = final["z"], final["H"]
    up = z > 0.5 * z.max()
    if up.sum() < 3 or z.max() <= 0:
        return None
    return float(numpy.std(H[up]) / abs(numpy.mean(H[up])))


def uncoupled_phi(p, scene):
    """phi_eq at the height a rigid flat membrane would take on the springs alone:
    z = p / (rho k_lin phi), solved with phi = phi_eq(z) by bisection; 0 if no root
    (the springs cannot hold the pressure)."""
    lk = scene.linkers
    k = lk.density * lk.stiffness

    def g(phi):
        return phi - pl.phi_eq(p / (k * max(phi, 1e-12)), scene)

    lo, hi = 1e-9, 1.0 / (1.0 + lk.zeta)
    if g(hi) < 0:
        return 0.0
    # largest root: scan down from phi_eq(0)
    grid = numpy.linspace(hi, 1e-6, 400)
    vals = numpy.array([g(x) for x in grid])
    neg = numpy.flatnonzero(vals < 0)
    if neg.size == 0:
        return 0.0
    a, b = grid[neg[0]], grid[neg[0] - 1]
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if g(m) < 0 else (a, m)
    return float(0.5 * (a + b))


def _options(ap):
    ap.add_argument("--edge", choices=("paper", "frame"), default=None,
                    help="membrane.edge instead of the base scene's")
    ap.add_argument("--pressure-area", default=None,
                    help="pressure.area in nm^2 instead of the base scene's, or 'patch' (the whole patch)")


def scene_changes(args):
    """The base-scene changes that --edge and --pressure-area ask for."""
    ch = {}
    if args.edge is not None:
        ch["membrane.edge"] = args.edge
    if args.pressure_area is not None:
        area = pl.base("pressure", args.quick).membrane.area
        try:
            ch["pressure.area"] = area if args.pressure_area == "patch" else float(args.pressure_area)
        except ValueError:
            raise SystemExit(f"fig3.py: --pressure-area {args.pressure_area!r} is not a number (nm^2) or 'patch'")
        if not ch["pressure.area"] > 0:
            raise SystemExit("fig3.py: --pressure-area must be > 0 nm^2")
    return ch


def draw(runs, sweep, fine, zetas, pressures, base, where, quick):
    """The figure: (a) shapes at 5e-5, (b, c) pole phi and height against t,
    (d) the 2 s rate check, (e, f) pole height and phi after 16 min against p."""
    st = pl.style
    fig, ax = pl.new_panels(2, 3, (15, 9))
    sel = [runs[(z, P0)] for z in zetas]
    pl.draw_shapes(ax[0, 0], [r["final"] for r in sel],
                   [f"{pl.sym('linkers.zeta', z)}\n{st.symbol('pole_height')} = {r['rows'][-1]['pole_height']:.3g} nm"
                    for z, r in zip(zetas, sel)],
                   f"(a) shapes at {pl.sym('pressure.value', P0)}, $t$ = 16 min, in one window")
    for z, r in zip(zetas, sel):
        pl.timecourse(ax[0, 1], r, "phi_pole", pl.sym("linkers.zeta", z))
        pl.timecourse(ax[0, 2], r, "pole_height", pl.sym("linkers.zeta", z))
    pl.title(ax[0, 1], rf"(b) $\phi_\mathrm{{pole}}$ at {pl.sym('pressure.value', P0)}")
    ax[0, 1].set_ylim(-0.02, 1.02)
    pl.title(ax[0, 2], rf"(c) $z_\mathrm{{pole}}$ at {pl.sym('pressure.value', P0)}")
    ax[0, 2].set_yscale("log")
    pl.legend(ax[0, 1], outside=True)
    pl.legend(ax[0, 2], outside=True)
    for p, r in fine.items():
        pl.timecourse(ax[1, 0], r, "phi_pole", f"{p:g}")
    pl.title(ax[1, 0], rf"(d) $\phi_\mathrm{{pole}}$ at $\zeta$ = 1, 2 s steps")
    pl.legend(ax[1, 0], title=st.label("pressure.value"), title_fontsize=st.NOTE_SIZE - 1)
    for k, z in enumerate(zetas):
        rows = [s for s in sweep if s["zeta"] == z]
        col = f"C{k}"
        ax[1, 1].plot([s["pressure"] for s in rows], [s["pole_height"] for s in rows], "o-", color=col,
                      label=pl.sym("linkers.zeta", z))
        ax[1, 2].plot([s["pressure"] for s in rows], [s["phi_pole"] for s in rows], "o-", color=col,
                      label=pl.sym("linkers.zeta", z))
        sc = with_changes(base, {"linkers.zeta": z})
        pg = numpy.linspace(min(pressures), max(pressures), 60)
        ax[1, 2].plot(pg, [uncoupled_phi(p, sc) for p in pg], "--", color=col)
    ax[1, 2].plot([], [], "--", color="0.3", label="uncoupled: a flat\nmembrane on the springs")
    pl.title(ax[1, 1], r"(e) $z_\mathrm{pole}$ after 16 min")
    ax[1, 1].set(xlabel=st.label("pressure.value"), ylabel=st.label("pole_height"), yscale="log")
    pl.title(ax[1, 2], r"(f) $\phi_\mathrm{pole}$ after 16 min")
    ax[1, 2].set(xlabel=st.label("pressure.value"), ylabel=st.label("phi_pole"), ylim=(-0.02, 1.02))
    for a in (ax[1, 1], ax[1, 2]):
        a.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
    pl.legend(ax[1, 1], outside=True)
    pl.legend(ax[1, 2], outside=True)
    region = "the whole patch" if where == "whole patch" else f"the coat ($a$ < {base.pressure.area:g} nm$^2$)"
    fig.suptitle(f"Fig. 3: a pressure on {region} with linkers, edge {base.membrane.edge}: "
                 f"{pl.sym('membrane.kappa_kBT', base.membrane.kappa / pl.KBT)}, "
                 f"{pl.sym('membrane.tension', base.membrane.tension)}, "
                 f"{pl.sym('linkers.stiffness', base.linkers.stiffness)}"
                 f"{pl.calibration_label()}, patch {base.membrane.area:g} nm$^2$"
                 f"{' [quick]' if quick else ''}\n{pl.POLE_NOTE}", fontsize=pl.style.TITLE_SIZE + 1)
    return fig


def main(argv=None):
    args = pl.parse_args(__doc__, argv, extra=_options)
    q = args.quick
    data = pl.header(args, STEM)
    zetas = (0.01, 1.0) if q else pl.ZETAS
    pressures = (2e-5, P0) if q else (1e-5, 2e-5, 3e-5, 5e-5, 7e-5, 1e-4)
    data["changes"] = scene_changes(args)
    for opt, val in (("--edge", args.edge), ("--pressure-area", args.pressure_area)):
        if val is not None:
            data["command"] += f" {opt} {val}"
    base = pl.base("pressure", q, data["changes"])
    runs = {}
    for zeta in zetas:
        for p in pressures:
            runs[(zeta, p)] = pl.kinetics(with_changes(base, {"linkers.zeta": zeta, "pressure.value": p}))
    sweep = []
    for (zeta, p), res in runs.items():
        sc = with_changes(base, {"linkers.zeta": zeta})
        n = pl.numbers(res)
        n.update({"zeta": zeta, "pressure": p, "phi_half_time_s": half_time(res),
                  "H_spread_lifted": sphericity(res["final"]),
                  "phi_eq_of_own_z": float(pl.phi_eq(n["pole_height"], sc)),
                  "phi_uncoupled": uncoupled_phi(p, sc),
                  "phi_pole_initial": res["rows"][0]["phi_pole"]})
        sweep.append(n)
    data["sweep"] = sweep
    detach = {}
    for z in zetas:
        off = [s["pressure"] for s in sweep if s["zeta"] == z and s["phi_pole"] < 0.1]
        detach[str(z)] = min(off) if off else None
    data["detach_pressure_phi_below_0.1"] = detach
    # how fast phi falls: the detaching zeta = 1 runs again, first 2 min in 2 s steps
    fine_p = (5e-5,) if q else (3e-5, 5e-5, 1e-4)
    fine = {}
    for p in fine_p:
        sc = with_changes(base, {"linkers.zeta": 1.0, "pressure.value": p, "time.duration": 120.0,
                                 "time.step": 20.0 if q else 2.0})
        fine[p] = pl.kinetics(sc)
    data["fine_zeta1"] = [{"pressure": p, "phi_half_time_s": half_time(r),
                           "t_phi_below_0.1": next((row["t"] for row in r["rows"] if row["phi_pole"] < 0.1), None),
                           "converged": r["ok"]} for p, r in fine.items()]

    pr = base.pressure
    where = "whole patch" if pr.area is None or pr.area >= base.membrane.area else f"on a < {pr.area:g} nm^2"
    data["pressure_region_nm2"] = None if where == "whole patch" else pr.area
    data["edge"] = base.membrane.edge
    fig = draw(runs, sweep, fine, zetas, pressures, base, where, q)
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    d = main()
    for s in d["sweep"]:
        print(f"zeta {s['zeta']:<6g} p {s['pressure']:<7g} z_c {s['pole_height']:9.1f} phi_c {s['phi_pole']:.4f} "
              f"t_half {s['phi_half_time_s']} Hspread {pl.fmt(s['H_spread_lifted'])} {s['stop_reason']}")
    print("detachment pressure:", d["detach_pressure_phi_below_0.1"])
    print("zeta = 1, 2 s steps:", d["fine_zeta1"])
