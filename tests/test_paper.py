"""The paper-reproduction scripts (examples/paper) run in --quick mode.

Each script runs its scenes at low resolution into tmp_path, through
make_all.py (which is thereby tested); the assertions
are the qualitative physics its figure shows, not numbers: the quick mode is
too coarse for those (docs/paper.md has the full-mode measurements).
"""

import json
import math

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
    """One figure script in quick mode, through make_all (so make_all is run too)."""
    timings = make_all().main(["--quick", "-o", str(tmp_path), "--only", name])
    assert timings[name]["quick"] is True and timings[name]["wall_time_s"] > 0
    assert json.loads((tmp_path / "timings.json").read_text()) == timings
    png, js = tmp_path / f"{name}.png", tmp_path / f"{name}.json"
    assert png.stat().st_size > 20000
    data = json.loads(js.read_text())
    assert data["quick"] is True
    return data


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
