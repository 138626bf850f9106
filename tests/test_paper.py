"""The paper-reproduction scripts (examples/paper) run in --quick mode.

Each script runs its scenes at low resolution into tmp_path, through
make_all.py (which is thereby tested); the assertions
are the qualitative physics its figure shows, not numbers: the quick mode is
too coarse for those (docs/paper.md has the full-mode measurements).
"""

import json
import math
import re

import numpy
import pytest

from energymin.scene import load_scene

from conftest import PAPER, load_script

FIGURES = ("calibrate_joint", "fig2", "fig3", "fig4", "fig5", "fig6", "figS")


def make_all():
    return load_script(PAPER / "make_all.py", "paper_make_all", add_folder_to_path=True)


def load(name):
    """One of the paper scripts as a module (its siblings importable)."""
    return load_script(PAPER / f"{name}.py", f"paper_{name}", add_folder_to_path=True)


def run(name, tmp_path):
    """One figure script in quick mode, through make_all (so make_all is run too),
    its figure checked by eye's rules (:func:`check_figure`)."""
    ma = make_all()
    timings = ma.main(["--quick", "-o", str(tmp_path), "--only", name])
    assert timings[name]["quick"] is True and timings[name]["wall_time_s"] > 0
    assert json.loads((tmp_path / "timings.json").read_text()) == timings
    png, js = tmp_path / f"{name}.png", tmp_path / f"{name}.json"
    assert png.stat().st_size > 20000
    data = json.loads(js.read_text())
    assert data["quick"] is True
    check_figure(ma.pl.DRAWN[name], shapes=name != "calibrate_joint")
    return data


# ---------------------------------------------------------------- the figures' looks
#: Names of the scripts' old labels that a reader could not decode: TOML and
#: code names instead of symbols, the seed's undefined z_c and phi_c, offsets.
RAW_NAMES = re.compile(r"\bphi_c\b|\bz_c\b|\bzeta\s*=|\bk_lin\b|\^2|\bphi\b|\boffset|exaggerated")


def _texts(fig):
    """(what, Text or Legend) of everything written on ``fig`` that a reader reads
    (tick labels only where their tick is inside the axis' view: only those are drawn)."""
    out = [("figure title", fig._suptitle)] if fig._suptitle is not None else []
    for sf in fig.subfigs:
        if sf._suptitle is not None:
            out.append(("panel title", sf._suptitle))
    for ax in fig.axes:
        if not (ax.get_visible() and ax.axison):
            continue  # a panel left empty (set_axis_off) shows nothing
        for t in (ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label,
                  ax.xaxis.get_offset_text(), ax.yaxis.get_offset_text()):
            out.append(("label", t))
        for k, (labels, lim) in enumerate(((ax.get_xticklabels(which="both"), ax.get_xlim()),
                                           (ax.get_yticklabels(which="both"), ax.get_ylim()))):
            lo, hi = sorted(lim)
            tol = 1e-9 * (hi - lo)
            out.extend(("tick", t) for t in labels if lo - tol <= t.get_position()[k] <= hi + tol)
        out.extend(("annotation", t) for t in ax.texts)
        if ax.get_legend() is not None:
            out.append(("legend", ax.get_legend()))
    return [(w, t) for w, t in out
            if t.get_visible() and (not hasattr(t, "get_text") or t.get_text().strip())]


def check_figure(fig, shapes=True):
    """What one sees of a paper figure, asserted after drawing it.

    With ``shapes`` (every figure but the calibration map) there is a shape
    panel, and every shape panel (x label "$r$ (nm)") is drawn at equal aspect (its box
    in pixels has its data window's shape); no label uses a code name the
    reader cannot decode (:data:`RAW_NAMES`, outside mathtext); nothing
    written on the figure leaves it (a cut title) or overlaps anything else
    written on it (titles, axis and tick labels, legends, annotations), and
    no legend covers another panel."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    shape_axes = [ax for ax in fig.axes if ax.get_xlabel() == "$r$ (nm)"]
    assert shape_axes or not shapes, "no shape panel"
    for ax in shape_axes:
        assert ax.get_aspect() == 1.0
        box = ax.get_window_extent(renderer)
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert box.height / box.width == pytest.approx((y1 - y0) / (x1 - x0), rel=0.02)
    texts = _texts(fig)
    words = [(w, t) for w, t in texts if hasattr(t, "get_text")]
    words += [("legend entry", t) for w, leg in texts if w == "legend" for t in leg.get_texts() + [leg.get_title()]]
    for w, t in words:
        plain = re.sub(r"\$[^$]*\$", "", t.get_text())
        assert not RAW_NAMES.search(plain), f"{w} {t.get_text()!r}"
    boxes = [(w, t, t.get_window_extent(renderer)) for w, t in texts]
    page = fig.bbox
    for w, t, b in boxes:
        assert b.x0 >= page.x0 - 1 and b.x1 <= page.x1 + 1 and b.y0 >= page.y0 - 1 and b.y1 <= page.y1 + 1, \
            f"{w} {getattr(t, 'get_text', lambda: 'legend')()!r} leaves the figure"
    shrunk = [(w, t, b.expanded(1.0, 1.0).shrunk(0.98, 0.9)) for w, t, b in boxes]
    for i in range(len(shrunk)):
        for j in range(i + 1, len(shrunk)):
            (wa, ta, ba), (wb, tb, bb) = shrunk[i], shrunk[j]
            assert not ba.overlaps(bb), (f"{wa} {getattr(ta, 'get_text', lambda: 'legend')()!r} overlaps "
                                        f"{wb} {getattr(tb, 'get_text', lambda: 'legend')()!r}")
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None:
            continue
        lb = leg.get_window_extent(renderer).shrunk(0.98, 0.98)
        for other in fig.axes:
            if other is not ax:
                assert not lb.overlaps(other.get_window_extent(renderer).shrunk(0.98, 0.98)), \
                    "a legend covers another panel"


def test_make_all_covers_every_script_and_every_scene_is_used():
    """make_all regenerates every figure script on disk, each has a test below,
    and every base scene in scenes/ is valid and used by some script."""
    on_disk = {p.stem for p in PAPER.glob("*.py")} - {"make_all", "paperlib"}
    assert on_disk == set(make_all().FIGURES) == set(FIGURES)
    sources = "".join(p.read_text() for p in PAPER.glob("*.py"))
    for toml in sorted((PAPER / "scenes").glob("*.toml")):
        load_scene(toml)
        assert f'pl.base("{toml.stem}"' in sources, f"{toml.name} is used by no script"


def _by(rows, **kw):
    return next(r for r in rows if all(r[k] == v for k, v in kw.items()))


def test_calibrate_joint_constraints(tmp_path):
    """The constraint functions on a point where the seed's statements hold and
    one where the Fig. 2 detachment fails (a Bell length too short)."""
    cj = load("calibrate_joint")
    d = run("calibrate_joint", tmp_path)
    pts = {(p["density"], p["bond_length"]): p for p in d["points"]}
    yes, no = pts[cj.QUICK_POINTS[0]], pts[cj.QUICK_POINTS[1]]
    assert yes["all_hold"], yes["verdicts"]
    assert not no["verdicts"]["detach_15pN"] and not no["verdicts"]["detach_10pN"]
    # the verdicts are physics: at 15 pN Bell's barrier is crossed at the yes point,
    # k_off = k_off0 exp(k_lin z delta / kBT) > k_on, i.e. k_lin z delta / kBT > ln(1/zeta),
    # and not at the no point, where phi_c stays near 1/(1 + zeta)
    kbt, k_lin, zeta = 4.14, 0.1, 0.001
    for pt, crossed in ((yes, True), (no, False)):
        z15 = pt["runs"]["force_15pN"]["pole_height_end"]
        assert (k_lin * z15 * pt["bond_length"] / kbt > math.log(1 / zeta)) is crossed
    assert no["runs"]["force_15pN"]["phi_pole_end"] > 0.9
    # the statements that do not involve detachment by a point force hold at both
    for key in ("incomplete_2pN", "wt_bud_0.01", "wt_bud_0.1", "wt_bud_1", "slow_shallow"):
        assert no["verdicts"][key], key
    # the chosen point is the one every base scene carries
    assert load("paperlib").calibration() == cj.CHOSEN


def test_calibrate_joint_replot_of_the_committed_scan(tmp_path):
    """--replot redraws the committed 62-point map from its JSON without solving:
    one panel per statement plus the three summaries, symbols not code names,
    nothing cut or overlapping, and the numbers written in the 'all hold' panel
    are the JSON's counts of statements that hold."""
    cj = load("calibrate_joint")
    committed = PAPER.parents[1] / "docs" / "figures" / "paper" / "calibrate_joint.json"
    data = cj.main(["--replot", str(committed), "-o", str(tmp_path)])
    assert (tmp_path / "calibrate_joint.png").stat().st_size > 20000
    assert not (tmp_path / "calibrate_joint.json").exists()
    fig = cj.pl.DRAWN["calibrate_joint"]
    check_figure(fig, shapes=False)
    drawn = [ax for ax in fig.axes if ax.axison]
    assert len(drawn) == len(cj.CONSTRAINTS) + 3
    everything = next(ax for ax in drawn if ax.get_title().startswith(f"all {len(cj.CONSTRAINTS)} hold"))
    written = {(round(t.get_position()[0], 12), t.get_position()[1]): int(t.get_text()) for t in everything.texts
               if t.get_text().isdigit() and t.get_ha() == "center"}
    counts = {(round(p["density"], 12), p["bond_length"]): sum(p["verdicts"].values()) for p in data["points"]}
    assert written and all(counts[pt] == n for pt, n in written.items())
    assert sum(p["all_hold"] for p in data["points"]) == sum(n == len(cj.CONSTRAINTS) for n in written.values())


def test_fig2_point_force(tmp_path):
    d = run("fig2", tmp_path)
    sw = d["sweep"]
    for s in sw:
        if s["converged"]:                                  # steady state: phi = phi_eq of its own z
            assert s["phi_pole"] == pytest.approx(s["phi_eq_of_own_z"], abs=0.02)
        else:                                               # only a detached tether above f0 may run away
            assert s["force"] > d["f0_pN"] and s["phi_pole"] < 0.1, s["stop_reason"]
    # zeta 0.001 (claim 2): 10 pN detaches the pole linkers, 2 pN does not
    assert _by(sw, zeta=0.001, force=10.0)["phi_pole"] < 0.1
    assert _by(sw, zeta=0.001, force=2.0)["phi_pole"] > 0.9
    # larger zeta, larger deformation and fewer bound linkers (below f0, where both are steady)
    lo, hi = _by(sw, zeta=0.001, force=2.0), _by(sw, zeta=1.0, force=2.0)
    assert hi["pole_height"] > lo["pole_height"] and hi["phi_pole"] < lo["phi_pole"]
    # without linkers, force control below f0 converges
    assert all(c["converged"] for c in d["no_linkers_force_control"] if c["force"] < d["f0_pN"])


NO_EQUILIBRIUM = "no equilibrium on this patch"


def test_fig3_pressure(tmp_path):
    d = run("fig3", tmp_path)
    sw = d["sweep"]
    # the seed's edge condition, the pressure on the coat only (scenes/pressure.toml)
    assert d["edge"] == "paper" and d["pressure_region_nm2"] == pytest.approx(50265.0)
    base = load_scene(PAPER / "scenes" / "pressure.toml")
    f0 = 2 * math.pi * math.sqrt(base.membrane.kappa * base.membrane.tension)
    for s in sw:
        # on the coat the load is at most p times the coat's flat area; below the
        # tether barrier f0 an equilibrium exists even once every linker has let go,
        # so each run reaches its steady state (under the seed's edge condition a
        # whole-patch bleb that lets go has none: docs/paper.md)
        assert s["pressure"] * base.pressure.area < f0
        assert s["converged"], s["stop_reason"]
        # the steady state is Bell's: phi at the pole is phi_eq of its own height
        assert s["phi_pole"] == pytest.approx(s["phi_eq_of_own_z"], abs=0.02)

    def gave_way(s):
        return s["phi_pole"] < 0.1 or NO_EQUILIBRIUM in s["stop_reason"]

    # the pressure at which the layer gives way rises as zeta falls
    first = {z: min((s["pressure"] for s in sw if s["zeta"] == z and gave_way(s)), default=None) for z in (0.01, 1.0)}
    assert first[1.0] is not None and (first[0.01] is None or first[0.01] >= first[1.0])
    # smaller zeta, smaller deformation (at every pressure)
    for p in (2e-5, 5e-5):
        assert _by(sw, zeta=0.01, pressure=p)["pole_height"] < _by(sw, zeta=1.0, pressure=p)["pole_height"]
    # where the layer holds, more pressure lowers phi and lifts the pole further
    for z in (0.01, 1.0):
        lo, hi = _by(sw, zeta=z, pressure=2e-5), _by(sw, zeta=z, pressure=5e-5)
        if not gave_way(hi):
            assert hi["phi_pole"] < lo["phi_pole"] and hi["pole_height"] > lo["pole_height"]
    # a bleb whose linkers let go stays finite: well inside the patch
    released = [s for s in sw if gave_way(s)]
    assert released and all(s["z_max"] < 0.1 * math.sqrt(base.membrane.area / math.pi) for s in released)


def test_fig4_ps_kinetics(tmp_path):
    d = run("fig4", tmp_path)
    runs = d["runs"]
    for z in (0.01, 1.0):
        wt, slow = _by(runs, preset="wt", zeta=z), _by(runs, preset="slow", zeta=z)
        assert wt["first_overhang_t"] is not None          # WT buds within 16 min
        assert slow["first_overhang_t"] is None            # slow stays a protrusion
        assert slow["z_max_480s"] < wt["z_max_480s"]


def test_fig5_linker_stiffness(tmp_path):
    d = run("fig5", tmp_path)
    runs = d["runs"]
    for z in (0.01, 1.0):                                   # stiffer linkers leave more unbound
        assert _by(runs, zeta=z, k_lin=0.5)["phi_coat_mean"] < _by(runs, zeta=z, k_lin=0.05)["phi_coat_mean"]


def test_fig6_ps_plus_loads(tmp_path):
    d = run("fig6", tmp_path)
    runs = d["runs"]
    assert all(r["zeta"] == 1.0 and r["k_lin"] == 0.1 for r in runs)   # the seed's Fig. 6 settings
    ps = _by(runs, load="PS")
    for load in ("PS + p", "PS + F"):
        r = _by(runs, load=load)
        if r["z_max_480s"] is None:     # stopped before 480 s: only a load without a steady state may
            assert NO_EQUILIBRIUM in r["stop_reason"] or r["stop_reason"].startswith("runaway"), r["stop_reason"]
        # larger, faster deformation: higher at 480 s (or when it stopped) than PS alone at 480 s
        z = r["z_max_480s"] if r["z_max_480s"] is not None else r["z_max"]
        assert z > ps["z_max_480s"]
        assert r["phi_coat_mean"] < 0.1                     # the load detaches the linkers under the coat


def test_figS_supplementary(tmp_path):
    d = run("figS", tmp_path)
    g = d["groups"]
    ten = {n["label"]: n for n in g["S3 tension"]}
    assert ten["lambda0 0.1"]["z_max_480s"] < ten["lambda0 0.001"]["z_max_480s"]   # tension opposes budding
    s2 = {n["label"]: n for n in g["S2 k_lin 0.1"]}
    assert all(n["changes"]["linkers.zeta"] == 1.0 for n in s2.values())          # the seed's S2 settings
    # alpha > beta: the scramblase speeds up where H > 0 (the bud), so the bud comes no later
    fb, ref = s2["alpha 50, beta 1"], s2["no feedback"]
    assert fb["first_overhang_t"] is not None and fb["first_overhang_t"] <= ref["first_overhang_t"]
    assert all(n["converged"] or n["pinch_off"] for grp in g.values() for n in grp)


def _cap(R, theta0, r_edge=2000.0, phi_top=0.2):
    """A spherical cap of radius R (nm) bulging to +z on a flat patch, with
    phi falling from 1 on the flat to phi_top at the pole."""
    t = numpy.linspace(0.0, theta0, 80)
    r_cap, z_cap = R * numpy.sin(t), R * (numpy.cos(t) - numpy.cos(theta0))
    r = numpy.concatenate([r_cap, numpy.linspace(r_cap[-1], r_edge, 60)[1:]])
    z = numpy.concatenate([z_cap, numpy.zeros(59)])
    s = numpy.concatenate([[0.0], numpy.cumsum(numpy.hypot(numpy.diff(r), numpy.diff(z)))])
    phi = 1.0 - (1.0 - phi_top) * z / z.max()
    return {"s": s, "r": r, "z": z, "phi": phi}


def test_draw_shapes_one_equal_aspect_window_sized_to_the_features():
    """Two buds of different size on a wide patch: one axes each, at equal
    aspect, in one window that holds both buds and the cortex but not the
    patch, one colour scale fitted to both and saying so, the panel's title
    above them; the figure passes the visual checks."""
    pl = load("paperlib")
    big, small = _cap(60.0, 2.2), _cap(40.0, 1.2, phi_top=0.6)
    fig, ax = pl.new_panels(1, 2, (12, 4))
    ax[0, 1].set_axis_off()
    axes, lc = pl.draw_shapes(ax[0, 0], [big, small], ["big", "small"], "(a) two buds")
    check_figure(fig)
    assert len(axes) == 2 and [a.get_title() for a in axes] == ["big", "small"]
    assert axes[0].get_xlim() == axes[1].get_xlim() and axes[0].get_ylim() == axes[1].get_ylim()
    (x0, x1), (y0, y1) = axes[0].get_xlim(), axes[0].get_ylim()
    width = max(sh["r"][sh["z"] > 0.5 * sh["z"].max()].max() for sh in (big, small))
    top = max(sh["z"].max() for sh in (big, small))
    assert x0 == -x1 and width < x1 < 5 * max(width, top) and x1 < 0.25 * 2000.0
    assert y0 < 0.0 and top < y1 < 5 * top
    phi = numpy.concatenate([big["phi"], small["phi"]])
    assert lc.get_clim() == pytest.approx((phi.min(), phi.max()))
    cbar = [a for a in fig.axes if a.get_ylabel().startswith(r"$\phi$")]
    assert len(cbar) == 1 and "fitted to the data" in cbar[0].get_ylabel()
    assert axes[0].figure._suptitle.get_text() == "(a) two buds"
    # a field fallen to practically nothing is shown from 0, not from 1e-150
    bare = dict(big, phi=numpy.where(big["z"] > 1.0, 1e-150, 0.9))
    assert pl.field_limits([bare]) == (0.0, pytest.approx(0.9))


def test_the_run_cache_reads_a_run_back_and_solves_a_changed_scene(tmp_path, monkeypatch):
    """A kinetics run written to the cache is read back equal (time series,
    final shape) without solving; a scene that differs in one key is solved."""
    pl = load("paperlib")
    monkeypatch.setitem(pl.CACHE, "folder", tmp_path)
    scene = pl.base("ps", True, {"time.duration": 240.0})
    first = pl.kinetics(scene)
    assert len(list(tmp_path.glob("*.json"))) == 1

    def solve_again(sc):
        raise AssertionError(f"solved again: {sc.name}")

    monkeypatch.setattr(pl, "_kinetics", solve_again)
    again = pl.kinetics(scene)
    assert again["rows"] == json.loads(json.dumps(first["rows"]))
    for key in ("r", "z", "phi"):
        numpy.testing.assert_array_equal(again["final"][key], first["final"][key])
    assert len(again["shapes"]) == len(first["shapes"]) and again["stop_reason"] == first["stop_reason"]
    with pytest.raises(AssertionError, match="solved again"):
        pl.kinetics(pl.base("ps", True, {"time.duration": 240.0, "linkers.zeta": 0.5}))
