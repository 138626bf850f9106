"""The kinetics time loop: determinism, resume after SIGKILL, step-size convergence."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy
import pytest

from energymin.output import formats
from energymin.scene import scene_from_dict, with_changes
from energymin.app import simulate as simulate_module
from energymin.solvers.equilibrium import solve
from energymin.app.simulate import run_kinetics, self_touching, simulate
from energymin.output.checkpoint import State
from energymin.output.names import CHECKPOINT_FILE as CHECKPOINT

BASE = {
    "name": "kinetics",
    "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6},
    "mesh": {"nodes": 40},
    "force": {"value": 5.0},
    "linkers": {"stiffness": 0.1, "density": 1e-5, "zeta": 0.1},
    "time": {"duration": 16.0, "step": 2.0, "checkpoint_every": 2},
}

SCENE_TOML = """
name = "kinetics"
[membrane]
kappa_kBT = 90.0
tension = 0.001
area = 4.0e6
[mesh]
nodes = 40
[force]
value = 5.0
[linkers]
stiffness = 0.1
density = 1e-5
zeta = 0.1
[noise]
amplitude = 0.002
seed = 7
[time]
duration = 40.0
step = 2.0
checkpoint_every = 2
"""


def test_time_series_is_physical(tmp_path):
    scene = scene_from_dict(BASE)
    run, summary = run_kinetics(scene, tmp_path / "out", progress=False)
    ts = formats.read_csv_table(tmp_path / "out" / "timeseries.csv")
    assert list(ts["step"]) == list(range(9))
    assert numpy.allclose(ts["t"], 2.0 * numpy.arange(9))
    assert numpy.all(ts["converged"])
    # Under a constant force the linkers at the pole unbind monotonically
    # toward their steady state and the pole rises.
    assert numpy.all(numpy.diff(ts["phi_pole"]) < 0)
    assert numpy.all(numpy.diff(ts["pole_height"]) > 0)
    assert summary["events"]["stop_reason"] == "completed"
    assert not (tmp_path / "out.partial").exists()
    with numpy.load(tmp_path / "out" / "result.npz") as f:
        assert int(f["count"]) >= 2 and f["t"][0] == 0.0


@pytest.mark.parametrize("coupling", ["split", "heun"])
def test_noise_is_reproducible(tmp_path, coupling):
    noisy = dict(BASE, noise={"amplitude": 0.01, "initial": 0.02, "seed": 3},
                 time={"duration": 6.0, "step": 2.0, "coupling": coupling})
    a = simulate(scene_from_dict(noisy), tmp_path / "a", progress=False)
    b = simulate(scene_from_dict(noisy), tmp_path / "b", progress=False)
    c = simulate(scene_from_dict(dict(noisy, noise={"amplitude": 0.01, "initial": 0.02, "seed": 4})),
                 tmp_path / "c", progress=False)
    pa = [r["pole_height"] for r in a.state.rows]
    assert pa == [r["pole_height"] for r in b.state.rows]
    assert pa != [r["pole_height"] for r in c.state.rows]
    assert numpy.all((a.state.phi >= 0) & (a.state.phi <= 1))


def test_resume_after_sigkill_equals_uninterrupted(tmp_path):
    """Killed at a random checkpoint (ENERGYMIN_FAULT_SEED=<seed> repeats one), resumed."""
    import random

    seed = int(os.environ.get("ENERGYMIN_FAULT_SEED", random.SystemRandom().randrange(2**32)))
    at_step = random.Random(seed).randrange(2, 14)
    print(f"ENERGYMIN_FAULT_SEED={seed}: killed once a checkpoint of step >= {at_step} exists")
    scene_file = tmp_path / "k.toml"
    scene_file.write_text(SCENE_TOML)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", "energymin", "run", str(scene_file), "--quiet"]
    # The reference: uninterrupted.
    ref = subprocess.run(cmd + ["-o", str(tmp_path / "ref")], env=env, capture_output=True, text=True)
    assert ref.returncode == 0, ref.stderr
    # Killed once a checkpoint past at_step exists, then resumed.
    out = tmp_path / "out"
    proc = subprocess.Popen(cmd + ["-o", str(out)], env=env)
    ckpt = tmp_path / "out.partial" / CHECKPOINT
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if ckpt.exists():
            try:
                with numpy.load(ckpt) as f:
                    if int(f["step"]) >= at_step:
                        break
            except Exception:  # being replaced right now
                pass
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists()  # nothing half-written in place of the output
    with numpy.load(ckpt) as f:  # the checkpoint survived intact
        killed_at = int(f["step"])
    assert at_step <= killed_at < 20
    res = subprocess.run(cmd + ["-o", str(out), "--resume"], env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    a = formats.read_csv_table(tmp_path / "ref" / "timeseries.csv")
    b = formats.read_csv_table(out / "timeseries.csv")
    assert list(a["step"]) == list(b["step"]) == list(range(21))
    for col in ("t", "pole_height", "z_max", "phi_pole", "energy"):
        numpy.testing.assert_allclose(b[col], a[col], rtol=1e-9, err_msg=col)


def _final_state_by_steps(tmp_path, changes, counts):
    """Pole height and phi at the pole after 32 s, for each step count."""
    # One node distribution for all runs (no regridding), so that only the
    # time discretisation differs between them.
    scene = scene_from_dict(dict(BASE, time={"duration": 32.0, "step": 2.0, "regrid_every": 1000}))
    scene = with_changes(scene, changes)
    ends = {}
    for steps in counts:
        s = with_changes(scene, {"time.step": 32.0 / steps})
        run = simulate(s, tmp_path / f"steps{steps}", progress=False)
        last = run.state.rows[-1]
        assert all(r["converged"] for r in run.state.rows)
        ends[steps] = numpy.array([last["pole_height"], last["phi_pole"]])
    return ends


def _observed_order(ends, counts, ref):
    errs = numpy.array([numpy.abs(ends[n] - ends[ref]) for n in counts])  # (len(counts), 2)
    order = -numpy.polyfit(numpy.log(counts), numpy.log(errs), 1)[0]
    return errs, order


def test_split_coupling_first_order_even_at_a_loose_tolerance(tmp_path):
    """The splitting's error falls at (at least) first order in the step.

    At ``solver.gtol = 1e-4`` a fixed tolerance left an error floor: the
    pole-height errors against a 64-step reference were 2.9e-2, 5.5e-3,
    1.8e-2, 3.6e-3 nm at 2, 4, 8, 16 steps (not monotone; warm starts
    already within the tolerance stood).  With the step's tolerance relative
    to its warm start (``time.relative_gtol``) they are 5.1e-3, 1.6e-3,
    6.4e-4, 2.5e-4 nm, an observed order of 1.4 for z and phi alike.
    """
    counts = [2, 4, 8, 16]
    ends = _final_state_by_steps(tmp_path, {"solver.gtol": 1e-4}, counts + [64])
    errs, order = _observed_order(ends, counts, 64)
    print(f"observed order (pole height, phi_pole): {order}; errors {errs.T}")
    assert numpy.all(numpy.diff(errs, axis=0) < 0), errs
    assert numpy.all(order > 0.9), (order, errs)


def test_heun_coupling_second_order(tmp_path):
    """The Heun predictor-corrector is second order and has the same limit.

    Measured: pole-height errors 1.6e-3, 3.5e-4, 8.5e-5, 2.0e-5 nm at 2 to
    16 steps against a 64-step reference, an order of 2.09 (phi: 2.08).
    """
    counts = [2, 4, 8, 16]
    heun = _final_state_by_steps(tmp_path / "heun", {"time.coupling": "heun"}, counts + [64])
    errs, order = _observed_order(heun, counts, 64)
    print(f"observed order (pole height, phi_pole): {order}; errors {errs.T}")
    assert numpy.all(order > 1.8), (order, errs)
    # Both couplings approach one solution: the 64-step split run is off by
    # its own first-order error, a quarter of its 16-step error.
    split = _final_state_by_steps(tmp_path / "split", {}, [16, 64])
    split_err16 = numpy.abs(split[16] - split[64])
    assert numpy.all(numpy.abs(heun[64] - split[64]) < 0.5 * split_err16), (heun[64], split[64], split_err16)


@pytest.mark.parametrize("edge", ["paper", "frame"])
def test_warm_start_gradient_of_a_pressure_region_is_the_minimisers(edge):
    """The step's tolerance is relative to the gradient its minimisation starts
    from.  With ``[pressure] area`` that minimisation holds the region's ring
    frozen at the start shape; at an equilibrium, under unchanged fields, the
    warm start's gradient is then the equilibrium's own (below solver.gtol:
    the step may stand).  Measured before the ring was frozen here: 2.8e-4
    against 4.0e-7 (paper) and 4.7e-7 (frame), 60 nodes."""
    scene = scene_from_dict({
        "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6, "edge": edge},
        "mesh": {"nodes": 60},
        "curvature": {"value": 0.010, "area": 50265.0},
        "pressure": {"value": 1.0e-5, "area": 50265.0},
    })
    eq = solve(scene)
    assert eq.converged, eq.message
    state = State(step=0, t=0.0, x=eq.x, dt_grid=eq.problem.dt, multiplier=0.0,
                                  a_material=eq.profile.a_node, phi=None, ps=None, rng_state=None)
    g0 = simulate_module._warm_start_gradient(scene, state, eq, None, None)
    assert g0 <= scene.solver.gtol
    assert g0 == pytest.approx(eq.scaled_gradient, rel=1e-6)


def test_self_touching():
    th = numpy.linspace(0, 1.9 * numpy.pi, 400)
    # A circle that nearly closes on itself: the ends are 2 R sin(0.05 pi) apart.
    r, z = 50 * numpy.sin(th) + 60, 50 * numpy.cos(th)
    gap = 2 * 50 * numpy.sin(0.05 * numpy.pi)
    assert self_touching(r, z, 1.1 * gap)
    assert not self_touching(r, z, 0.9 * gap)
    # A smooth, tight but open turn does not count.
    assert not self_touching(numpy.linspace(0, 100, 50), numpy.zeros(50), 3.0)


ROOT = Path(__file__).resolve().parents[1]

RUNAWAY_TOML = """
name = "runaway"
[membrane]
kappa_kBT = 90.0
tension = 0.001
area = 4.0e7
[mesh]
nodes = 40
[force]
value = 12.0
[linkers]
stiffness = 0.1
density = 1e-5
zeta = 1.0
[time]
duration = 600.0
step = 20.0
"""

RUNAWAY = dict(
    BASE,
    mesh={"nodes": 40},
    membrane={"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
    force={"value": 12.0},  # the tether barrier 2 pi sqrt(kappa lambda0) is 3.84 pN
    linkers={"stiffness": 0.1, "density": 1e-5, "zeta": 1.0},
    time={"duration": 600.0, "step": 20.0},
)


def test_runaway_above_the_barrier_stops_with_its_cause(tmp_path):
    """12 pN on linkers that let go: a runaway event, exit code 1, not a length."""
    scene_file = tmp_path / "runaway.toml"
    scene_file.write_text(RUNAWAY_TOML)
    out = tmp_path / "out"
    res = subprocess.run([sys.executable, "-m", "energymin", "run", str(scene_file), "-o", str(out), "--quiet"],
                         capture_output=True, text=True, cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert res.returncode == 1, res.stderr
    assert "runaway" in res.stderr and "tether barrier" in res.stderr
    summary = json.loads((out / "summary.json").read_text())
    ev = summary["events"]
    assert ev["runaway_t"] is not None and ev["runaway_t"] == ev["stop_t"] < 600.0
    assert ev["stop_reason"] == ev["runaway"] and ev["runaway"].startswith("runaway: the 12 pN force")
    assert summary["converged"] is False
    ts = formats.read_csv_table(out / "timeseries.csv")
    assert list(ts["event"]).count("runaway") == 1 and ts["event"][-1] == "runaway"
    # What the check saw: the pole linkers gone, the pole rising step after step.
    assert ts["phi_pole"][-1] < 0.01
    assert numpy.all(numpy.diff(ts["pole_height"][-6:]) > 0)
    # Switched off, the same scene keeps going past that time: its length
    # grows by a step-dependent amount, which the check refuses to report.
    off = simulate(with_changes(scene_from_dict(RUNAWAY), {"time.runaway_steps": 0,
                                                           "time.duration": ev["runaway_t"] + 100.0}),
                   tmp_path / "off", progress=False)
    assert off.stop_reason == "completed"
    rises = numpy.diff([r["pole_height"] for r in off.state.rows[-6:]])
    assert numpy.all(rises > 0)


def test_sub_barrier_force_with_linkers_letting_go_is_no_runaway(tmp_path):
    """3 pN < 3.84 pN: the membrane alone holds it; the pole settles, no runaway."""
    # A long Bell length: the linkers at the pole let go (phi_pole ~ 0), as
    # in the runaway; only the force is below the barrier.
    linkers = dict(RUNAWAY["linkers"], bond_length=3.0)
    scene = scene_from_dict(dict(RUNAWAY, force={"value": 3.0}, linkers=linkers))
    run = simulate(scene, tmp_path / "w", progress=False)
    assert run.stop_reason == "completed" and run.ok
    assert "runaway_t" not in run.state.events
    rows = run.state.rows
    assert rows[-1]["phi_pole"] < 0.01
    # ... and the pole settles: each rise smaller than the one before
    # (measured: 0.68, 0.61, 0.54, 0.48, 0.43 nm at 169 nm, a relaxation).
    rises = numpy.diff([r["pole_height"] for r in rows[-6:]])
    assert numpy.all(numpy.diff(rises) < 0) and rises[-1] < 0.01 * rows[-1]["pole_height"], rises


class _Stop(Exception):
    pass


def test_extrapolated_starts_find_the_same_steps_and_resume_to_the_bit(tmp_path):
    """simulate(..., trend_steps=3) starts each step from the quadratic through
    the last three: the equilibria it reaches are the default's to the solver
    tolerance (about as close as L-BFGS and Newton at one tolerance), and a run
    stopped after a checkpoint and resumed continues it to the bit (the trend
    is dropped at every checkpoint, as a resumed run has none)."""
    scene = scene_from_dict(dict(BASE, time={"duration": 16.0, "step": 2.0, "checkpoint_every": 4}))
    last = simulate(scene, tmp_path / "last", progress=False)
    trend = simulate(scene, tmp_path / "trend", progress=False, trend_steps=3)
    newton = simulate(with_changes(scene, {"solver.method": "newton"}), tmp_path / "newton", progress=False)
    heights = [numpy.array([r["pole_height"] for r in run.state.rows]) for run in (last, trend, newton)]
    spread = numpy.max(numpy.abs(heights[0] - heights[2]))
    # both differences are two minimisers' stops at one tolerance (measured
    # 4.9e-4 and 4.2e-4 nm on 47 nm): within twice the L-BFGS / Newton one
    assert 0 < spread < 1e-4 * numpy.max(heights[0])
    assert numpy.max(numpy.abs(heights[1] - heights[0])) <= 2 * spread
    # and the extrapolated starts were taken: the default's path is
    # deterministic, so a trend that were ignored would stop on the same bits
    assert numpy.max(numpy.abs(heights[1] - heights[0])) > 0.0

    def stop_at_six(state, row):
        if state.step == 6:
            raise _Stop

    work = tmp_path / "resumed"
    with pytest.raises(_Stop):
        simulate(scene, work, progress=False, on_step=stop_at_six, trend_steps=3)
    resumed = simulate(scene, work, resume=True, progress=False, trend_steps=3)
    assert resumed.state.rows[4]["step"] == 4
    for col in ("t", "pole_height", "z_max", "phi_pole", "energy"):
        assert [r[col] for r in resumed.state.rows] == [r[col] for r in trend.state.rows], col
    with pytest.raises(ValueError, match="trend_steps"):
        simulate(scene, tmp_path / "bad", progress=False, trend_steps=4)
