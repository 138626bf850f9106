"""Node distributions along the profile.

A distribution is a vector ``dt`` of arclength fractions, one per segment
(positive, summing to 1).  Three are provided:

* :func:`uniform` -- equal segments;
* :func:`graded` -- half the nodes spread evenly over the whole patch and
  half concentrated in a *core* of given length at the pole, where loads
  and coats act (the start of a solve);
* :func:`adapted` -- equidistribution of the monitor
  ``M(s) = sqrt(alpha^2 + psi_s^2)`` of a solved profile, where alpha is
  the mean turning rate, so that half the nodes follow the arclength and
  half the turning of the tangent (the pole cap, a neck, a coat edge).

Monitors are smoothed so that neighbouring segments differ in length by a
bounded ratio, which keeps the curvature differences second-order.
"""

import numpy

__all__ = ["uniform", "graded", "adapted", "equidistribute", "resample_angles"]


def uniform(n):
    """Equal arclength fractions, (n,)."""
    return numpy.full(n, 1.0 / n)


def equidistribute(t, density, n, smoothing=4, max_ratio=1.3):
    """Fractions of ``n`` segments each carrying an equal share of ``density``.

    Parameters
    ----------
    t : (m,) float
        Increasing sample positions in [0, 1] (fractions of arclength).
    density : (m,) float
        Positive node density there.
    n : int
        Number of segments wanted.
    smoothing : int
        Passes of a [1, 2, 1]/4 filter on the density.
    max_ratio : float
        Largest allowed ratio of the densities of neighbouring samples per
        unit of ``1/n``, enforced by limiting the density's log-slope.

    Returns
    -------
    dt : (n,) float
    """
    t = numpy.asarray(t, float)
    d = numpy.maximum(numpy.asarray(density, float), 1e-300)
    for _ in range(smoothing):
        d = numpy.concatenate([[d[0]], 0.25 * d[:-2] + 0.5 * d[1:-1] + 0.25 * d[2:], [d[-1]]])
    # Limit the growth of segment length between neighbours: in terms of the
    # cumulative density u, the log-density may fall by at most
    # log(max_ratio) per 1/n of u.  Fine regions are widened (the density
    # of their neighbours is raised), never eroded.  Two sweeps each way.
    for _ in range(2):
        u = _cumulative(t, d)
        u = u / u[-1]
        lim = numpy.log(max_ratio) * n
        # logd_i <- max(logd_i, logd_{i-1} - c_i), c_i = lim (u_i - u_{i-1}),
        # forward then backward: with W the running sum of c, a running
        # maximum of logd + W (vectorised; the same numbers as the loops).
        logd = numpy.log(d)
        W = lim * u
        logd = numpy.maximum.accumulate(logd + W) - W
        logd = (numpy.maximum.accumulate((logd - W)[::-1]) + W[::-1])[::-1]
        d = numpy.exp(logd)
    u = _cumulative(t, d)
    u = u / u[-1]
    nodes = numpy.interp(numpy.linspace(0.0, 1.0, n + 1), u, t)
    nodes[0], nodes[-1] = 0.0, 1.0
    dt = numpy.diff(nodes)
    return dt / dt.sum()


def _cumulative(t, d):
    return numpy.concatenate([[0.0], numpy.cumsum(0.5 * (d[1:] + d[:-1]) * numpy.diff(t))])


def graded(n, core_fraction):
    """Half the nodes in the first ``core_fraction`` of the arclength.

    Parameters
    ----------
    n : int
        Number of segments.
    core_fraction : float
        Length of the core as a fraction of the total arclength, in (0, 1].
    """
    c = float(numpy.clip(core_fraction, 1e-6, 1.0))
    t = numpy.linspace(0.0, 1.0, 4001)
    t = numpy.unique(numpy.concatenate([t, numpy.linspace(0.0, c, 2001)]))
    density = 1.0 + numpy.where(t <= c, 1.0 / c, 0.0)
    return equidistribute(t, density, n)


def adapted(s, c1, n, floor=None):
    """A distribution of ``n`` segments adapted to a solved profile.

    Parameters
    ----------
    s : (m+1,) float
        Node arclengths of the solved profile, nm.
    c1 : (m+1,) float
        Its meridional curvature d psi/ds at the nodes, 1/nm.
    n : int
        Number of segments wanted.
    floor : float or None
        The arclength weight alpha (1/nm); default: the mean turning rate
        ``int |c1| ds / S``, so that half the nodes follow the turning.
    """
    s = numpy.asarray(s, float)
    L = s[-1]
    c1 = numpy.abs(numpy.asarray(c1, float))
    turning = numpy.sum(0.5 * (c1[1:] + c1[:-1]) * numpy.diff(s))
    alpha = floor if floor is not None else max(turning / L, 1e-12)
    density = numpy.sqrt(alpha**2 + c1**2)
    return equidistribute(s / L, density, n)


def resample_angles(dt_old, psi_old, dt_new):
    """Carry segment angles from one distribution to another.

    The angle of each segment is taken as the tangent at its midpoint and
    interpolated linearly in the arclength fraction, with psi = 0 at both
    ends.

    Parameters
    ----------
    dt_old : (m,) float
    psi_old : (m,) float
    dt_new : (n,) float

    Returns
    -------
    psi_new : (n,) float
    """
    t_old = numpy.concatenate([[0.0], numpy.cumsum(dt_old) - 0.5 * dt_old, [1.0]])
    p_old = numpy.concatenate([[0.0], psi_old, [0.0]])
    t_new = numpy.cumsum(dt_new) - 0.5 * dt_new
    return numpy.interp(t_new, t_old, p_old)
