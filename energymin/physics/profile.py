"""Geometry of an axisymmetric polyline profile.

The membrane is a surface of revolution about the z axis.  Its generating
curve (the *profile*) is a polyline of ``n + 1`` nodes from the pole
(node 0, on the axis) to the patch edge (node ``n``, on the cortex plane
z = 0).  The unknowns are the tangent angles of the ``n`` segments,

    r' = cos(psi),  z' = sin(psi),

so that the pole sits exactly on the axis (``r[0] = 0``) and the edge
exactly on the plane (``z[n] = 0``) for any values of the unknowns.  The
boundary conditions psi = 0 at the pole and at the edge enter the
curvatures at the end nodes.

Curvatures live on the nodes, on the *dual cell* of each node, which runs
from the midpoint of the segment before it to the midpoint of the segment
after it (half cells at the two ends).  With segment angles ``psi_j``
(the exact tangent at the segment midpoint for a circle) and dual lengths
``h_i = (l_{i-1} + l_i) / 2``:

    c1_i = (psi_i - psi_{i-1}) / h_i          meridional curvature
    c2_i = sin(psibar_i) / r_i                parallel curvature
    H_i  = -(c1_i + c2_i) / 2                 mean curvature

``psibar_i`` is the mean of the two adjacent segment angles.  At the pole
``sin(psi)/r -> psi_s`` so ``c2_0 = c1_0``; the sign makes a cap that
bulges toward +z have ``H > 0`` (a sphere of radius R: ``H = +1/R``).
Each dual cell's area is the exact area of the two half frustums it spans,
so the cell areas add up to the exact area of the revolved polyline.

All functions are written for autograd: no in-place assignment, and every
division by r is guarded with the double-``where`` idiom so that no NaN
reaches a gradient.

Every quantity broadcasts over leading *batch* axes: angles ``psi`` of
shape ``(..., n)`` give node quantities of shape ``(..., n+1)`` and totals
of shape ``(...,)`` (sums run over the last axis, pads are
:func:`zero_column`), so that one traced evaluation can hold many profiles
(the finite-difference Hessian, :mod:`energymin.solvers.hessian`).
"""

from functools import cached_property

import autograd.numpy as np
import numpy  # plain numpy for what is not differentiated (masks, inputs)
from scipy.spatial import cKDTree

__all__ = [
    "Profile",
    "build_profile",
    "profile_for_area",
    "lengths_for_area",
    "angles_from_points",
    "safe_divide",
    "zero_column",
    "self_intersections",
    "self_contact",
]


def safe_divide(num, den, mask, fill):
    """``num / den`` where ``mask`` is False, ``fill`` where it is True.

    The double-``where`` idiom: the denominator is replaced by 1 under the
    mask *before* dividing, so neither the value nor the gradient of the
    discarded branch can be NaN or inf.

    Parameters
    ----------
    num, den : (..., m) float
    mask : (..., m) bool
        Entries where the quotient is not to be formed.
    fill : (..., m) float or float
        Value used where ``mask`` is True.
    """
    den_safe = np.where(mask, 1.0, den)
    return np.where(mask, fill, num / den_safe)


def zero_column(x):
    """Plain zeros shaped ``x.shape[:-1] + (1,)``: the column that pads a
    node quantity at the pole or the edge, for any leading batch axes."""
    return numpy.zeros(numpy.shape(x)[:-1] + (1,))


def _cumsum0(x):
    """Cumulative sum along the last axis with a leading zero: (..., n) -> (..., n+1)."""
    return np.concatenate([zero_column(x), np.cumsum(x, axis=-1)], axis=-1)


class Profile:
    """Nodes, curvatures, cell areas and volume of a polyline profile.

    Each quantity is computed when it is first read and then kept, so an
    energy that needs only some of them (a tether has no volume, a scene
    without linkers no heights but the pole's) traces only those: under
    autograd every operation not done is one not differentiated.  Build one
    with :func:`build_profile` or :func:`profile_for_area`.

    Attributes (n segments, n + 1 nodes, pole first; a batch of profiles
    carries the same leading axes ``...`` on every one)
    -------------------------------------------------
    r : (..., n+1) node radii, nm; r[..., 0] = 0
    z : (..., n+1) node heights, nm; z[..., -1] = 0
    pole_height : (...,), z[..., 0], nm
    s : (..., n+1) arclength from the pole at the nodes, nm
    psi : (..., n) segment tangent angles, rad
    lengths : (..., n) segment lengths, nm
    psi_node : (..., n+1) tangent angle at the nodes, rad
    cell_length : (..., n+1) dual-cell arclength h_i, nm
    c1 : (..., n+1) meridional curvature d psi / ds, 1/nm
    c2 : (..., n+1) parallel curvature sin(psi) / r, 1/nm (c1 at a pole)
    H : (..., n+1) mean curvature, 1/nm, positive for a cap toward +z
    cell_area : (..., n+1) dual-cell areas, nm^2
    a_node : (..., n+1) area coordinate (area from the pole) at the nodes, nm^2
    a_mid : (..., n) area coordinate at the segment midpoints, nm^2
    area : (...,), total area, nm^2
    volume : (...,), volume between the surface and z = 0, nm^3
    excess_area : (...,), area - pi r_edge^2, nm^2

    ``r``, ``z`` and ``a_node`` may be given instead (keywords of the same
    names, shapes as above): they are then taken as they are, not summed
    from the segments, and ``pole_height`` is ``z[..., 0]``.
    """

    def __init__(self, psi, lengths, closed=False, psi_end=0.0, r=None, z=None, a_node=None):
        self.psi = psi
        self.lengths = lengths
        self.closed = closed
        self.psi_end = psi_end
        # Node quantities given instead of summed from the segments (the
        # lifted energy of :mod:`energymin.solvers.reduced_hessian`, where
        # they are unknowns of their own): everything downstream reads them.
        for name, value in (("r", r), ("z", z), ("a_node", a_node)):
            if value is not None:
                self.__dict__[name] = value
        self._z_given = z is not None

    @property
    def n(self):
        """Number of segments."""
        return self.psi.shape[-1]

    @cached_property
    def dz(self):
        """(n,) height change along each segment, nm."""
        return self.lengths * np.sin(self.psi)

    @cached_property
    def r(self):
        return _cumsum0(self.lengths * np.cos(self.psi))

    @cached_property
    def z(self):
        zc = _cumsum0(self.dz)
        return zc - zc[..., -1:]

    @cached_property
    def pole_height(self):
        if self._z_given:
            return self.z[..., 0]
        return -np.sum(self.dz, axis=-1)

    @cached_property
    def s(self):
        return _cumsum0(self.lengths)

    @cached_property
    def cell_length(self):
        zero = zero_column(self.lengths)
        half = np.concatenate([zero, 0.5 * self.lengths, zero], axis=-1)  # (..., n+2)
        return half[..., :-1] + half[..., 1:]

    @cached_property
    def c1(self):
        zero = zero_column(self.psi)
        psi_ext = np.concatenate([zero, self.psi, zero + self.psi_end], axis=-1)  # pole, segments, edge
        return (psi_ext[..., 1:] - psi_ext[..., :-1]) / self.cell_length

    @cached_property
    def psi_node(self):
        psi = self.psi
        zero = zero_column(psi)
        return np.concatenate([zero, 0.5 * (psi[..., :-1] + psi[..., 1:]), zero + self.psi_end], axis=-1)

    @cached_property
    def c2(self):
        on_axis = numpy.zeros(self.n + 1, dtype=bool)
        on_axis[0] = True
        if self.closed:
            on_axis[-1] = True
        # At a pole sin(psi)/r -> d psi/ds: both principal curvatures agree.
        return safe_divide(np.sin(self.psi_node), self.r, on_axis, self.c1)

    @cached_property
    def H(self):
        return -0.5 * (self.c1 + self.c2)

    @cached_property
    def _half_areas(self):
        # Exact areas of the half frustums on each side of a node.
        r = self.r
        r_mid = 0.5 * (r[..., :-1] + r[..., 1:])
        area_lo = np.pi * (r[..., :-1] + r_mid) * 0.5 * self.lengths  # half segment after node j
        area_hi = np.pi * (r_mid + r[..., 1:]) * 0.5 * self.lengths  # half segment before node j+1
        return r_mid, area_lo, area_hi

    @cached_property
    def cell_area(self):
        _, lo, hi = self._half_areas
        zero = zero_column(lo)
        return np.concatenate([lo, zero], axis=-1) + np.concatenate([zero, hi], axis=-1)

    @cached_property
    def a_node(self):
        _, lo, hi = self._half_areas
        return _cumsum0(lo + hi)

    @cached_property
    def a_mid(self):
        return self.a_node[..., :-1] + self._half_areas[1]

    @cached_property
    def area(self):
        return self.a_node[..., -1]

    @cached_property
    def volume(self):
        # Volume between the surface and the plane z = 0, from the edge to
        # the pole: sum of pi r^2 dz over the frustums (exact for the polyline).
        r = self.r
        return -np.sum(np.pi * (r[..., :-1] ** 2 + r[..., :-1] * r[..., 1:] + r[..., 1:] ** 2) / 3.0 * self.dz,
                       axis=-1)

    @cached_property
    def excess_area(self):
        # area - pi r_edge^2 as a sum of non-negative terms: per segment
        # pi (r_j + r_j+1) (l_j - dr_j) = 2 pi r_mid l_j (1 - cos psi_j).
        # Exact for the polyline and free of the cancellation of the difference.
        r_mid = self._half_areas[0]
        return np.sum(4.0 * np.pi * r_mid * self.lengths * np.sin(0.5 * self.psi) ** 2, axis=-1)


def build_profile(psi, lengths, closed=False, psi_end=0.0):
    """The geometry of a polyline profile (computed lazily).

    Parameters
    ----------
    psi : (n,) float
        Tangent angle of each segment, rad, measured from the +r direction
        toward +z.  A cap bulging toward +z has ``psi < 0``.
    lengths : (n,) float
        Segment lengths, nm, all > 0.
    closed : bool
        If True the last node is a second pole on the axis (a closed
        surface such as a sphere); otherwise it is the patch edge.
    psi_end : float
        Tangent angle at the last node (0 at a patch edge, -pi at the far
        pole of a closed profile traversed as psi decreases).

    Returns
    -------
    Profile
        The geometry; see the attributes of :class:`Profile`.  The edge
        node is placed on z = 0 (``z[-1] == 0``).
    """
    return Profile(psi, lengths, closed, psi_end)


def profile_for_area(psi, dt, area):
    """The profile of segment angles ``psi`` on a patch of prescribed area.

    Same as ``build_profile(psi, lengths_for_area(psi, dt, area))``, with
    the radii of the unit-scale profile reused (fewer traced operations).

    Parameters
    ----------
    psi : (..., n) float
        Segment angles, rad; leading axes are a batch of profiles, each
        with its own length scale.
    dt : (n,) float
        Fractions of the total arclength, positive, summing to 1.
    area : float
        Total membrane area of the patch, nm^2.

    Returns
    -------
    Profile
    """
    scale, r_unit = _area_scale(psi, dt, area)
    return Profile(psi, scale * dt, r=scale * r_unit)


def _area_scale(psi, dt, area):
    """The length scale L of :func:`lengths_for_area` ((..., 1), one per
    profile of a batch) and the radii at L = 1 ((..., n+1))."""
    r_unit = _cumsum0(dt * np.cos(psi))
    g = np.sum(np.pi * (r_unit[..., :-1] + r_unit[..., 1:]) * dt, axis=-1, keepdims=True)
    return np.sqrt(area / g), r_unit


def lengths_for_area(psi, dt, area):
    """Segment lengths that give a profile of prescribed total area.

    The segment lengths are ``L * dt`` with a common scale ``L``.  The area
    of the revolved polyline is homogeneous of degree 2 in ``L``, so
    ``L = sqrt(area / g(psi))`` where ``g`` is the area at ``L = 1``.  This
    keeps the patch a fixed piece of material while its edge radius is free.

    Parameters
    ----------
    psi : (n,) float
        Segment angles, rad.
    dt : (n,) float
        Fractions of the total arclength, positive, summing to 1.
    area : float
        Total membrane area of the patch, nm^2.

    Returns
    -------
    lengths : (n,) float
        Segment lengths, nm.
    """
    return _area_scale(psi, dt, area)[0] * dt


def angles_from_points(r, z):
    """Segment angles and lengths of a polyline given by its nodes.

    Not for differentiated code (it uses arctan2); used to sample analytic
    shapes and to read profiles written by other codes.

    Parameters
    ----------
    r, z : (n+1,) float
        Node coordinates from the pole, nm.

    Returns
    -------
    psi : (n,) float
        Segment angles in (-pi, pi], unwrapped to be continuous, rad.
    lengths : (n,) float
        Segment lengths, nm.
    """
    dr = numpy.diff(numpy.asarray(r, float))
    dz = numpy.diff(numpy.asarray(z, float))
    lengths = numpy.hypot(dr, dz)
    if numpy.any(lengths <= 0):
        raise ValueError("profile has repeated nodes (a segment of zero length)")
    psi = numpy.unwrap(numpy.arctan2(dz, dr))
    return psi, lengths


def _orient(p0, p1, q):
    """Twice the signed area of the triangle (p0, p1, q); arrays of points (..., 2)."""
    return (p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1]) - (p1[..., 1] - p0[..., 1]) * (q[..., 0] - p0[..., 0])


def _segments_cross(a, b, c, d):
    """Whether closed segments ab and cd meet (touching counts); (m, 2) arrays, (m,) bool."""
    d1, d2 = _orient(a, b, c), _orient(a, b, d)
    d3, d4 = _orient(c, d, a), _orient(c, d, b)
    cross = (d1 * d2 <= 0) & (d3 * d4 <= 0)
    # collinear disjoint segments pass the sign test: require overlapping boxes
    boxes = numpy.all((numpy.minimum(a, b) <= numpy.maximum(c, d)) & (numpy.minimum(c, d) <= numpy.maximum(a, b)),
                      axis=-1)
    return cross & boxes


def _near_pairs(points, radii):
    """Pairs (i, j) with |points[j] - points[i]| <= radii[i], from a k-d tree.

    Parameters
    ----------
    points : (m, 2) float
    radii : (m,) float

    Returns
    -------
    (k, 2) int
        Every such pair once per i that finds it (i may equal j).
    """
    tree = cKDTree(points)
    hits = tree.query_ball_point(points, radii)
    counts = numpy.fromiter((len(h) for h in hits), dtype=int, count=len(hits))
    if counts.sum() == 0:
        return numpy.zeros((0, 2), int)
    i = numpy.repeat(numpy.arange(len(hits)), counts)
    j = numpy.fromiter((k for h in hits for k in h), dtype=int, count=int(counts.sum()))
    return numpy.stack([i, j], axis=1)


def self_intersections(r, z):
    """Pairs of non-adjacent segments of a polyline that cross or touch.

    Plain numpy, not for differentiated code.  A profile whose segments
    cross is not an embedded surface: two parts of the membrane overlap,
    which the energy (it has no steric repulsion) does not forbid.

    Two segments of lengths l_i >= l_j can meet only if their midpoints are
    within l_i of each other, so each segment is tested only against the
    midpoints a k-d tree finds within its own length: O(n log n) for a
    profile whose neighbouring segments have comparable lengths, instead of
    testing all n^2 pairs.

    Parameters
    ----------
    r, z : (n+1,) float
        Node coordinates from the pole, nm.

    Returns
    -------
    (m, 2) int
        Segment index pairs (i, j), i + 2 <= j, whose closed segments
        intersect, sorted; empty (0, 2) for an embedded profile.
    """
    p = numpy.stack([numpy.asarray(r, float), numpy.asarray(z, float)], axis=1)
    a, b = p[:-1], p[1:]
    if len(a) < 3:
        return numpy.zeros((0, 2), int)
    lengths = numpy.hypot(*(b - a).T)
    pairs = _near_pairs(0.5 * (a + b), lengths * (1.0 + 1e-9) + 1e-12)
    pairs = numpy.sort(pairs, axis=1)
    pairs = pairs[pairs[:, 1] >= pairs[:, 0] + 2]
    pairs = numpy.unique(pairs, axis=0)
    i, j = pairs.T
    return pairs[_segments_cross(a[i], b[i], a[j], b[j])]


def self_contact(r, z, gap):
    """True where two far-apart parts of the profile come within ``gap``.

    "Far apart" is more than 2 pi gap of arclength: a smooth turn of radius
    gap brings its ends no closer than 2 gap, so only a real contact of two
    parts of the membrane (a closing neck) counts.  The definition: some node
    lies within ``gap`` of some segment, the closest point of the segment
    more than 2 pi gap of arclength away from the node.

    The cost: the segments are grouped into *chunks* of
    consecutive segments spanning about ``gap`` of arclength each, every
    chunk enclosed by a disc (centre its first node, radius R its farthest
    node).  A node of chunk A within gap of a segment of chunk B needs
    |c_A - c_B| <= R_A + R_B + gap, which a k-d tree of the centres finds
    (each chunk queried within 2 R + gap, so that the larger of a pair finds
    the smaller); pairs of chunks whose arclengths are nowhere more than
    2 pi gap apart cannot hold a far pair and are dropped.  Only the chunks
    left, those that come near a part of the curve far from them along it,
    are searched node by node (each segment against the nodes within
    gap + l/2 of its midpoint).  On an embedded smooth profile there are
    none, and the test is O(n log n) at any resolution (5.6 ms at 5000 nodes,
    benchmarks/self_contact_scaling.py); near a contact (the two sides of a
    closing neck) the searched stretch costs as many pairs as it has nodes
    within gap + l/2 of each segment, its own neighbours along the curve
    included: about N^2 for a stretch of fixed length at segments much
    shorter than the gap (two parallel walls 40 gap long, 1.5 gap apart:
    34, 147 and 500 ms at 2000, 4000 and 8000 nodes, measured in review).

    Parameters
    ----------
    r, z : (n+1,) float
        Node coordinates from the pole, nm.
    gap : float
        Contact distance, nm.

    Returns
    -------
    bool
    """
    if not gap > 0:
        raise ValueError(f"self_contact: gap must be > 0 nm, got {gap!r}")
    p = numpy.stack([numpy.asarray(r, float), numpy.asarray(z, float)], axis=1)
    a, b = p[:-1], p[1:]
    ab = b - a
    lengths = numpy.hypot(*ab.T)
    s = numpy.concatenate([[0.0], numpy.cumsum(lengths)])
    if len(lengths) == 0:
        return False
    # chunks: runs of segments starting in the same gap-long stretch of arclength
    label = numpy.floor(s[:-1] / gap)
    first = numpy.flatnonzero(numpy.concatenate([[True], label[1:] != label[:-1]]))  # (m,) first segment
    nseg = numpy.diff(numpy.concatenate([first, [len(lengths)]]))  # (m,) segments per chunk
    last_node = first + nseg  # (m,) the chunk's end node
    centre = p[first]
    chunk_of_segment = numpy.repeat(numpy.arange(first.size), nseg)
    start_dist = numpy.hypot(*(a - centre[chunk_of_segment]).T)
    radius = numpy.maximum(numpy.maximum.reduceat(start_dist, first), numpy.hypot(*(p[last_node] - centre).T))
    hits = cKDTree(centre).query_ball_point(centre, 2.0 * radius + gap)
    counts = numpy.fromiter((len(h) for h in hits), dtype=int, count=len(hits))
    ca = numpy.repeat(numpy.arange(len(hits)), counts)
    cb = numpy.fromiter((k for h in hits for k in h), dtype=int, count=int(counts.sum()))
    near = numpy.hypot(*(centre[ca] - centre[cb]).T) <= radius[ca] + radius[cb] + gap
    s0, s1 = s[first], s[last_node]
    can_be_far = numpy.maximum(s1[ca] - s0[cb], s1[cb] - s0[ca]) > 2.0 * numpy.pi * gap
    keep = near & can_be_far
    ca, cb = ca[keep], cb[keep]
    if ca.size == 0:
        return False
    # The nodes and segments of the chunks kept, tested as the definition says:
    # each segment against the nodes a k-d tree finds within gap + l/2 of its midpoint.
    chunks = numpy.zeros(first.size, bool)
    chunks[ca] = chunks[cb] = True
    segs = numpy.flatnonzero(chunks[chunk_of_segment])
    nodes = numpy.union1d(segs, segs + 1)
    found = cKDTree(p[nodes]).query_ball_point(0.5 * (a[segs] + b[segs]), gap + 0.5 * lengths[segs])
    counts = numpy.fromiter((len(h) for h in found), dtype=int, count=len(found))
    seg = numpy.repeat(segs, counts)
    node = nodes[numpy.fromiter((k for h in found for k in h), dtype=int, count=int(counts.sum()))]
    L2 = numpy.maximum(numpy.sum(ab[seg] * ab[seg], axis=1), 1e-300)  # as the all-pairs definition rounds it
    d = p[node] - a[seg]
    t = numpy.clip(numpy.sum(d * ab[seg], axis=1) / L2, 0.0, 1.0)
    dist = numpy.linalg.norm(p[node] - (a[seg] + t[:, None] * ab[seg]), axis=1)
    s_seg = s[seg] + t * numpy.sqrt(L2)
    far = numpy.abs(s[node] - s_seg) > 2.0 * numpy.pi * gap
    return bool(numpy.any(far & (dist < gap)))
