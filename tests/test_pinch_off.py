"""The pinch-off stop of the kinetics loop, end to end through the command line.

A cheap scene that pinches: the 60-node coat bud of examples/bud
(C = 0.013 1/nm, which already overhangs with a neck of ~45 nm) on a sparse
linker layer, with ``time.pinch_radius`` set to 100 nm, so the first step
ends the run.  docs/kinetics.md: a pinch-off ends the run, says so in
``events.stop_reason``, and is an outcome, not a failure (exit code 0).
The same scene with the default 3 nm radius runs to the end.
"""

import json

import numpy
import pytest

from energymin.output import formats
from energymin.output.names import PROFILE_FILE, SUMMARY_FILE
from energymin.app.cli import main

SCENE = """
name = "pinch"
[membrane]
kappa_kBT = 90.0
tension = 0.001
[mesh]
nodes = 60
[curvature]
value = 0.013
area = 50265.0
[linkers]
stiffness = 0.05
zeta = 0.1
density = 1.0e-6
[time]
duration = 100.0
steps = 4
"""


def run(tmp_path, pinch_radius):
    scene = tmp_path / f"pinch_{pinch_radius:g}.toml"
    scene.write_text(SCENE + f"pinch_radius = {pinch_radius!r}\n")
    out = tmp_path / f"out_{pinch_radius:g}"
    code = main(["run", str(scene), "-o", str(out), "--quiet"])
    summary = json.loads((out / SUMMARY_FILE).read_text())
    return code, summary, out


def neck_from_profile(r):
    """The narrowest radius beyond the bud's equator (the first maximum of r), nm."""
    i = int(numpy.argmax(numpy.diff(r) < 0))  # first node where r starts to fall
    assert i > 0, "no overhang in the profile"
    return float(numpy.min(r[i:]))


def test_a_neck_narrower_than_the_pinch_radius_ends_the_run(tmp_path):
    code, summary, out = run(tmp_path, 100.0)
    assert code == 0  # an outcome of the physics, not a failure
    ev = summary["events"]
    assert ev["stop_reason"].startswith("pinch-off: neck radius")
    assert ev["stop_t"] == 25.0 and summary["kinetics"]["steps"] == 1  # the first of 4 steps
    assert ev["first_overhang_t"] is not None and ev["first_overhang_t"] <= ev["stop_t"]
    # the neck, measured here from the written profile, is below the radius
    prof = formats.read_profile(out / PROFILE_FILE)
    neck = neck_from_profile(prof["r"])
    assert neck < 100.0
    assert summary["neck_radius"] == pytest.approx(neck, rel=0.05)
    # the run stopped: no rows after the stop
    ts = formats.read_csv_table(out / "timeseries.csv")
    assert list(ts["t"]) == [0.0, 25.0]


def test_a_wide_neck_runs_to_the_end(tmp_path):
    code, summary, _ = run(tmp_path, 3.0)
    assert code == 0
    assert summary["events"]["stop_reason"] == "completed"
    assert summary["kinetics"]["steps"] == 4 and summary["events"]["stop_t"] is None
    assert summary["neck_radius"] > 3.0
