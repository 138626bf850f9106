import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.collections import LineCollection

from energymin.output import folders, formats
from energymin.output.names import MARKER_FILE
from energymin.output import plot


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
    assert tuple(lc.get_clim()) == (0.0, 1.0)
    segs = np.concatenate(lc.get_segments())
    assert segs[:, 0].min() == pytest.approx(-prof["r"].max())
    assert segs[:, 0].max() == pytest.approx(prof["r"].max())
    assert (segs[:, 0] < 0).any()
    ax = lc.axes
    assert ax.get_aspect() in (1.0, "equal")
    assert ax.get_xlabel() == "r (nm)" and ax.get_ylabel() == "z (nm)"
    # a colour bar labelled with phi
    cbs = [a for a in artists if hasattr(a, "set_label") and hasattr(a, "mappable")]
    assert cbs and "phi" in cbs[0].ax.get_ylabel()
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
    lines = [a for a in artists if hasattr(a, "get_label") and a.get_label().startswith(("H", "C"))]
    assert len(lines) == 2
    ax = lines[0].axes
    assert ax.get_legend() is not None
    assert ax.get_xlabel() == "s (nm)"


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
