"""The extremes suite (energymin.extremes): at and beyond the seed's
parameter ranges every scene converges, with an energy that checks out, a
small scaled gradient and an embedded profile, or stops and says why.

The fast subset runs here; the whole grid is a slow test
(``pytest -m slow tests/test_extremes.py``) whose table is in docs/accuracy.md.
"""

import pytest

from energymin import extremes


@pytest.fixture(scope="module")
def fast_rows():
    return {r["name"]: r for r in extremes.run_grid(extremes.cases(full=False))}


def test_no_case_fails(fast_rows):
    bad = {n: r["reason"] for n, r in fast_rows.items() if r["status"] == "FAIL"}
    assert not bad, bad


def test_every_stop_names_its_reason(fast_rows):
    for r in fast_rows.values():
        if r["status"] == "stopped":
            assert len(r["reason"]) > 20, r


def test_converged_cases_check_out(fast_rows):
    conv = [r for r in fast_rows.values() if r["status"] == "converged"]
    assert len(conv) >= 3
    for r in conv:
        assert r["finite"] and not r["crosses_itself"]
        assert r["energy_rel_error"] <= extremes.ENERGY_RTOL


def test_force_past_the_tether_barrier_stops_on_the_reservoir(fast_rows):
    """30 pN against f0 = 3.8 pN on a bare membrane: no equilibrium on a
    reservoir; the solve stops after its first stage and says so."""
    r = fast_rows["force F=30 lambda=0.001"]
    assert r["status"] == "stopped"
    assert "tether barrier" in r["reason"] and "stopped after stage 1" in r["reason"]


def test_linkers_hold_the_same_force(fast_rows):
    """Stiff, strongly bound linkers (rho k_lin = 2e-4 pN/nm^3) hold 30 pN to
    a deformation of tens of nm."""
    r = fast_rows["force F=30 k_lin=0.5 zeta=0.001"]
    assert r["status"] == "converged"
    assert 1.0 < r["pole_height"] < 100.0


def test_overlapping_bud_is_reported(fast_rows):
    """C = 0.05 1/nm on the 50265 nm^2 coat wants buds of radius 20 nm, more
    than the coat can close: the profile passes through itself."""
    r = fast_rows["coat C=0.05 kappa=10kBT lambda=0.0001"]
    assert r["status"] == "stopped"
    assert "crosses itself" in r["reason"]


def test_neck_finer_than_the_nodes_is_reported(fast_rows):
    """A 3 nm neck on a stiff, tense membrane: refining from 41 to 50 nodes
    would pass the neck through the axis; the solve keeps the 41-node result
    and says it is not the 100 nodes asked for."""
    r = fast_rows["coat C=0.03 kappa=150kBT lambda=0.1"]
    assert r["status"] == "stopped"
    assert "crosses the axis" in r["reason"] and r["admissible"]


def test_format_table_has_a_row_per_case(fast_rows):
    text = extremes.format_table(list(fast_rows.values()))
    assert sum(1 for line in text.splitlines() if line.startswith("| ")) == len(fast_rows) + 1


@pytest.mark.slow
def test_whole_grid(tmp_path):
    rows = extremes.run_grid()
    (tmp_path / "extremes.md").write_text(extremes.format_table(rows))
    bad = {r["name"]: r["reason"] for r in rows if r["status"] == "FAIL"}
    assert not bad, bad
    assert len(rows) == len(extremes.GRID)
