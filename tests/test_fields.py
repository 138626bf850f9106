"""Material fields (energymin.physics.fields): the monotone PCHIP slopes of MaterialField."""

import warnings

import numpy
from scipy.interpolate import PchipInterpolator

from energymin.solvers.equilibrium import solve
from energymin.physics.fields import MaterialField, _pchip_slopes
from energymin.scene import scene_from_dict


def test_interior_slopes_are_scipys_pchip():
    """Fritsch-Carlson slopes at the interior nodes, against scipy's PCHIP
    (another implementation; its end slopes use another formula)."""
    rng = numpy.random.default_rng(3)
    x = numpy.cumsum(rng.uniform(0.1, 2.0, 40))
    for y in (numpy.cumsum(rng.uniform(0.0, 1.0, 40)), rng.normal(size=40), numpy.exp(-x)):
        mine = _pchip_slopes(x, y)
        theirs = PchipInterpolator(x, y).derivative()(x)
        assert numpy.allclose(mine[1:-1], theirs[1:-1], rtol=1e-12, atol=1e-14)


def test_underflowing_differences_emit_no_warning():
    """phi of a stiff linker falls to 1e-300 and below next to 0: differences
    that underflow once divided into (the weighted harmonic mean took w / d,
    'overflow encountered in divide').  No warning, finite slopes, and the
    slopes stay monotone: zero where the data turn or flatten, of the data's
    sign elsewhere."""
    a = numpy.linspace(0.0, 1.0e5, 9)
    phi = numpy.array([1e-2, 1e-200, 1e-300, 1e-310, 5e-324, 0.0, 0.0, 1e-320, 1e-3])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = _pchip_slopes(a, phi)
        field = MaterialField(a, phi)
        values = field.at(numpy.linspace(0.0, 1.0e5, 101))
    assert numpy.all(numpy.isfinite(m)) and numpy.all(numpy.isfinite(values))
    d = numpy.diff(phi)
    interior = m[1:-1]
    turn = d[:-1] * d[1:] <= 0
    assert numpy.all(interior[turn] == 0.0)
    assert numpy.all(interior[~turn] * d[:-1][~turn] >= 0.0)
    assert numpy.all(values >= 0.0)  # monotone pieces: no undershoot below 0


def test_stiff_linker_steady_state_emits_no_runtime_warning():
    """The linker steady state under a 10 pN force with stiff linkers (k_lin
    5 pN/nm, delta 3 nm): Bell's law lets them go, phi_eq underflows, and
    the bare membrane cannot hold 10 pN (f0 = 3.8 pN), so the solve is cut
    by its budget (maxiter 300, phi down to 1e-301 by then).  Before, the
    field of a fixed-point iterate warned there ('overflow encountered in
    divide', energymin/fields.py)."""
    scene = scene_from_dict({
        "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4e6}, "mesh": {"nodes": 40},
        "force": {"value": 10.0}, "solver": {"maxiter": 300},
        "linkers": {"stiffness": 5.0, "density": 1e-5, "zeta": 0.001, "bond_length": 3.0},
    })
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        eq = solve(scene)
    assert numpy.min(eq.phi) < 1e-300  # the regime that warned
    assert numpy.all(numpy.isfinite(eq.profile.z)) and numpy.all(numpy.isfinite(eq.phi))


def test_values_between_interior_nodes_are_scipys_pchip():
    """The cubic in powers of t (Horner form) against scipy's PCHIP on the
    intervals whose two slopes scipy and the field share (not those at the
    ends), at random points and on the nodes; constant beyond the table."""
    rng = numpy.random.default_rng(4)
    x = numpy.cumsum(rng.uniform(0.1, 2.0, 30))
    for y in (numpy.cumsum(rng.uniform(0.0, 1.0, 30)), rng.normal(size=30), numpy.exp(-x)):
        field, theirs = MaterialField(x, y), PchipInterpolator(x, y)
        a = numpy.concatenate([rng.uniform(x[1], x[-2], 200), x[1:-1]])
        assert numpy.allclose(field.at(a), theirs(a), rtol=1e-13, atol=1e-14 * numpy.max(numpy.abs(y)))
        below, above = field.at(numpy.array([x[0] - 5.0, x[-1] + 5.0]))
        assert below == y[0] and above == y[-1]
