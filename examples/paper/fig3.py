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

    fig, ax = pl.new_figure(2, 3, (15, 8.5))
    sel = [runs[(z, P0)] for z in zetas]
    lc = pl.draw_shapes(ax[0, 0], [r["final"] for r in sel], [f"zeta={z:g}" for z in zetas])
    if lc is not None:
        fig.colorbar(lc, ax=ax[0, 0], shrink=0.7).set_label("phi")
    ax[0, 0].set_title("(a) p = 5e-5 pN/nm^2, t = 16 min")
    for z, r in zip(zetas, sel):
        pl.timecourse(ax[0, 1], r, "phi_pole", f"zeta={z:g}")
        pl.timecourse(ax[0, 2], r, "pole_height", f"zeta={z:g}")
    ax[0, 1].set(title="(b) phi at the pole, 5e-5", xlabel="t (s)", ylabel="phi_c", ylim=(-0.02, 1.02))
    ax[0, 2].set(title="(c) pole height, 5e-5", xlabel="t (s)", ylabel="z_c (nm)", yscale="log")
    ax[0, 1].legend(fontsize=8)
    for p, r in fine.items():
        pl.timecourse(ax[1, 0], r, "phi_pole", f"{p:g}")
    ax[1, 0].set(title="(d) phi at the pole, zeta = 1, 2 s steps", xlabel="t (s)", ylabel="phi_c")
    ax[1, 0].legend(fontsize=7, title="p (pN/nm^2)")
    for k, z in enumerate(zetas):
        rows = [s for s in sweep if s["zeta"] == z]
        col = f"C{k}"
        ax[1, 1].plot([s["pressure"] for s in rows], [s["pole_height"] for s in rows], "o-", color=col,
                      label=f"zeta={z:g}")
        ax[1, 2].plot([s["pressure"] for s in rows], [s["phi_pole"] for s in rows], "o-", color=col,
                      label=f"zeta={z:g}")
        sc = with_changes(base, {"linkers.zeta": z})
        pg = numpy.linspace(min(pressures), max(pressures), 60)
        ax[1, 2].plot(pg, [uncoupled_phi(p, sc) for p in pg], "--", color=col)
    ax[1, 1].set(title="(e) pole height after 16 min", xlabel="p (pN/nm^2)", ylabel="z_c (nm)", yscale="log")
    ax[1, 2].set(title="(f) phi_c (dashed: uncoupled, flat membrane on springs)", xlabel="p (pN/nm^2)",
                 ylabel="phi_c", ylim=(-0.02, 1.02))
    ax[1, 1].legend(fontsize=7)
    pr = base.pressure
    where = "whole patch" if pr.area is None or pr.area >= base.membrane.area else f"on a < {pr.area:g} nm^2"
    data["pressure_region_nm2"] = None if where == "whole patch" else pr.area
    data["edge"] = base.membrane.edge
    fig.suptitle(f"Fig. 3: pressure ({where}, edge {base.membrane.edge}) with linkers (kappa 90 kBT, "
                 "lambda0 0.001 pN/nm, k_lin 0.1 pN/nm"
                 f"{pl.calibration_label()}, patch 4e7 nm^2){' [quick]' if q else ''}")
    pl.save(fig, args.output, STEM, data)
    return data


if __name__ == "__main__":
    d = main()
    for s in d["sweep"]:
        print(f"zeta {s['zeta']:<6g} p {s['pressure']:<7g} z_c {s['pole_height']:9.1f} phi_c {s['phi_pole']:.4f} "
              f"t_half {s['phi_half_time_s']} Hspread {pl.fmt(s['H_spread_lifted'])} {s['stop_reason']}")
    print("detachment pressure:", d["detach_pressure_phi_below_0.1"])
    print("zeta = 1, 2 s steps:", d["fine_zeta1"])
