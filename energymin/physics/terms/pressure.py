"""Pressure across the membrane.

``p`` (pN/nm^2) is positive when it pushes outward (+z).

*Whole patch* (``[pressure]`` without ``area``): E_p = -p V, V the volume
between the membrane and the cortex plane z = 0.  The load p n is
conservative: the patch edge sits on the plane, which closes the volume.

*Inner area only* (``pressure.area``): a normal load p sigma(a) n on the
region a < area of the material (area) coordinate, sigma a smooth step
(:class:`~energymin.physics.fields.CoatStep` of value 1).  This load has no
potential (docs/model.md, "Pressure on part of the membrane"): every
closure of the region's volume adds a ring force at the region's edge.
The term used by the minimiser is the slab closure plus that ring force
with the ring's r^2 frozen,

    E = p sum_j sigmabar_j V_j  +  pi p int sigma'(a) R(a) z(a) da,

V_j the frustum volume pi (r_j^2 + r_j r_j+1 + r_j+1^2) dz_j / 3 of segment
j (negative pV_j summed is -p V), sigmabar_j the exact mean of sigma over
the segment's area interval, and R(a) the frozen ring radius squared
(:func:`frozen_ring`).  Its gradient is the load p sigma n exactly when
R = r^2: the fixed point :func:`energymin.solvers.equilibrium.solve` iterates.
Evaluated with R = r^2 the two terms add up to -p V_region, V_region =
int sigma(a) 2 pi r z dr, the volume between the region and the plane
z = 0 (the value reported as the pressure "energy"; for sigma = 1 it is
-p V).  The integral of sigma' is exact per segment, with z R linear in a
on the segment, so a step narrower than a segment costs no order.
"""

import autograd.numpy as np
import numpy

from energymin.physics.fields import CoatStep, MaterialField
from energymin.physics.profile import zero_column
from energymin.physics.terms import Term

__all__ = ["energy", "region_energy", "term", "region", "WholePatch", "frozen_ring", "ring_force", "region_volume"]


def energy(profile, pressure):
    """Whole-patch pressure energy -p V, pN nm."""
    return -pressure * profile.volume


class WholePatch:
    """sigma = 1 on the whole patch: ``pressure.area >= membrane.area``.

    Evaluated by the region's code (:func:`region_energy`), it reproduces
    the whole-patch term -p V: the ring weights vanish and each segment's
    mean is 1.
    """

    area = float("inf")
    width = None

    def at(self, a):
        """sigma at area coordinates ``a`` ((..., m)) -> ones (..., m), a constant."""
        return numpy.ones(numpy.shape(a))

    def integral(self, bounds, a_node=None):
        """Integral of sigma over consecutive intervals of ``bounds`` ((..., m+1)): (..., m)."""
        return np.diff(bounds, axis=-1)

    def integrals(self, bounds, a_node=None):
        """Integrals of sigma and sigma^2 over consecutive intervals of ``bounds`` ((..., m+1)): two (..., m)."""
        d = self.integral(bounds)
        return d, d


def region(value_area, edge_width, patch_area):
    """The unit step sigma(a) of a pressure region, or None without ``pressure.area``.

    Parameters
    ----------
    value_area : float or None
        ``pressure.area``, nm^2 (None: the whole patch).
    edge_width : float or None
        Width of the step, nm^2.
    patch_area : float
        ``membrane.area``, nm^2: a region at least this large is the whole patch.

    Returns
    -------
    CoatStep, WholePatch (area >= patch_area) or None (area None: the
    whole-patch term -p V)
    """
    if value_area is None:
        return None
    if value_area >= patch_area:
        return WholePatch()
    return CoatStep(1.0, value_area, edge_width)


def _weights(profile, step):
    """Per-segment step weights on the area coordinate.

    Returns
    -------
    mean : (..., n) float
        Mean of sigma over each segment's area interval.
    w0, w1 : (..., n) float
        int (1 - t) dsigma and int t dsigma over each segment, t the
        fraction of the segment's area (the weights of its two end nodes).
    """
    a = profile.a_node
    mean = step.integral(a) / np.diff(a, axis=-1)
    sig = step.at(a)
    w1 = sig[..., 1:] - mean
    w0 = mean - sig[..., :-1]
    return mean, w0, w1


def _frustums(profile):
    r = profile.r
    return np.pi * (r[..., :-1] ** 2 + r[..., :-1] * r[..., 1:] + r[..., 1:] ** 2) / 3.0 * profile.dz


def ring_force(profile, step, ring=None):
    """pi int sigma'(a) R(a) z-weight: the frozen ring term per unit p and z.

    Returns the (..., n+1) nodal weights c_i such that the ring term is
    p sum_i c_i z_i (nm^2); ``ring`` is R(a) (a field, nm^2) or None for
    the profile's own r^2.
    """
    _, w0, w1 = _weights(profile, step)
    R = profile.r**2 if ring is None else ring.at(profile.a_node)
    zero = zero_column(w0)
    return np.pi * R * (np.concatenate([w0, zero], axis=-1) + np.concatenate([zero, w1], axis=-1))


def region_energy(profile, pressure, step, ring=None):
    """Energy of the minimiser's pressure term on a region, pN nm (float, or (...,) for a batch).

    Parameters
    ----------
    profile : Profile
    pressure : float
        p, pN/nm^2.
    step : CoatStep
        The region's unit step sigma(a).
    ring : field with ``at(a)`` or None
        Frozen R(a), nm^2; None uses the profile's own r^2 (the value at a
        fixed point, -p V_region up to the discretisation).
    """
    mean, _, _ = _weights(profile, step)
    slab = pressure * np.sum(mean * _frustums(profile), axis=-1)
    return slab + pressure * np.sum(ring_force(profile, step, ring) * profile.z, axis=-1)


def region_volume(profile, step):
    """V_region = int sigma(a) 2 pi r z dr over the polyline, nm^3 (numpy).

    Each segment's exact int 2 pi r z dr (r, z linear on it) times the mean
    of sigma there; for sigma = 1 this is the volume V.
    """
    mean, _, _ = _weights(profile, step)
    r, z = numpy.asarray(profile.r), numpy.asarray(profile.z)
    dr, dz = numpy.diff(r), numpy.diff(z)
    r0, z0 = r[:-1], z[:-1]
    cyl = 2.0 * numpy.pi * dr * (r0 * z0 + 0.5 * (r0 * dz + z0 * dr) + dr * dz / 3.0)
    return float(numpy.sum(numpy.asarray(mean) * cyl))


def frozen_ring(profile):
    """R(a) = r(a)^2 of a solved profile, as a field on the area coordinate."""
    return MaterialField(numpy.asarray(profile.a_node, float), numpy.asarray(profile.r, float) ** 2)


def term(pressure, step=None, ring=None):
    """Bind the parameters: a function of the profile alone.

    ``step`` None: the whole patch, -p V.  Otherwise the region term of
    :func:`region_energy` with the frozen ``ring`` (None: the profile's own
    r^2; for evaluation, not for minimisation).
    """
    if step is None:
        return Term(lambda profile: energy(profile, pressure))
    return Term(lambda profile: region_energy(profile, pressure, step, ring))
