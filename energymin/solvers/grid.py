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
  half the turning of the tangent (the pole cap, a neck).

*Field edges.*  Where a field of the material coordinate steps -- the coat
edge of the spontaneous curvature, the edge of a pressure region -- the
solution's curvature (coat) or its slope (pressure) changes over the
step's width, in arclength ``w / (2 pi r)`` at the edge (w the step's width
in area, r the radius there), which can be much less than a segment.  The
monitor above, built from psi_s and not from its change, gives that edge a
segment that shrinks only as n^-0.6 (benchmarks/coat_convergence.py).
:func:`material_edges` maps the scene's steps onto a profile as their own
variation ``|d sigma/ds|`` (unit integral), and :func:`adapted` and
:func:`graded` give each edge a fixed share :data:`EDGE_SHARE` of the nodes,
distributed like it, the rest following the monitor.  A step narrower than
the segment the monitor alone would give at its peak is first spread over
that segment (the sech^2 of that width), so a sharp edge is refined in
proportion to n, not to its width, and does not take the rest's nodes.  The
edge's segments then shrink at least as 1/n, and the errors on coat buds
fall monotonically at order 2 (docs/accuracy.md, "Coat buds").

Monitors are smoothed so that neighbouring segments differ in length by a
bounded ratio, which keeps the curvature differences second-order.
"""

import numpy

__all__ = ["uniform", "graded", "adapted", "material_edges", "equidistribute", "resample_angles", "EDGE_SHARE"]

#: Passes of the [1, 2, 1]/4 filter on a monitor (:func:`equidistribute`).
SMOOTHING = 4

#: Share of the nodes given to each field edge by :func:`adapted` and
#: :func:`graded` (docs/discretisation.md, "Node distributions").
EDGE_SHARE = 0.04

#: Samples laid over an edge, in units of its width: 10 per width out to 24
#: widths, where sech^2 has fallen to 4e-21 of its peak.
_EDGE_SAMPLES = numpy.linspace(-24.0, 24.0, 481)


def uniform(n):
    """Equal arclength fractions, (n,)."""
    return numpy.full(n, 1.0 / n)


def equidistribute(t, density, n, smoothing=SMOOTHING, max_ratio=1.3):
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
    d = _smoothed(numpy.maximum(numpy.asarray(density, float), 1e-300), smoothing)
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


def _smoothed(d, passes):
    """``passes`` passes of the [1, 2, 1]/4 filter over the samples, ends kept."""
    for _ in range(passes):
        d = numpy.concatenate([[d[0]], 0.25 * d[:-2] + 0.5 * d[1:-1] + 0.25 * d[2:], [d[-1]]])
    return d


def _cumulative(t, d):
    return numpy.concatenate([[0.0], numpy.cumsum(0.5 * (d[1:] + d[:-1]) * numpy.diff(t))])


def graded(n, core_fraction, edges=()):
    """Half the nodes in the first ``core_fraction`` of the arclength.

    Parameters
    ----------
    n : int
        Number of segments.
    core_fraction : float
        Length of the core as a fraction of the total arclength, in (0, 1].
    edges : sequence of (x, density)
        Field edges as sampled densities (:func:`material_edges`) in
        fractions of the arclength; each gets :data:`EDGE_SHARE` of the
        nodes.
    """
    c = float(numpy.clip(core_fraction, 1e-6, 1.0))
    t = numpy.linspace(0.0, 1.0, 4001)
    t = numpy.unique(numpy.concatenate([t, numpy.linspace(0.0, c, 2001)]))
    density = 1.0 + numpy.where(t <= c, 1.0 / c, 0.0)
    return equidistribute(*_with_edges(t, density, edges, n), n, smoothing=0)


def adapted(s, c1, n, floor=None, edges=()):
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
    edges : sequence of (x, density)
        Field edges as sampled densities in nm, 1/nm
        (:func:`material_edges`); each gets :data:`EDGE_SHARE` of the
        nodes, the rest follow the monitor.
    """
    s = numpy.asarray(s, float)
    L = s[-1]
    c1 = numpy.abs(numpy.asarray(c1, float))
    turning = numpy.sum(0.5 * (c1[1:] + c1[:-1]) * numpy.diff(s))
    alpha = floor if floor is not None else max(turning / L, 1e-12)
    x, density = _with_edges(s, numpy.sqrt(alpha**2 + c1**2), edges, n)
    return equidistribute(x / L, density, n, smoothing=0)


def material_edges(scene, s, r, a):
    """The steps of the scene's material fields, as node densities in arclength.

    The coat edge (``curvature.area``, ``curvature.edge_width``) and the
    edge of a pressure region smaller than the patch (``pressure.area``,
    ``pressure.edge_width``) are tanh steps sigma(a) of width w in the area
    coordinate.  On a profile each becomes the density
    ``|d sigma/ds| = sech^2((a(s) - a_e)/w) 2 pi r(s) / (2 w)``: the step's
    own variation along the arclength, wide where the profile is narrow (a
    neck), normalised to carry 1.

    Parameters
    ----------
    scene : Scene
    s, r, a : (m+1,) float
        Arclength (nm), radius (nm) and area coordinate (nm^2) at the
        nodes of a profile, increasing in ``a``.

    Returns
    -------
    list of (x, density)
        For each step that lies on the profile: sample arclengths x (k,) nm,
        increasing, and the density there (k,) 1/nm, with unit integral.
    """
    steps = []
    if scene.curvature is not None:
        steps.append((scene.curvature.area, scene.curvature.edge_width))
    pr = scene.pressure
    if pr is not None and pr.area is not None and pr.area < scene.membrane.area:
        steps.append((pr.area, pr.edge_width))
    s, r, a = (numpy.asarray(v, float) for v in (s, r, a))
    edges = []
    for area, width in steps:
        if not a[0] < area < a[-1]:
            continue
        a_u = area + width * _EDGE_SAMPLES
        inside = (a_u > a[0]) & (a_u < a[-1])
        x = numpy.interp(a_u[inside], a, s)
        density = _sech2(_EDGE_SAMPLES[inside]) * numpy.pi * numpy.interp(a_u[inside], a, r) / width
        mass = _cumulative(x, density)[-1]
        if mass > 0.0:
            edges.append((x, density / mass))
    return edges


def _sech2(u):
    q = numpy.exp(-2.0 * numpy.abs(u))
    return 4.0 * q / (1.0 + q) ** 2


def _with_edges(x, density, edges, n):
    """A density with each edge's share added, smoothed.

    The density (the monitor) is smoothed on its own samples
    (:data:`SMOOTHING` passes), so that the edges' samples, which move with
    the profile, do not change what the filter sees; it is then normalised to carry ``1 - k EDGE_SHARE``
    and each of the k edges adds ``EDGE_SHARE`` times its own density,
    widened first to the sech^2 of width h about its centroid if it is
    narrower than the segment h the monitor alone gives there for ``n``
    segments (a sech^2 of width w peaks at 1/(2 w)).

    Parameters
    ----------
    x : (m,) float
        Increasing sample positions.
    density : (m,) float
        Positive monitor at ``x``.
    edges : sequence of (xe, de)
        Each edge's increasing samples (k,) and unit-integral density (k,)
        in the unit of ``x`` (zero outside its samples).
    n : int
        Number of segments.

    Returns
    -------
    x, density : (m',) float
        The samples merged with the edges' and the density there, for
        :func:`equidistribute` with ``smoothing=0``.
    """
    density = _smoothed(numpy.maximum(density, 1e-300), SMOOTHING)
    if not edges:
        return x, density
    total = _cumulative(x, density)[-1]
    widened = []
    for xe, de in edges:
        # centroid and peak, not the argmax: they move continuously with the
        # profile, so nearby profiles (two edge conditions) get nearby grids
        centre = _cumulative(xe, xe * de)[-1]
        cell = total / (n * numpy.interp(centre, x, density))
        if 0.5 / numpy.max(de) < cell:
            xw = centre + cell * _EDGE_SAMPLES
            inside = (xw > x[0]) & (xw < x[-1])
            xe, de = xw[inside], _sech2(_EDGE_SAMPLES[inside])
            de = de / _cumulative(xe, de)[-1]
        widened.append((xe, de))
    merged = numpy.unique(numpy.concatenate([x] + [xe for xe, _ in widened]))
    out = numpy.interp(merged, x, density) * (1.0 - EDGE_SHARE * len(edges)) / total
    for xe, de in widened:
        out = out + EDGE_SHARE * numpy.interp(merged, xe, de, left=0.0, right=0.0)
    return merged, out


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
