"""Closed forms the discrete model is checked against.

All in the seed's convention W = kappa (H - C)^2 + lambda (no factor 1/2).
"""

import numpy

__all__ = [
    "tether_radius",
    "tether_force",
    "sphere_bending_energy",
    "cylinder_bending_energy",
    "bending_tension_length",
    "point_force_height_confined",
    "point_force_height_disc",
    "point_force_profile_disc",
    "phi_eq",
    "bell_exponent",
    "BELL_FORMS",
]


def tether_radius(kappa, tension):
    """Radius of a long tether, R0 = sqrt(kappa / (4 lambda)), nm."""
    return numpy.sqrt(kappa / (4.0 * tension))


def tether_force(kappa, tension):
    """Force that holds a long tether, f0 = 2 pi sqrt(kappa lambda), pN."""
    return 2.0 * numpy.pi * numpy.sqrt(kappa * tension)


def sphere_bending_energy(kappa):
    """Bending energy of a closed sphere, 4 pi kappa (any radius), pN nm."""
    return 4.0 * numpy.pi * kappa


def cylinder_bending_energy(kappa, radius, length):
    """Bending energy of a cylinder, kappa/(4 R^2) * 2 pi R L, pN nm."""
    return kappa * numpy.pi * length / (2.0 * radius)


def bending_tension_length(kappa, tension):
    """xi = sqrt(kappa / (2 lambda)), the length over which tension takes over, nm."""
    return numpy.sqrt(kappa / (2.0 * tension))


def point_force_height_confined(force, kappa, tension, confinement):
    """Pole height under a small point force on an infinite confined membrane.

    Linearised (Monge gauge) energy kappa/4 (lap z)^2 + lambda/2 |grad z|^2
    + k/2 z^2, i.e. (kappa/2) lap^2 z - lambda lap z + k z = F delta(r).
    By Hankel transform z(0) = F/(2 pi) int_0^inf q dq / (kappa q^4/2 +
    lambda q^2 + k), evaluated in closed form.

    Parameters
    ----------
    force : float
        pN.
    kappa, tension : float
        pN nm, pN/nm.
    confinement : float
        k = rho phi k_lin, pN/nm^3, > 0.
    """
    a = kappa / 2.0
    # With u = q^2: z0 = F/(4 pi) int_0^inf du / (a u^2 + lambda u + k).
    disc = tension**2 - 4.0 * a * confinement
    if disc > 0:
        sq = numpy.sqrt(disc)
        integral = numpy.log((tension + sq) / (tension - sq)) / sq
    elif disc < 0:
        sq = numpy.sqrt(-disc)
        integral = 2.0 / sq * (numpy.pi / 2.0 - numpy.arctan(tension / sq))
    else:
        integral = 2.0 / tension
    return force / (4.0 * numpy.pi) * integral


def point_force_profile_disc(force, kappa, tension, radius):
    """Linear response to a point force on a clamped disc (no confinement).

    Solves (kappa/2) lap^2 z - lambda lap z = F delta(r) on r < R with
    z(R) = z'(R) = 0 (flat, clamped at the patch edge) and a regular pole:
    z = A + B ln r + C I0(r/xi) + D K0(r/xi), xi = sqrt(kappa/(2 lambda)),
    where the force fixes the singular part (B, D) and the edge fixes A, C.

    Returns
    -------
    z : callable
        z(r) for r in (0, R], nm; z(0) via :func:`point_force_height_disc`.
    """
    from scipy import special  # lazy: start-up time (energymin check loads this module; scipy.special ~0.5 s)

    xi = bending_tension_length(kappa, tension)
    # Point force: the total vertical shear equals F.  With z = -F/(2 pi
    # lambda) [ln r + K0(r/xi)] + A + C I0(r/xi), the combination ln r + K0 is
    # finite at r = 0 (ln r + K0(r/xi) -> ln(2 xi) - gamma) and carries
    # the force; the slope at the pole is zero.
    b = -force / (2.0 * numpy.pi * tension)
    x = radius / xi
    # Edge conditions: z(R) = 0 and z'(R) = 0.
    # d/dr [ln r + K0(r/xi)] = 1/r - K1(r/xi)/xi ; d/dr I0(r/xi) = I1(r/xi)/xi
    slope_singular = b * (1.0 / radius - special.k1(x) / xi)
    c = -slope_singular * xi / special.i1(x)
    a = -(b * (numpy.log(radius) + special.k0(x)) + c * special.i0(x))

    def z(r):
        r = numpy.asarray(r, float)
        return a + b * (numpy.log(r) + special.k0(r / xi)) + c * special.i0(r / xi)

    z.pole = a + b * (numpy.log(2.0 * xi) - numpy.euler_gamma) + c
    return z


def point_force_height_disc(force, kappa, tension, radius):
    """Pole height of :func:`point_force_profile_disc`, nm."""
    return float(point_force_profile_disc(force, kappa, tension, radius).pole)


#: The forms of Bell's law (``linkers.bell``): the height entering k_off.
BELL_FORMS = ("signed", "absolute")


def bell_exponent(z, stiffness, bond_length, kbt, bell="signed"):
    """Bell's exponent k_lin z delta / k_BT (signed) or k_lin |z| delta / k_BT.

    The one place the form of Bell's law is decided: the exact linker
    update, its steady state and the static linker fixed point all call it.

    Parameters
    ----------
    z : array_like
        Height above the cortex, nm.
    stiffness, bond_length : float
        k_lin (pN/nm) and delta (nm).
    kbt : float
        Thermal energy, pN nm.
    bell : {"signed", "absolute"}
        ``"signed"`` (the seed's k_off0 exp(k_lin z delta / k_BT)): a
        membrane pressed below the cortex (z < 0) lowers k_off and binds
        longer.  ``"absolute"``: the spring's tension or compression alike
        speeds unbinding.

    Returns
    -------
    ndarray
        The exponent, clipped above at 700 so that exp never overflows (a
        very negative one underflows to k_off = 0 harmlessly).
    """
    z = numpy.asarray(z, dtype=float)
    if bell == "signed":
        height = z
    elif bell == "absolute":
        height = numpy.abs(z)
    else:
        raise ValueError(f"bell must be one of {', '.join(BELL_FORMS)}; got {bell!r}")
    return numpy.minimum(stiffness * height * bond_length / kbt, 700.0)


def phi_eq(z, stiffness, bond_length, zeta, kbt, bell="signed"):
    """Steady bound fraction under Bell's law at height z.

    phi_eq = e^(-f delta/kBT) / (zeta + e^(-f delta/kBT)), f = k_lin z
    (``bell="signed"``, the seed's) or k_lin |z| (``"absolute"``), written
    as 1 / (1 + zeta e^(f delta / kBT)) with the exponent of
    :func:`bell_exponent`.
    """
    with numpy.errstate(under="ignore"):
        return 1.0 / (1.0 + zeta * numpy.exp(bell_exponent(z, stiffness, bond_length, kbt, bell)))
