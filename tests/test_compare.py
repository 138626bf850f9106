"""energymin compare: reading foreign profiles, distances, the discrete energy, the CLI."""

import json

import numpy as np
import pytest

from energymin.verify import compare, conventions, distance, profile_energy, profile_files
from energymin.app.cli import main
from energymin.physics.model import coat_of
from energymin.scene import load_scene, scene_from_dict, with_changes

R = 100.0  # nm: the length unit of the "foreign" non-dimensional file
A_PSI, L_CORE, L_FLAT = 2.2, 4.0, 6.0  # the analytic bud, in units of R


def bud(m=400001):
    """A bud with an overhang and a neck, psi(s) = -A sin^2(pi s / L) then flat.

    Returned in units of R on a fine grid: s, r, z, psi, dpsi/ds (the
    curve is integrated by the trapezoidal rule, the curvature is exact).
    """
    s = np.linspace(0.0, L_CORE + L_FLAT, m)
    t = np.clip(s / L_CORE, 0.0, 1.0)
    psi = -A_PSI * np.sin(np.pi * t) ** 2
    dpsi = np.where(s < L_CORE, -A_PSI * np.pi / L_CORE * np.sin(2 * np.pi * t), 0.0)
    ds = np.diff(s)
    r = np.concatenate([[0.0], np.cumsum(0.5 * (np.cos(psi[1:]) + np.cos(psi[:-1])) * ds)])
    z = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(psi[1:]) + np.sin(psi[:-1])) * ds)])
    return s, r, z - z[-1], psi, dpsi


def trapz(f, x):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def bud_scene(area):
    return scene_from_dict({
        "name": "bud_check",
        "membrane": {"kappa": 370.0, "tension": 0.01, "area": area},
        "curvature": {"value": 0.01, "area": 30000.0},
        "pressure": {"value": 1e-5},
    })


@pytest.fixture(scope="module")
def foreign_files(tmp_path_factory):
    """The same bud written two ways: (text in units of R, edge first, '%' header,
    an extra column, no psi) and (CSV in nm, pole first); plus the continuum energy."""
    d = tmp_path_factory.mktemp("foreign")
    s, r, z, psi, dpsi = bud()
    idx = np.linspace(0, s.size - 1, 400).astype(int)
    rn, zn = r[idx], z[idx]
    text = d / "bvp_nondim.txt"
    with open(text, "w") as fh:
        fh.write("% solution of the shape equations, lengths in units of R\n")
        fh.write("% S  R  Z  LAMBDA\n")
        for k in idx[::-1]:
            fh.write(f"{s[k]:.17g}  {r[k]:.17g}  {z[k]:.17g}  0.01\n")
    csv = d / "other_nm.csv"
    with open(csv, "w") as fh:
        fh.write("r,z\n")
        for a, b in zip(rn * R, zn * R):
            fh.write(f"{a:.17g},{b:.17g}\n")

    # Continuum energy of the analytic shape, in nm, on the fine grid.
    s, r, z, dpsi = s * R, r * R, z * R, dpsi / R
    c2 = np.where(r > 0, np.sin(psi) / np.where(r > 0, r, 1.0), dpsi)
    H = -(dpsi + c2) / 2.0
    dA = 2 * np.pi * r
    a = np.concatenate([[0.0], np.cumsum(0.5 * (dA[1:] + dA[:-1]) * np.diff(s))])
    scene = bud_scene(float(a[-1]))
    C = coat_of(scene).at(a)
    continuum = {
        "bending": trapz(370.0 * (H - C) ** 2 * dA, s),
        "tension": 0.01 * (a[-1] - np.pi * r[-1] ** 2),
        "pressure": 1e-5 * trapz(np.pi * r**2 * np.gradient(z, s), s),  # -p V, V = -int pi r^2 dz
    }
    return text, csv, scene, continuum


@pytest.fixture(scope="module")
def bleb_run(tmp_path_factory):
    """The bleb example (pressure, linkers at steady state) at 60 nodes."""
    from energymin.app.run import run_scene

    out = tmp_path_factory.mktemp("bleb") / "bleb60"
    scene = with_changes(load_scene("examples/bleb/bleb.toml"), {"mesh.nodes": 60})
    eq, summary = run_scene(scene, out)
    assert eq.converged
    return out, scene, summary


# (1) a profile in another code's conventions ------------------------------------------
def test_foreign_nondimensional_profile_matches_the_same_shape_in_nm(foreign_files):
    text, csv, scene, continuum = foreign_files
    a = profile_files.read_profile(text, length_unit=R)
    assert a.r[0] == 0.0 and a.r[-1] > a.r[0]  # reversed to pole first
    assert any("reversed" in n for n in a.notes) and any("psi recomputed" in n for n in a.notes)
    assert a.phi is None and a.s[0] == 0.0 and np.all(np.diff(a.s) > 0)
    res = compare.compare_runs(text, csv, scene=scene, length_unit_a=R)
    zmax = res["z_max_b"]
    assert zmax > 2.0 * R  # a real bud ...
    assert res["neck_radius_a"] is not None and 0.0 < res["neck_radius_a"] < 0.5 * R  # ... with a neck
    assert res["max_normal_distance"] < 1e-9 * zmax
    assert res["pole_height_a"] == pytest.approx(res["pole_height_b"], rel=1e-12)
    assert res["neck_radius_a"] == pytest.approx(res["neck_radius_b"], rel=1e-12)
    for k in res["energy_a"]:
        assert res["energy_a"][k] == pytest.approx(res["energy_b"][k], rel=1e-10)
    assert abs(res["energy_rel_diff"]) < 1e-10
    assert compare.exceeded(res, 1e-8) == []
    # The evaluation is energymin's discretisation of the continuum energy:
    # within its second-order error at 400 nodes.
    for k, v in continuum.items():
        assert res["energy_a"][k] == pytest.approx(v, rel=2e-3), k
    assert res["area_a"] == pytest.approx(scene.membrane.area, rel=1e-3)


def test_header_variants_and_column_order(tmp_path, foreign_files):
    _, csv, _, _ = foreign_files
    ref = profile_files.read_profile(csv)
    body = np.column_stack([ref.r / R, np.zeros_like(ref.r), ref.z / R])
    # numpy.savetxt header ('# r ...'), and a headerless file named by --columns.
    np.savetxt(tmp_path / "saved.txt", body[:, [0, 2]], header="R (units of R)  Z [R]")
    np.savetxt(tmp_path / "bare.dat", body, delimiter=",")
    for p in (profile_files.read_profile(tmp_path / "saved.txt", R),
              profile_files.read_profile(tmp_path / "bare.dat", R, columns="r,_,z")):
        assert distance.max_normal_distance(p.r, p.z, ref.r, ref.z) < 1e-9 * R
    # headerless, default order r,z: the second column (zeros) is read as z
    flat = profile_files.read_profile(tmp_path / "bare.dat")
    assert np.all(flat.z == 0.0)


# (2) the distance against exact values -------------------------------------------------
def test_distance_between_concentric_arcs_and_shifted_lines():
    r0, dR = 50.0, 3.0
    ta = np.linspace(0, np.pi / 2, 2001)
    tb = np.linspace(0, np.pi / 2, 1503)
    sag = (r0 + dR) * (1 - np.cos(np.diff(ta[:2])[0] / 2))  # largest chord sagitta
    d = distance.max_normal_distance(r0 * np.sin(ta), r0 * np.cos(ta), (r0 + dR) * np.sin(tb), (r0 + dR) * np.cos(tb))
    assert abs(d - dR) <= sag + 1e-12
    x = np.linspace(0.0, 10.0, 11)
    assert distance.max_normal_distance(x, 0 * x, x, 0 * x + 1.0) == pytest.approx(1.0, abs=1e-14)
    # the same line shifted along itself by 2 and up by 1: the ends are sqrt(5) apart
    assert distance.max_normal_distance(x, 0 * x, x + 2.0, 0 * x + 1.0) == pytest.approx(np.sqrt(5.0), abs=1e-14)
    # a tilted line shifted along its normal by 0.7, nodes at other places
    u = np.array([np.cos(0.3), np.sin(0.3)])
    nrm = np.array([-u[1], u[0]])
    ta, tb = np.linspace(0, 10, 7), np.linspace(0, 10, 23)
    pa = ta[:, None] * u
    pb = tb[:, None] * u + 0.7 * nrm
    assert distance.max_normal_distance(pa[:, 0], pa[:, 1], pb[:, 0], pb[:, 1]) == pytest.approx(0.7, abs=1e-13)


def test_tree_distance_agrees_with_brute_force():
    rng = np.random.default_rng(3)
    t = np.sort(rng.random(700)) * 5
    tb = np.concatenate([[0], np.sort(rng.random(300)) ** 3 * 5])  # graded: long and short segments
    ra, za = t * np.cos(t), t * np.sin(t)
    rb, zb = tb * np.cos(tb) + 0.01, tb * np.sin(tb) - 0.02
    brute = distance.max_normal_distance(ra, za, rb, zb, method="brute")
    tree = distance.max_normal_distance(ra, za, rb, zb, method="tree")
    assert tree == pytest.approx(brute, rel=1e-12)


# (3) the evaluation reproduces energymin's own energy ---------------------------------
def test_discrete_energy_reproduces_a_run(bleb_run):
    out, scene, summary = bleb_run
    p = profile_files.read_profile(out)
    e = profile_energy.discrete_energy(scene, p.r, p.z, p.phi)
    assert set(e) == set(summary["energy"])
    for k, v in summary["energy"].items():
        assert e[k] == pytest.approx(v, rel=1e-10), k
    # without the phi column the steady state phi_eq(z) is used: the run is at it
    e_eq = profile_energy.discrete_energy(scene, p.r, p.z)
    assert e_eq["linkers"] == pytest.approx(summary["energy"]["linkers"], rel=1e-3)
    # and the scene of the folder is found without --scene
    res = compare.compare_runs(out, out)
    assert res["energy_a"] == e and res["max_normal_distance"] == 0.0


def test_discrete_energy_reproduces_a_kinetics_run(tmp_path):
    """C follows the PS kinetics: the evaluation takes C and phi from profile.csv."""
    from energymin.app.simulate import run_kinetics

    scene = with_changes(load_scene("examples/wt_bud/wt_bud.toml"), {"mesh.nodes": 60, "time.duration": 100.0})
    out = tmp_path / "kin"
    _, summary = run_kinetics(scene, out, progress=False)
    p = profile_files.read_profile(out)
    assert p.C is not None and p.phi is not None
    e = profile_energy.discrete_energy(scene, p.r, p.z, p.phi, p.C)
    for k, v in summary["energy"].items():
        assert e[k] == pytest.approx(v, rel=1e-10), k


def test_pole_constraint_is_not_energy_and_force_is():
    x = np.linspace(0, 1000, 101)
    z = 300.0 * np.exp(-(x / 200.0) ** 2)
    base = {"name": "p", "membrane": {"kappa": 370.0, "tension": 0.01, "area": 4e6}}
    held = profile_energy.discrete_energy({**base, "pole": {"height": 500.0}}, x, z)
    pulled = profile_energy.discrete_energy({**base, "force": {"value": 5.0}}, x, z)
    free = profile_energy.discrete_energy(base, x, z)
    assert "pole" not in held and held == pytest.approx(free)  # the held shape stores what the free one does
    assert pulled["force"] == pytest.approx(-5.0 * z[0])


# (4) exit codes, (5) the plot ----------------------------------------------------------
def test_cli_exit_codes_and_outputs(tmp_path, foreign_files, bleb_run, capsys):
    text, csv, _, _ = foreign_files
    out, _, _ = bleb_run
    js, png = tmp_path / "cmp.json", tmp_path / "cmp.png"
    # 0: the foreign file in units of R against the nm file
    rc = main(["compare", str(text), str(csv), "--length-unit-a", str(R), "--tolerance", "1e-8",
               "--json", str(js), "--plot", str(png)])
    assert rc == 0
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"
    data = json.loads(js.read_text())
    assert data["exceeded"] == [] and data["energy_a"] is None  # no scene: energies omitted
    assert "within tolerance" in capsys.readouterr().out
    # 1: the unit forgotten; the message says which check failed
    rc = main(["compare", str(text), str(csv), "--tolerance", "1e-3"])
    assert rc == 1
    err = capsys.readouterr().err
    assert "pole_height_rel_diff" in err and "max_normal_distance_rel" in err
    # 1: a run against a copy 1% taller, energies evaluated with the folder's scene
    p = profile_files.read_profile(out)
    taller = tmp_path / "taller.csv"
    np.savetxt(taller, np.column_stack([p.r, 1.01 * p.z]), delimiter=",", header="r,z")
    assert main(["compare", str(out), str(taller), "--tolerance", "1e-3"]) == 1
    assert "energy_rel_diff" in capsys.readouterr().err
    # 2: bad input, nothing written
    nothing = tmp_path / "never.json"
    nopng = tmp_path / "never.png"
    bad_col = tmp_path / "no_z.csv"
    bad_col.write_text("r,height\n0,1\n1,0.5\n2,0\n")
    cases = [
        ([str(tmp_path / "missing.csv"), str(csv)], "missing.csv"),
        ([str(bad_col), str(csv)], "no_z.csv"),
        ([str(text), str(csv), "--length-unit", "2", "--length-unit-a", "3"], "--length-unit"),
        ([str(text), str(csv), "--tolerance", "-1"], "--tolerance"),
        ([str(text), str(csv), "--columns", "r,q"], "--columns"),
        ([str(text), str(csv), "--scene", str(tmp_path / "none.toml")], "none.toml"),
    ]
    for args, named in cases:
        rc = main(["compare", *args, "--json", str(nothing), "--plot", str(nopng)])
        assert rc == 2, args
        assert named in capsys.readouterr().err
    assert not nothing.exists() and not nopng.exists()


# (6) other codes' files: headers, units, sign conventions -----------------------------
# Each foreign file is a real energymin run (the bleb fixture) rewritten the way
# another code writes it; compare must refuse it, warn, or restore agreement.
def _run_columns(bleb_run):
    out, _, _ = bleb_run
    p = profile_files.read_profile(out)
    assert p.H is not None and p.phi is not None
    return out, p


@pytest.mark.parametrize("header, kind", [("x,y,phi", "csv"), ("s x y psi h phi", "savetxt"),
                                          ("x  y  phi", "matlab")])
def test_compare_refuses_a_header_without_r_and_z(tmp_path, bleb_run, capsys, header, kind):
    out, p = _run_columns(bleb_run)
    f = tmp_path / "foreign.txt"
    cols = (np.column_stack([p.s, p.r, p.z, p.psi, p.H, p.phi]) if kind == "savetxt"
            else np.column_stack([p.r, p.z, p.phi]))
    if kind == "csv":
        np.savetxt(f, cols, delimiter=",", header=header, comments="")
    elif kind == "savetxt":  # '# s x y psi h': a comment line, which used to be skipped
        np.savetxt(f, cols, header=header)
    else:
        np.savetxt(f, cols, header=header, comments="% ")
    js = tmp_path / "never.json"
    assert main(["compare", str(out), str(f), "--json", str(js)]) == 2
    err = capsys.readouterr().err
    assert header in err and "--columns" in err and "names neither r nor z" in err
    assert "line 1" in err and not js.exists()
    # named with --columns, the file is the run
    names = "s,r,z,psi,H,phi" if kind == "savetxt" else "r,z,phi"
    assert main(["compare", str(out), str(f), "--columns", names, "--tolerance", "1e-9"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_a_header_naming_r_but_not_z_is_refused_and_a_prose_comment_is_not(tmp_path, bleb_run, capsys):
    out, p = _run_columns(bleb_run)
    f = tmp_path / "half.txt"
    np.savetxt(f, np.column_stack([p.r, p.z]), header="r height")
    assert main(["compare", str(out), str(f)]) == 2
    assert "no z column" in capsys.readouterr().err
    g = tmp_path / "prose.txt"  # a comment that is not one name per column: read as r, z
    np.savetxt(g, np.column_stack([p.r, p.z]), header="written by a script, lengths in nm")
    assert main(["compare", str(out), str(g), "--tolerance", "1e-5"]) == 0  # (phi_eq without a phi column)


def test_unit_mistake_is_warned_with_the_factor(tmp_path, bleb_run, capsys):
    out, p = _run_columns(bleb_run)
    um = tmp_path / "in_um.csv"
    np.savetxt(um, np.column_stack([p.r / 1000.0, p.z / 1000.0, p.phi]), delimiter=",", header="r,z,phi",
               comments="")
    res = compare.compare_runs(out, um)
    assert any("1000" in w and "um" in w and "--length-unit-b 1000" in w for w in res["warnings"]), res["warnings"]
    assert main(["compare", str(out), str(um)]) == 0  # a warning, not an error
    err = capsys.readouterr().err
    assert "warning" in err and "--length-unit-b 1000" in err
    # the suggested unit restores the run, and the warning goes
    assert main(["compare", str(out), str(um), "--length-unit-b", "1000", "--tolerance", "1e-9"]) == 0
    assert "warning" not in capsys.readouterr().err
    # without a scene (two files): the heights and the areas agree on the factor
    nm = tmp_path / "in_nm.csv"
    np.savetxt(nm, np.column_stack([p.r, p.z]), delimiter=",", header="r,z", comments="")
    res = compare.compare_runs(nm, um)
    assert res["energy_a"] is None
    assert any("1000 x smaller" in w and "--length-unit-b 1000" in w for w in res["warnings"]), res["warnings"]
    # a non-dimensional file in units of R0 = 20 nm: the length is named
    nd = tmp_path / "nondim.csv"
    np.savetxt(nd, np.column_stack([p.r / 20.0, p.z / 20.0]), delimiter=",", header="r,z", comments="")
    res = compare.compare_runs(out, nd)
    assert any("20 nm" in w and "--length-unit-b 20" in w for w in res["warnings"]), res["warnings"]
    # the same patch in nm: nothing to say
    assert compare.compare_runs(out, nm)["warnings"] == []


def test_declared_sign_flips_restore_agreement_and_are_detected(tmp_path, bleb_run, capsys):
    out, p = _run_columns(bleb_run)
    # The seed's MATLAB convention (docs/compare.md): y = -z, psi measured the
    # other way, H as energymin's, lengths in units of R0 = 20 nm.
    seed = tmp_path / "seed.txt"
    np.savetxt(seed, np.column_stack([p.r / 20, -p.z / 20, -p.psi, 20 * p.H, p.phi]), header="r z psi H phi")
    args = ["compare", str(out), str(seed), "--length-unit-b", "20", "--tolerance", "1e-8"]
    assert main(args) == 1  # read as written, the shape is upside down
    err = capsys.readouterr().err
    assert "--flip-z" in err and "together: --flip-z --psi-sign -1" in err and "--H-sign" not in err
    assert main(args + ["--flip-z", "--psi-sign", "-1"]) == 0
    err = capsys.readouterr().err
    assert "warning" not in err
    # The lab's solve_bvp convention: z as energymin's, h = -H (and c = -C).
    lab = tmp_path / "lab.txt"
    np.savetxt(lab, np.column_stack([p.r, p.z, p.psi, -p.H, -p.C]), header="r z psi H C")
    res = compare.compare_runs(out, lab)
    assert [w for w in res["warnings"] if "--H-sign -1" in w] and len(res["warnings"]) == 1, res["warnings"]
    fixed = profile_files.read_profile(lab, H_sign=-1)
    np.testing.assert_allclose(fixed.H, p.H, rtol=1e-12)
    np.testing.assert_allclose(fixed.C, p.C, rtol=1e-12)
    assert compare.compare_runs(out, fixed)["warnings"] == []
    # A C column of the other sign than the scene's coat, without an H column.
    coat = with_changes(load_scene("examples/bud/bud.toml"), {"mesh.nodes": 60})
    C = coat_of(coat).at(np.linspace(0.0, 2 * coat.curvature.area, p.r.size))
    only_c = profile_files.ProfileData(s=p.s, r=p.r, z=p.z, psi=p.psi, phi=None, source="c.txt", C=-C, columns=("r", "z", "c"))
    assert any("C column" in w and "--H-sign -1" in w for w in conventions.convention_warnings(only_c, coat))
    # An order declared against the data is reported with the option that fits.
    edge_first = tmp_path / "edge_first.csv"
    np.savetxt(edge_first, np.column_stack([p.r, p.z])[::-1], delimiter=",", header="r,z", comments="")
    q = profile_files.read_profile(edge_first, order="pole-first")
    assert any("--order edge-first" in w for w in q.warnings)
    assert profile_files.read_profile(edge_first, order="edge-first").warnings == ()


# (7) the figure of --plot: equal aspect, a zoom sized to the bud, the style's symbols ---
def test_compare_figure_zooms_onto_the_bud_at_equal_aspect(tmp_path):
    """A 60 nm cap on a 2000 nm patch against the same cap 1% taller: the whole
    profiles and a zoom onto the cap, both drawn at equal aspect (the axes box
    in pixels has the data window's shape), labelled with the style's symbols;
    the zoom holds the whole cap and the cortex and is within a few cap sizes;
    the title gives the measured differences."""
    Rc, r_edge = 60.0, 2000.0
    t = np.linspace(0.0, 2.0, 120)
    r_cap, z_cap = Rc * np.sin(t), Rc * (np.cos(t) - np.cos(2.0))
    r = np.concatenate([r_cap, np.linspace(r_cap[-1], r_edge, 80)[1:]])
    z = np.concatenate([z_cap, np.zeros(79)])
    files = []
    for name, scale in (("a.csv", 1.0), ("b.csv", 1.01)):
        f = tmp_path / name
        np.savetxt(f, np.column_stack([r, scale * z]), delimiter=",", header="r,z", comments="")
        files.append(f)
    pa, pb = (profile_files.read_profile(f) for f in files)
    res = compare.compare_runs(pa, pb)
    fig = compare.compare_figure(pa, pb, result=res)
    fig.canvas.draw()
    whole, zoom = fig.axes
    for ax in (whole, zoom):
        assert ax.get_xlabel() == "$r$ (nm)" and ax.get_ylabel() == "$z$ (nm)"
        assert ax.get_aspect() == 1.0
        box = ax.get_window_extent()
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert box.height / box.width == pytest.approx((y1 - y0) / (x1 - x0), rel=0.02)
        np.testing.assert_allclose(ax.lines[1].get_ydata(), 1.01 * z)  # B as read, not rescaled
    (x0, x1), (y0, y1) = zoom.get_xlim(), zoom.get_ylim()
    top = 1.01 * z.max()
    assert x0 == 0.0 and Rc < x1 < 5 * 2 * Rc and y0 <= 0.0 and top < y1 < 5 * top  # the cap, not the patch
    assert whole.get_xlim()[1] >= r_edge
    assert f"max normal distance {res['max_normal_distance']:.3g} nm" in fig.get_suptitle()
    assert res["max_normal_distance"] == pytest.approx(0.01 * z.max(), rel=0.05)
    # the command writes the same figure
    png = compare.plot_compare(pa, pb, tmp_path / "cmp.png", result=res)
    assert png.read_bytes()[:4] == b"\x89PNG"
