"""Starting shapes for the minimiser.

L-BFGS from a flat patch finds small deformations easily but stalls on
large ones (a tether, a bud).  A starting shape close to the answer, on a
node distribution adapted to it, avoids that.  Each guess is a tangent
angle psi(s) on a fine arclength grid, made area-consistent with the patch
(the flat tail takes whatever area the shape leaves), then sampled onto an
adapted distribution of ``n`` segments.
"""

import numpy

from energymin.physics import closed_forms
from energymin.solvers import grid
from energymin.physics import model

__all__ = ["initial_guess", "tether_angles", "sample_guess"]


def tether_angles(s, radius, height):
    """Tangent angle of a capped tube joined to the plane by a quarter circle.

    A hemispherical cap of radius ``radius``, a tube of that radius and a
    quarter-circle base of the same radius, total height ``height``; flat
    beyond.  psi < 0 on the outward cap.

    Parameters
    ----------
    s : (m,) float
        Arclength from the pole, nm.
    radius, height : float
        nm, with ``height >= 2 radius``.
    """
    s = numpy.asarray(s, float)
    cap = 0.5 * numpy.pi * radius
    tube = max(height - 2.0 * radius, 0.0)
    psi = numpy.where(s < cap, -s / radius, -0.5 * numpy.pi)
    base_start = cap + tube
    psi = numpy.where(s >= base_start, -0.5 * numpy.pi + (s - base_start) / radius, psi)
    return numpy.where(s >= base_start + cap, 0.0, psi)


def _area_of(s, psi):
    ds = numpy.diff(s)
    mid = 0.5 * (psi[1:] + psi[:-1])
    r = numpy.concatenate([[0.0], numpy.cumsum(ds * numpy.cos(mid))])
    return r, numpy.sum(numpy.pi * (r[1:] + r[:-1]) * ds)


def sample_guess(psi_of_s, shape_length, area, n):
    """An area-consistent guess sampled on an adapted distribution.

    Parameters
    ----------
    psi_of_s : callable
        psi(s) for s in [0, shape_length], nm -> rad (flat beyond).
    shape_length : float
        Arclength of the non-flat part, nm.
    area : float
        Patch area, nm^2.
    n : int
        Number of segments.

    Returns
    -------
    dt, x : (n,) float
        Node distribution and segment angles.
    """
    s = numpy.linspace(0.0, shape_length, 20001)
    psi = psi_of_s(s)
    r, used = _area_of(s, psi)
    if used >= area:
        raise ValueError("the starting shape needs more area than the patch has")
    r_edge = numpy.sqrt(r[-1] ** 2 + (area - used) / numpy.pi)
    tail = r_edge - r[-1]
    s_tail = shape_length + numpy.linspace(0.0, tail, 2001)[1:]
    s_all = numpy.concatenate([s, s_tail])
    psi_all = numpy.concatenate([psi, numpy.zeros(s_tail.size)])
    c1 = numpy.gradient(psi_all, s_all)
    dt = grid.adapted(s_all, c1, n)
    t_mid = numpy.cumsum(dt) - 0.5 * dt
    x = numpy.interp(t_mid * s_all[-1], s_all, psi_all)
    return dt, x


def initial_guess(scene, n):
    """Starting distribution and angles for a scene, ``n`` segments.

    Pole-height control beyond two tether radii starts from a capped tube
    (:func:`tether_angles`); everything else starts flat on a distribution
    graded toward the pole over :func:`energymin.physics.model.core_length`.
    """
    m = scene.membrane
    area = m.area
    if scene.mesh.distribution == "uniform":
        dt = grid.uniform(n)
        if scene.pole is None:
            return dt, numpy.zeros(n)
    if scene.pole is not None:
        radius = closed_forms.tether_radius(m.kappa, m.tension)
        h = scene.pole.height
        if h >= 2.0 * radius:
            length = numpy.pi * radius + (h - 2.0 * radius)
            dt_g, x = sample_guess(lambda s: tether_angles(s, radius, h), length, area, n)
            if scene.mesh.distribution == "uniform":
                return dt, grid.resample_angles(dt_g, x, dt)
            return dt_g, x
    if scene.mesh.distribution == "uniform":
        return dt, numpy.zeros(n)
    length = numpy.sqrt(area / numpy.pi)
    flat = numpy.linspace(0.0, length, 4001)  # s = r on the flat start, a = pi r^2
    edges = [(x / length, d * length) for x, d in grid.material_edges(scene, flat, flat, numpy.pi * flat**2)]
    return grid.graded(n, model.core_length(scene) / length, edges), numpy.zeros(n)
