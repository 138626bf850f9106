"""The seed's edge condition lambda(S) = lambda0 ("paper") in the minimiser,
against the boundary-value problem with the same condition (energymin.verify.bvp),
against the frame condition where the edge is flat, and in the kinetics.
"""

import json
import re

import numpy
import pytest

from energymin.physics import closed_forms
from energymin.verify.bvp import solve_scene
from energymin.app.cli import main
from energymin.verify.distance import max_normal_distance
from energymin.solvers.edge import ClampedProblem
from energymin.solvers.equilibrium import solve
from energymin.scene import scene_from_dict, with_changes
from energymin.app.simulate import simulate

KAPPA = 370.26

#: A coat bud on a patch whose edge stays bent: A 3e5 nm^2 (flat radius 309 nm)
#: against a bending-tension length sqrt(kappa/lambda0) of 610 nm.  The frame
#: condition carries lambda(S) = 1.12 lambda0 here; the two pole heights differ
#: by 0.2% (docs/cross-validation.md).
BUD_SMALL = {"name": "bud_small", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 3.0e5},
             "curvature": {"value": 0.013, "area": 50265.0}}
#: A tether held at 1 um on a 1e7 nm^2 patch (lambda(S) = 1.0066 lambda0 under "frame").
TETHER_SMALL = {"name": "tether_small", "membrane": {"kappa": KAPPA, "tension": 0.01, "area": 1.0e7},
                "pole": {"height": 1000.0}}


def _scene(d, nodes, edge, gtol=1e-8):
    return with_changes(scene_from_dict(d), {"mesh.nodes": nodes, "membrane.edge": edge, "solver.gtol": gtol})


def _errors(eq, ref):
    z = abs(eq.pole_height / ref.pole_height - 1.0)
    dist = max_normal_distance(ref.r, ref.z, eq.profile.r, eq.profile.z) / max(eq.z_max, ref.z_max)
    return z, dist


def test_paper_condition_converges_to_the_bvp_on_a_bent_edge_bud():
    """Pole height and profile converge at second order to the paper BVP; the
    frame condition stays 2e-3 away from it."""
    eqs = {n: solve(_scene(BUD_SMALL, n, "paper")) for n in (50, 100)}
    assert all(eq.converged for eq in eqs.values())
    assert all(isinstance(eq.problem, ClampedProblem) and eq.edge_iterations >= 1 for eq in eqs.values())
    ref = solve_scene(eqs[100].scene, eq=eqs[100], tol=1e-8, edge="paper")
    assert ref.converged and ref.edge_tension == pytest.approx(0.001, rel=1e-8)
    (z50, d50), (z100, d100) = _errors(eqs[50], ref), _errors(eqs[100], ref)
    # Measured 1.6e-3 -> 4.4e-4 (order 1.88) and 2.0e-3 -> 5.4e-4 (1.91).
    assert numpy.log2(z50 / z100) > 1.6
    assert numpy.log2(d50 / d100) > 1.6
    assert z100 < 1e-3
    # The area the clamped patch holds is membrane.area.
    assert float(eqs[100].profile.area) == pytest.approx(3.0e5, rel=1e-8)
    # The frame condition solves another problem: 2.2e-3 from the paper BVP at 100 nodes.
    frame = solve(_scene(BUD_SMALL, 100, "frame"))
    assert abs(frame.pole_height / ref.pole_height - 1.0) > 4 * z100


def test_paper_condition_converges_to_the_bvp_on_a_small_patch_tether():
    """The holding force and the profile converge to the paper BVP's."""
    eqs = {n: solve(_scene(TETHER_SMALL, n, "paper")) for n in (50, 100)}
    assert all(eq.converged for eq in eqs.values())
    ref = solve_scene(eqs[100].scene, eq=eqs[100], tol=1e-8, edge="paper")
    assert ref.converged
    f_err = {n: abs(eq.pole_force / ref.pole_force - 1.0) for n, eq in eqs.items()}
    d_err = {n: _errors(eq, ref)[1] for n, eq in eqs.items()}
    assert numpy.log2(d_err[50] / d_err[100]) > 1.6
    assert f_err[100] < 1e-3
    frame = solve(_scene(TETHER_SMALL, 100, "frame"))
    # The frame's force is 2 pi sqrt(kappa lambda(S)) with lambda(S) > lambda0: 0.3% above.
    assert abs(frame.pole_force / ref.pole_force - 1.0) > 2 * f_err[100]


def test_the_two_conditions_coincide_where_the_edge_is_flat():
    """A bud on the default 4e7 nm^2 patch: the edge is flat (the frame BVP's
    lambda(S)/lambda0 - 1 is below 2e-9), so both conditions have one continuum
    solution.  The two discrete problems (fixed area with a free edge, fixed
    edge radius with the area found) differ by a discretisation term of their
    own: measured 4.9e-7 in pole height at 100 nodes and 1.6e-7 at 200,
    against 9e-4 between either and the BVP at 100 nodes; energies to 5e-10.
    gtol 1e-9, not 1e-10: 1e-10 is at the rounding floor of the clamped
    problem's energy, where L-BFGS-B stops on its relative reduction (at 1.1e-10
    on an AMD EPYC, OpenBLAS's Haswell kernels, where the Intel Xeon of
    2026-12-16 reached 1e-10 with the same packages; the floor moves with the
    CPU's rounding)."""
    d = {"name": "bud", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
         "curvature": {"value": 0.013, "area": 50265.0}}
    gap = {}
    for n in (100, 200):
        paper = solve(_scene(d, n, "paper", gtol=1e-9))
        frame = solve(_scene(d, n, "frame", gtol=1e-9))
        assert paper.converged and frame.converged
        gap[n] = abs(paper.pole_height / frame.pole_height - 1)
        assert gap[n] < 2e-6
        assert paper.energy["total"] == pytest.approx(frame.energy["total"], rel=1e-8)
        assert float(paper.profile.r[-1]) == pytest.approx(float(frame.profile.r[-1]), rel=1e-9)
    assert gap[200] < 0.5 * gap[100]
    # A flat patch: the clamped radius is the flat radius at once.
    flat = solve(with_changes(_scene(d, 60, "paper"), {"curvature.value": 0.0}))
    assert flat.converged and flat.pole_height == pytest.approx(0.0, abs=1e-9)


def test_kinetics_honours_the_edge_key(tmp_path):
    """A short linker kinetics run under a point force on a small patch: every
    step is solved with the scene's edge condition."""
    d = {"name": "k", "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 2.0e5},
         "mesh": {"nodes": 40}, "force": {"value": 3.0},
         "linkers": {"stiffness": 0.1, "density": 1e-5, "zeta": 0.1}, "time": {"duration": 4.0, "step": 2.0}}
    runs = {}
    for edge in ("paper", "frame"):
        scene = with_changes(scene_from_dict(d), {"membrane.edge": edge})
        steps = []
        runs[edge] = simulate(scene, tmp_path / edge, progress=False, on_step=lambda st, row: steps.append(row))
        assert runs[edge].ok and len(steps) == 2
    paper, frame = runs["paper"].final, runs["frame"].final
    assert isinstance(paper.problem, ClampedProblem) and paper.edge_iterations >= 1
    assert frame.edge_iterations is None and not isinstance(frame.problem, ClampedProblem)
    assert float(paper.profile.area) == pytest.approx(2.0e5, rel=1e-7)
    # The edge is bent here, so the conditions give different heights (paper higher: lambda(S) is lower).
    assert paper.pole_height > frame.pole_height * (1 + 1e-3)


def test_cli_edge_words(tmp_path, capsys):
    """`bvp --edge` takes the scene's words, defaults to membrane.edge, and keeps
    `energymin` as a deprecated name of "frame"; `check` says which is modelled."""
    toml = tmp_path / "s.toml"
    toml.write_text('name = "s"\n[membrane]\nkappa_kBT = 90.0\ntension = 0.001\narea = 3.0e5\n'
                    "[mesh]\nnodes = 40\n[curvature]\nvalue = 0.013\narea = 50265.0\n")
    assert main(["check", str(toml)]) == 0
    assert "paper: lambda(S) = lambda0" in capsys.readouterr().out
    out = {}
    for word in (None, "frame", "energymin"):
        o = tmp_path / f"o_{word}"
        assert main(["bvp", str(toml), "-o", str(o), "--quiet"] + ([] if word is None else ["--edge", word])) == 0
        out[word] = json.loads((o / "summary.json").read_text())
    err = capsys.readouterr().err
    assert err.count("deprecated") == 1 and "--edge frame" in err
    assert out[None]["bvp_edge_condition"] == "paper"
    assert out[None]["bvp_edge_tension"] == pytest.approx(0.001, rel=1e-6)
    assert out["frame"]["bvp_edge_condition"] == out["energymin"]["bvp_edge_condition"] == "frame"
    assert out["frame"]["pole_height"] == pytest.approx(out["energymin"]["pole_height"], rel=1e-12)
    assert out["frame"]["bvp_edge_tension"] > 0.001 * 1.05
    # `run` writes the edge iteration count (null under "frame").
    assert main(["run", str(toml), "-o", str(tmp_path / "run"), "--quiet"]) == 0
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["edge_iterations"] >= 1 and s["scene"]["membrane"]["edge"] == "paper"


def test_bad_edge_word_is_refused(tmp_path, capsys):
    toml = tmp_path / "s.toml"
    toml.write_text('name = "s"\n[membrane]\nkappa_kBT = 90.0\nedge = "free"\n')
    assert main(["check", str(toml)]) == 2
    err = capsys.readouterr().err
    assert "membrane.edge" in err and '"paper", "frame"' in err


def test_tether_paper_force_is_f0_on_a_large_patch():
    """The 3 um tether of examples/tether (60 nodes): under the paper condition
    the holding force tends to f0 = 2 pi sqrt(kappa lambda0) (the BVP gives f0
    to 2e-8); the frame condition's is 0.08% above."""
    d = {"name": "t", "membrane": {"kappa": KAPPA, "tension": 0.01, "area": 4.0e7}, "pole": {"height": 3000.0}}
    f0 = closed_forms.tether_force(KAPPA, 0.01)
    paper = solve(_scene(d, 100, "paper", gtol=1e-6))
    frame = solve(_scene(d, 100, "frame", gtol=1e-6))
    assert paper.converged and frame.converged
    assert abs(paper.pole_force / f0 - 1) < abs(frame.pole_force / f0 - 1)


@pytest.mark.parametrize("case", ["budget", "exhausted"])
def test_an_edge_failure_note_names_the_radius_it_solved(case):
    """A failed root find reports the clamped solve it ended on: the radius in
    the note is the returned profile's edge radius and the excess area is that
    profile's.  (The root find's current radius is the next one it would try;
    the notes named it: 1735.21 nm for a profile clamped at 1735.24 nm, and
    "below 252.3 nm" for a patch last solved at 282.1 nm.)"""
    if case == "budget":  # the iteration budget ends the loop before the area is met
        d = {"membrane": {"kappa": KAPPA, "tension": 0.01, "area": 1.0e7}, "pole": {"height": 1000.0},
             "mesh": {"nodes": 40}, "solver": {"maxiter": 60}}
        pattern = r"clamped at edge radius ([0-9.e+]+) nm holds ([-+][0-9.e+]+) nm\^2 more"
    else:  # a force past the tether barrier draws the edge in to the root find's floor
        f0 = closed_forms.tether_force(KAPPA, 0.01)
        d = {"membrane": {"kappa": KAPPA, "tension": 0.01, "area": 1.0e6}, "force": {"value": 1.5 * f0},
             "mesh": {"nodes": 40}}
        pattern = r"finds no edge radius on this patch: clamped at ([0-9.e+]+) nm \([0-9.]+ of the flat patch radius\)" \
                  r" the patch holds ([-+][0-9.e+]+) nm\^2 more"
    scene = scene_from_dict(d)
    eq = solve(scene)
    assert not eq.converged
    found = re.search(pattern, eq.message)
    assert found, eq.message
    radius, excess = float(found.group(1)), float(found.group(2))
    assert radius == pytest.approx(eq.profile.r[-1], rel=1e-5), eq.message
    assert excess == pytest.approx(eq.profile.area - scene.membrane.area, rel=1e-2), eq.message


@pytest.mark.parametrize("edge", ["paper", "frame"])
def test_pole_iterations_count_what_the_pole_height_needed(edge, monkeypatch):
    """``pole_iterations`` counts the minimisations of the last stage up to the
    one after which the pole sat at its height for good (the pole height is
    recorded after every minimisation here).  Under "paper" the same loop goes
    on minimising to place the edge radius: measured 3 of 4 on this tether
    (the count was the joint loop's, 4); under "frame" the loop is the pole's."""
    from energymin.solvers import mechanics

    heights, stage_starts = [], []
    real = mechanics.minimize

    def recording(prob, x, *args, **kwargs):
        m = real(prob, x, *args, **kwargs)
        heights.append(float(prob.profile(m.x).pole_height))
        return m

    monkeypatch.setattr(mechanics, "minimize", recording)
    scene = _scene(TETHER_SMALL, 40, edge, gtol=1e-6)
    eq = solve(scene, progress=lambda message: stage_starts.append(len(heights)))
    assert eq.converged, eq.message
    h = scene.pole.height
    last = numpy.array(heights[stage_starts[-2]:])
    off = numpy.flatnonzero(numpy.abs(last - h) > 1e-6 * h)
    needed = off[-1] + 2 if off.size else 1
    assert eq.pole_iterations == needed, (eq.pole_iterations, last - h)
    if edge == "paper":
        assert eq.edge_iterations == last.size > eq.pole_iterations
    else:
        assert eq.pole_iterations == last.size


def test_a_pole_off_its_height_is_reported():
    """The note comes from the returned profile: a budget spent before the pole
    reaches its height says how far off it is (before, the note came only
    when the loop's count reached MAX_OUTER = 200)."""
    scene = with_changes(_scene(TETHER_SMALL, 40, "paper", gtol=1e-6), {"solver.maxiter": 30})
    eq = solve(scene)
    assert not eq.converged
    assert abs(eq.pole_height - 1000.0) > 1e-3
    found = re.search(r"pole height not reached: ([0-9.]+) nm against pole.height = 1000 nm", eq.message)
    assert found, eq.message
    assert float(found.group(1)) == pytest.approx(eq.pole_height, rel=1e-7)
