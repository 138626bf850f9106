"""Bell's-law kinetics of the membrane-cortex linkers, advanced exactly.

The bound fraction phi at each node obeys

    dphi/dt = k_on (1 - phi) - k_off(z) phi,
    k_off(z) = k_off0 exp(k_lin z delta / k_BT),   zeta = k_off0 / k_on,

with z the local height above the cortex (nm), k_lin the stiffness of one
linker (pN/nm) and delta the bond length (nm). At fixed z the equation is
linear with constant coefficients, so one step is the exact relaxation

    phi(t + dt) = phi_eq + (phi - phi_eq) exp(-(k_on + k_off) dt),
    phi_eq = k_on / (k_on + k_off) = 1 / (1 + zeta e^(k_lin z delta / k_BT)),

a convex combination of phi and phi_eq: it stays in [0, 1] for any dt >= 0.
The seed's explicit Euler step is unstable once k_off dt > 2, which Bell's
exponential reaches quickly at large z. The Bell exponent is clipped at 700
so that k_off never overflows.

The height enters signed, as the seed writes it (``bell="signed"``, the
default of ``linkers.bell``): below the cortex (z < 0) the linkers bind
longer than at rest.  ``bell="absolute"`` uses |z|: stretched or
compressed, a linker lets go faster.  One function,
:func:`energymin.physics.closed_forms.bell_exponent`, decides the form for the update,
its steady state and the static linker fixed point alike.
"""

from __future__ import annotations

import numpy

from energymin.physics.closed_forms import bell_exponent, phi_eq
from energymin.physics.units import KBT

__all__ = ["off_rate", "steady_state", "step"]

def off_rate(z, stiffness, bond_length, k_on, zeta, kbt=KBT, bell="signed"):
    """Unbinding rate k_off = zeta k_on exp(k_lin z delta / k_BT), 1/s.

    Parameters
    ----------
    z : array_like
        Height above the cortex, nm.
    stiffness : float
        k_lin, pN/nm per linker.
    bond_length : float
        delta, nm.
    k_on : float
        Binding rate, 1/s.
    zeta : float
        k_off0 / k_on.
    kbt : float
        Thermal energy, pN nm.
    bell : {"signed", "absolute"}
        z or |z| in the exponent (:func:`energymin.physics.closed_forms.bell_exponent`).

    Returns
    -------
    ndarray
        k_off at each z, 1/s (the exponent clipped at 700).
    """
    with numpy.errstate(under="ignore"):
        return zeta * k_on * numpy.exp(bell_exponent(z, stiffness, bond_length, kbt, bell))


def steady_state(z, stiffness, bond_length, zeta, kbt=KBT, bell="signed"):
    """Steady bound fraction phi_eq(z) (:func:`energymin.physics.closed_forms.phi_eq`)."""
    return phi_eq(numpy.asarray(z, dtype=float), stiffness, bond_length, zeta, kbt, bell)


def step(phi, z, dt, stiffness, bond_length, k_on, zeta, kbt=KBT, bell="signed"):
    """Advance phi by dt at fixed height z, exactly.

    Parameters
    ----------
    phi : (n,) array_like
        Bound fraction at the start of the step, in [0, 1].
    z : (n,) array_like
        Height held during the step, nm (broadcast against phi).
    dt : float
        Time step, s, >= 0.
    stiffness, bond_length, k_on, zeta, kbt, bell
        As in :func:`off_rate`.

    Returns
    -------
    ndarray
        phi_eq + (phi - phi_eq) exp(-(k_on + k_off) dt), in [0, 1] (the clip
        only guards against rounding).
    """
    dt_arr = numpy.asarray(dt, dtype=float)
    if not numpy.all(numpy.isfinite(dt_arr)) or numpy.any(dt_arr < 0):
        raise ValueError("dt must be finite and >= 0")
    phi = numpy.asarray(phi, dtype=float)
    z = numpy.asarray(z, dtype=float)
    k_off = off_rate(z, stiffness, bond_length, k_on, zeta, kbt, bell)
    eq = steady_state(z, stiffness, bond_length, zeta, kbt, bell)
    # (k_on + k_off) dt may overflow to inf far out on Bell's exponential:
    # the decay is then exactly 0, the step lands on phi_eq.
    with numpy.errstate(under="ignore", over="ignore"):
        decay = numpy.exp(-(k_on + k_off) * dt_arr)
    return numpy.clip(eq + (phi - eq) * decay, 0.0, 1.0)
