import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.collections import LineCollection

from energymin.output import folders, formats
from energymin.output.names import MARKER_FILE
from energymin.output import plot
from energymin.output.runs import read_run


def cap_profile(R=60.0, theta0=2.0, r_edge=2000.0, n_cap=80, n_flat=60):
    """A spherical cap of radius R bulging to +z (overhang when theta0 > pi/2), sitting
    on a flat patch of radius r_edge at z = 0."""
    t = np.linspace(0.0, theta0, n_cap)
    zc = -R * np.cos(theta0)
    r_cap, z_cap = R * np.sin(t), zc + R * np.cos(t)
    r_flat = np.linspace(r_cap[-1], r_edge, n_flat)[1:]
    r = np.concatenate([r_cap, r_flat])
    z = np.concatenate([z_cap, np.zeros_like(r_flat)])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))])
    psi = np.concatenate([-t, np.zeros_like(r_flat)])
    H = np.concatenate([np.full(n_cap, 1.0 / R), np.zeros_like(r_flat)])
    C = np.concatenate([np.full(n_cap, 0.016), np.zeros_like(r_flat)])
    phi = np.clip(np.exp(-z / 40.0), 0.0, 1.0)  # unbound at the top, bound on the flat
    return {"s": s, "r": r, "z": z, "psi": psi, "H": H, "C": C, "phi": phi}


def make_run(outdir, profile, scene):
    with folders.atomic_output_dir(outdir) as tmp:
        formats.write_json(
            tmp / "summary.json",
            {
                "converged": True,
                "nodes": len(profile["s"]),
                "z_max": float(np.max(profile["z"])),
                "pole_height": float(profile["z"][0]),
                "overhang": bool(np.any(-profile["psi"] > np.pi / 2)),
                "scene": scene,
            },
        )
        formats.write_profile_csv(tmp / "profile.csv", profile)
    return outdir


SCENE = {
    "name": "cap",
    "membrane": {"kappa": 370.26, "tension": 0.01, "area": np.pi * 2000.0**2},
    "linkers": {"stiffness": 0.1, "density": 1e-3, "bond_length": 1.0, "k_on": 0.1,
                "zeta": 0.01},
}


def _check_png(path):
    assert path.exists()
    assert path.stat().st_size > 5_000
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] > 100 and img.shape[1] > 100
    return img


def test_plot_run_writes_pngs(tmp_path):
    out = make_run(tmp_path / "run", cap_profile(), SCENE)
    paths = plot.plot_run(out)
    assert [p.name for p in paths] == ["profile.png", "curvature.png"]
    for p in paths:
        assert p.parent == out
        _check_png(p)
    # the small cap on a big patch gets a zoom panel: the figure is wide
    img = mpimg.imread(out / "profile.png")
    assert img.shape[1] > 1.5 * img.shape[0]
    assert not [p for p in out.iterdir() if p.name.startswith(".") and p.name != MARKER_FILE]  # no temp files


def test_plot_run_without_linkers_or_zoom(tmp_path):
    prof = cap_profile(R=800.0, theta0=1.0, r_edge=1000.0)
    prof["phi"] = np.full_like(prof["s"], np.nan)
    scene = {k: v for k, v in SCENE.items() if k != "linkers"}
    out = make_run(tmp_path / "run2", prof, scene)
    assert plot.zoom_radius(formats.read_profile(out / "profile.csv")) is None
    for p in plot.plot_run(out):
        _check_png(p)


def test_plot_profile_mirrored_coloured_equal_aspect():
    prof = cap_profile()
    artists = plot.plot_profile(prof)
    assert artists
    lc = artists[0]
    assert isinstance(lc, LineCollection)
    # the colour scale spans the data (not a fixed 0-1) and says so
    assert tuple(lc.get_clim()) == pytest.approx((prof["phi"].min(), prof["phi"].max()))
    segs = np.concatenate(lc.get_segments())
    assert segs[:, 0].min() == pytest.approx(-prof["r"].max())
    assert segs[:, 0].max() == pytest.approx(prof["r"].max())
    assert (segs[:, 0] < 0).any()
    ax = lc.axes
    assert ax.get_aspect() in (1.0, "equal")
    assert ax.get_xlabel() == "$r$ (nm)" and ax.get_ylabel() == "$z$ (nm)"
    # a colour bar labelled with phi
    cbs = [a for a in artists if hasattr(a, "set_label") and hasattr(a, "mappable")]
    assert cbs and r"$\phi$" in cbs[0].ax.get_ylabel() and "fitted to the data" in cbs[0].ax.get_ylabel()
    # the cortex line at z = 0
    assert any(getattr(a, "get_ydata", lambda: None)() is not None
               and np.allclose(a.get_ydata(), 0.0) for a in artists[1:])


def test_plot_profile_plain_when_phi_missing_or_nan():
    prof = cap_profile()
    prof["phi"] = np.full_like(prof["s"], np.nan)
    for p in (prof, {k: v for k, v in prof.items() if k != "phi"}):
        artists = plot.plot_profile(p)
        line = artists[0]
        assert not isinstance(line, LineCollection)
        x = line.get_xdata()
        assert (x < 0).any() and (x > 0).any()
        # pole node not duplicated: exactly one point at r = 0
        assert np.count_nonzero(x == 0.0) == 1
        assert line.axes.get_aspect() in (1.0, "equal")


def test_plot_curvature_legend():
    artists = plot.plot_curvature(cap_profile())
    lines = [a for a in artists if hasattr(a, "get_label") and a.get_label().endswith(("$H$", "$C$"))]
    assert len(lines) == 2
    ax = lines[0].axes
    assert ax.get_legend() is not None
    assert ax.get_xlabel() == "$s$ (nm)"


def test_zoom_rule():
    # a small bud on a big patch: zoom onto it, with margin
    half = plot.zoom_radius(cap_profile(R=60.0, r_edge=2000.0))
    assert half is not None and 60.0 < half < 200.0
    # a tall thin tether is visible unzoomed
    z = np.concatenate([np.linspace(3000.0, 100.0, 50), 100.0 * np.exp(-np.linspace(0, 3500, 50) / 300)])
    r = np.concatenate([np.full(50, 30.0), 30.0 + np.linspace(0, 3500, 50)])
    r[0] = 0.0
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))])
    assert plot.zoom_radius({"s": s, "r": r, "z": z}) is None
    # a flat membrane: nothing to zoom onto
    r = np.linspace(0.0, 1000.0, 20)
    assert plot.zoom_radius({"s": r, "r": r, "z": np.zeros_like(r)}) is None


def test_plot_run_flat_membrane(tmp_path):
    r = np.linspace(0.0, 1000.0, 50)
    zero = np.zeros_like(r)
    prof = {"s": r, "r": r, "z": zero, "psi": zero, "H": zero, "C": zero}
    out = make_run(tmp_path / "flat", prof, {"name": "flat"})
    for p in plot.plot_run(out):
        assert p.exists() and mpimg.imread(p).ndim == 3


# --------------------------------------------------------------------------------------
# Visual checks: every default figure drawn on a small real run, its axes asserted
# --------------------------------------------------------------------------------------
from matplotlib.collections import LineCollection as _LC  # noqa: E402

from energymin.app.run import write_run  # noqa: E402
from energymin.app.simulate import simulate  # noqa: E402
from energymin.output.run_writer import write_kinetics_run  # noqa: E402
from energymin.app.sweep import load_sweep, run_sweep  # noqa: E402
from energymin.physics import closed_forms  # noqa: E402
from energymin.scene import scene_from_dict  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402

BUD = {"name": "bud", "membrane": {"kappa_kBT": 90.0, "tension": 0.001}, "mesh": {"nodes": 60},
       "curvature": {"value": 0.013, "area": 50265.0}}
TETHER = {"name": "tether", "membrane": {"kappa": 370.26, "tension": 0.01}, "mesh": {"nodes": 60},
          "pole": {"height": 3000.0}}
# tests/test_pinch_off.py's scene: the bud on sparse linkers, a 100 nm pinch radius ends it
PINCH = {**BUD, "name": "pinch", "linkers": {"stiffness": 0.05, "zeta": 0.1, "density": 1e-6},
         "time": {"duration": 100.0, "steps": 4, "pinch_radius": 100.0}}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Small real runs: a coat bud and a tether (Equilibrium and folder), a kinetics
    run ending in a pinch-off (Run and folder), a 2 x 2 static sweep."""
    tmp = tmp_path_factory.mktemp("figures")
    out = {}
    for name, scene in (("bud", BUD), ("tether", TETHER)):
        eq = solve(scene_from_dict(scene))
        assert eq.converged
        write_run(eq, tmp / name)
        out[name] = (eq, tmp / name)
    run = simulate(scene_from_dict(PINCH), tmp / "work", progress=False)
    write_kinetics_run(run, tmp / "kin")
    out["kin"] = (run, tmp / "kin")
    (tmp / "base.toml").write_text('name = "b"\n[membrane]\nkappa_kBT = 90.0\ntension = 0.001\n'
                                   '[mesh]\nnodes = 40\n[curvature]\nvalue = 0.013\narea = 50265.0\n')
    (tmp / "sw.toml").write_text('name = "sw"\nbase = "base.toml"\n[grid]\n'
                                 '"curvature.value" = [0.006, 0.013]\n"membrane.tension" = [0.001, 0.004]\n')
    run_sweep(load_sweep(tmp / "sw.toml"), tmp / "sw_out", workers=1, progress=False)
    out["sweep"] = tmp / "sw_out"
    return out


def _drawn(fig):
    fig.canvas.draw()
    return fig


def _shape_axes(fig):
    return [ax for ax in fig.axes if ax.get_xlabel() == "$r$ (nm)"]


def _box_matches_data(ax, rel=0.02):
    """Equal aspect really drawn: the axes box (pixels) has the data window's shape."""
    box = ax.get_window_extent()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    return box.height / box.width == pytest.approx((y1 - y0) / (x1 - x0), rel=rel)


def _bud(r, z):
    """Radii and heights of the bud: the nodes above half its height."""
    up = z > 0.5 * z.max()
    return r[up], z[up]


def test_profile_figure_of_a_bud_zooms_onto_the_bud_at_equal_aspect(runs):
    eq, folder = runs["bud"]
    fig = _drawn(plot.profile_figure(folder))
    full, zoom = _shape_axes(fig)
    for ax in (full, zoom):
        assert ax.get_aspect() == 1.0 and _box_matches_data(ax)
        assert ax.get_ylabel() == "$z$ (nm)"
    r, z = eq.profile.r, eq.profile.z
    rb, zb = _bud(r, z)
    x0, x1 = zoom.get_xlim()
    y0, y1 = zoom.get_ylim()
    assert x0 == -x1 and x1 > rb.max() and y1 > z.max() and y0 <= 0.0  # the whole bud, and the cortex
    bud_size = max(rb.max(), z.max() - zb.min())
    assert x1 < 5 * bud_size and (y1 - y0) < 5 * bud_size  # within a few bud sizes, not the patch
    assert x1 < 0.2 * r.max()
    # coloured by C on a scale fitted to the data, and saying so
    cbar = [ax for ax in fig.axes if ax not in (full, zoom)]
    assert len(cbar) == 1 and "$C$ (1/nm)" in cbar[0].get_ylabel() and "fitted" in cbar[0].get_ylabel()
    lc = next(a for a in zoom.collections if isinstance(a, _LC))
    assert lc.get_clim() == pytest.approx((eq.C.min(), eq.C.max()))
    assert "overhang" in fig.get_suptitle() and "converged" in fig.get_suptitle()


def test_profile_figure_of_a_tether_is_not_called_an_overhang(runs):
    eq, folder = runs["tether"]
    assert eq.overhang  # the walls pass the vertical by a hair...
    fig = _drawn(plot.profile_figure(folder))
    assert "straight tube" in fig.get_suptitle() and "overhang" not in fig.get_suptitle()
    (ax,) = _shape_axes(fig)  # tall: visible unzoomed
    assert ax.get_aspect() == 1.0 and _box_matches_data(ax)
    assert ax.get_ylim()[1] > eq.z_max and ax.get_xlim()[1] >= eq.profile.r.max()


def test_curvature_figure_of_a_bud_marks_the_coat_edge_and_shows_all_of_h(runs):
    eq, folder = runs["bud"]
    fig = _drawn(plot.curvature_figure(folder))
    whole, feature = [ax for ax in fig.axes if ax.get_xlabel() == "$s$ (nm)"]
    for ax in (whole, feature):
        assert ax.get_ylabel() == "$H$, $C$ (1/nm)"  # not clipped: the cap's H is no spike
        lo, hi = ax.get_ylim()
        assert lo <= eq.profile.H.min() and hi >= max(eq.profile.H.max(), eq.C.max())
    # the coat edge sits where C has fallen to half its value (the step's middle)
    edge = [ln for ln in feature.lines if ln.get_label().startswith("coat edge")]
    assert len(edge) == 1
    s_edge = edge[0].get_xdata()[0]
    s = eq.profile.s
    s_half = np.interp(0.5 * eq.C.max(), eq.C[::-1], s[::-1])
    assert s_edge == pytest.approx(s_half, abs=2 * np.diff(s)[s[1:] <= 2 * s_half].max())
    # the feature panel covers the bud's arclength, not the patch
    assert feature.get_xlim()[1] < 0.3 * s[-1]


def test_curvature_figure_of_a_tether_clips_the_pole_and_marks_the_tube(runs):
    eq, folder = runs["tether"]
    fig = _drawn(plot.curvature_figure(folder))
    (ax,) = fig.axes
    H = eq.profile.H
    assert "clipped" in ax.get_ylabel() and "(1/nm)" in ax.get_ylabel()
    assert ax.get_ylim()[1] < H[0]  # the ln r spike at the pulled pole is cut ...
    r0 = float(closed_forms.tether_radius(370.26, 0.01))
    mark = [ln for ln in ax.lines if ln.get_label().startswith("$1/(2R_0)$")]
    assert len(mark) == 1 and mark[0].get_ydata()[0] == pytest.approx(1 / (2 * r0))
    tube = (eq.profile.z > 1000.0) & (eq.profile.z < 2500.0)
    assert np.median(H[tube]) == pytest.approx(1 / (2 * r0), rel=0.05)  # ... the tube's H is shown
    assert ax.get_ylim()[1] > 1.5 / (2 * r0)
    assert not [ln for ln in ax.lines if "$C$" in ln.get_label()]  # C = 0 without a coat: not drawn


def test_timecourse_marks_the_pinch_off_and_does_not_call_it_converged(runs):
    run, folder = runs["kin"]
    fig = _drawn(plot.timecourse_figure(plot.read_run_checked(folder)))
    title = fig.get_suptitle()
    assert "pinch-off at t = 25 s" in title and "converged" not in title
    assert [ax.get_ylabel() for ax in fig.axes] == [r"$z_\mathrm{max}$ (nm)", r"$\phi_\mathrm{pole}$",
                                                    r"$C_\mathrm{pole}$ (1/nm)"]
    for ax in fig.axes:
        assert ax.get_xlabel() == "$t$ (s)"
        stop = [ln for ln in ax.lines if ln.get_label().startswith("pinch-off")]
        assert len(stop) == 1 and stop[0].get_xdata()[0] == run.state.events["stop_t"] == 25.0
    phi = np.array([row["phi_pole"] for row in run.state.rows])
    lo, hi = fig.axes[1].get_ylim()
    assert lo <= phi.min() and hi >= phi.max() and hi - lo < 0.5  # fitted, not 0-1
    # the Run itself draws the same curves as its folder
    again = _drawn(plot.timecourse_figure(run))
    for a, b in zip(fig.axes, again.axes):
        np.testing.assert_allclose(a.lines[0].get_ydata(), b.lines[0].get_ydata(), rtol=1e-9)
    assert again.get_suptitle().startswith("pinch, ")


def test_shapes_figure_labels_r_and_holds_each_bud(runs):
    run, folder = runs["kin"]
    fig = _drawn(plot.shapes_figure(folder))
    panels = _shape_axes(fig)
    shapes = plot.load_shapes(folder)
    assert len(panels) == len(shapes) == 2
    assert all("offset" not in ax.get_xlabel() for ax in fig.axes)
    assert "pinch-off" in panels[-1].get_title()
    for ax, sh in zip(panels, shapes):
        assert ax.get_aspect() == 1.0 and _box_matches_data(ax)
        assert ax.get_xlim() == panels[0].get_xlim()
        rb, _ = _bud(sh["r"], sh["z"])
        assert rb.max() < ax.get_xlim()[1] < 5 * rb.max() and ax.get_ylim()[1] > sh["z"].max()
    phi = np.concatenate([sh["phi"] for sh in shapes])
    lc = next(a for a in panels[0].collections if isinstance(a, _LC))
    lo, hi = lc.get_clim()
    assert phi.min() <= lo < hi <= phi.max()  # the colour scale spans the data, not 0-1
    assert "fitted to the data" in fig.get_suptitle()


def test_phase_map_is_labelled_with_symbols_and_units(runs):
    fig = _drawn(plot.phase_map_figure(runs["sweep"]))
    (ax,) = [a for a in fig.axes]
    assert ax.get_xlabel() == "$C$ (1/nm)   [curvature.value]"
    assert ax.get_ylabel() == r"$\lambda_0$ (pN/nm)   [membrane.tension]"


def test_any_result_draws_the_same_profile(runs):
    """An Equilibrium, its run folder, a kinetics Run and its folder: the same line."""
    for key in ("bud", "kin"):
        result, folder = runs[key]
        segs = []
        for given in (result, folder, str(folder), read_run(folder)):
            (line, *_) = plot.plot_profile(given, color_by=None)
            segs.append(np.column_stack([line.get_xdata(), line.get_ydata()]))
        for other in segs[1:]:
            np.testing.assert_allclose(other, segs[0], rtol=1e-9, atol=1e-9)
        lines = plot.plot_curvature(result)
        assert lines[0].get_label().endswith("$H$")
    with pytest.raises(TypeError, match="cannot draw"):
        plot.plot_profile(42)


def test_a_shallow_zoom_keeps_equal_aspect():
    """A dome 30 nm high and 600 nm wide on a 5000 nm patch: drawn to scale, the
    window made taller (not z stretched)."""
    r = np.linspace(0.0, 5000.0, 400)
    z = 30.0 * np.exp(-(r / 200.0) ** 2)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))])
    prof = {"s": s, "r": r, "z": z}
    half = plot.zoom_radius(prof)
    assert half is not None and 200.0 < half < 800.0
    (x0, x1), (y0, y1) = plot.zoom_window(prof, half)
    assert (y1 - y0) / (x1 - x0) == pytest.approx(plot.MIN_ZOOM_RATIO)
    assert y0 < 0.0 < 30.0 < y1


def test_robust_range_ignores_a_pole_spike_but_not_a_cap():
    s = np.linspace(0.0, 5000.0, 501)
    spike = np.where(s < 10.0, 0.05, 0.005)  # 10 nm of 5000 nm: a spike
    lo, hi = plot.robust_range(s, spike)
    assert hi == pytest.approx(0.005) and lo == 0.0
    cap = np.where(s < 200.0, 0.016, 0.0)  # a bud's cap: 4% of the arclength, kept
    assert plot.robust_range(s, cap)[1] == pytest.approx(0.016)


def test_style_tables_give_symbols_and_units():
    from energymin.output import style

    assert style.label("H") == "$H$ (1/nm)"
    assert style.label("linkers.stiffness") == r"$k_\mathrm{lin}$ (pN/nm)"
    assert style.label("linkers.zeta") == r"$\zeta$"
    assert style.label("not.a.key") == "not.a.key"
    assert style.range_note(0.7712, 0.9031) == "colour range 0.77-0.90, fitted to the data"


def test_the_gallery_sweeps_still_load():
    """docs/figures/gallery's sweep files (their base scenes are the examples')."""
    from pathlib import Path

    gallery = Path(__file__).resolve().parents[1] / "docs" / "figures" / "gallery"
    assert len(load_sweep(gallery / "sweep_bud.toml").points) == 4
    assert len(load_sweep(gallery / "sweep_kinetics.toml").points) == 4


def test_a_bud_at_the_onset_of_its_overhang_is_no_tube():
    """A sphere cut 3 degrees past its equator overhangs by 3 degrees, like the tether,
    but is vertical only near its equator: an overhang, not a straight tube."""
    prof = cap_profile(R=60.0, theta0=np.pi / 2 + np.radians(3.0))
    assert not plot.is_straight_tube(prof)
    # a 2000 nm tube of radius 100 nm with a cap, walls 2 degrees past the vertical
    t = np.linspace(0.0, np.pi / 2, 40)
    wall = np.linspace(0.0, 2000.0, 80)[1:]
    r = np.concatenate([100.0 * np.sin(t), 100.0 - np.tan(np.radians(2.0)) * wall])
    z = np.concatenate([2100.0 - 100.0 * (1 - np.cos(t)), 2000.0 - wall])
    psi = np.concatenate([-t, np.full(wall.size, -(np.pi / 2 + np.radians(2.0)))])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))])
    assert plot.is_straight_tube({"s": s, "r": r, "z": z, "psi": psi})
