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

from functools import cached_property, lru_cache

import autograd.numpy as np
import numpy  # plain numpy for what is not differentiated (masks, inputs)
from autograd.tracer import Box
from scipy.spatial import cKDTree

__all__ = [
    "Profile",
    "Segments",
    "segments_of",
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


def _weighted_sum(x, w, keepdims=False):
    """sum(x * w) over the last axis, (..., n) -> (...,) (or (..., 1) with ``keepdims``).

    Not ``np.dot``: BLAS adds the rows of a batch in another order than a
    single row, and a batch must give each profile's value to the last bit
    (:mod:`energymin.solvers.hessian` differences gradients across batches).
    """
    return np.sum(x * w, axis=-1, keepdims=keepdims)


def _cumsum0(x):
    """Cumulative sum along the last axis with a leading zero: (..., n) -> (..., n+1)."""
    return np.concatenate([zero_column(x), np.cumsum(x, axis=-1)], axis=-1)


class Segments:
    """Constants of the segment lengths at unit scale, formed once per node distribution.

    Every sum the profile forms over its segments or nodes is a sum of the
    unknowns (cos psi, sin psi, the radii) against weights that depend on
    the segment lengths ``d`` alone.  A profile of lengths ``L d`` (a node
    distribution ``dt`` and the length scale L) reads them here instead of
    tracing them under autograd at every evaluation.  ``d`` may also be an
    autograd value (lengths that are differentiated): the weights are then
    traced like any other quantity.

    Parameters
    ----------
    d : (..., n) float
        Segment lengths at unit scale.

    Attributes
    ----------
    d : (..., n) the lengths
    h : (..., n+1) dual-cell lengths (d_{i-1} + d_i) / 2, half cells at the ends
    inv_h : (..., n+1) 1 / h
    node_angle : (n+1,) weights w of the node angles psibar = psi_ext[1:] - w dpsi:
        1 at the pole (psibar = 0), 1/2 inside (the mean of the two segments),
        0 at the last node (psibar = psi_end)
    ring : (..., n+1) 2 pi h: a cell's area per unit radius of its node (0 at the
        pole, whose radius is 0)
    cap : (..., n) pi d^2 / 4: the cells' end corrections per unit cos(psi)
    area : (..., n) pi d_k (d_k + 2 sum_{j>k} d_j): the area of the revolved
        polyline at unit scale is linear in cos(psi), ``sum(area * cos(psi))``
    pi_d, two_pi_d, minus_d, minus_third_pi_d : (..., n) pi d, 2 pi d, -d, -pi d / 3
    """

    def __init__(self, d):
        self.d = d
        zero = zero_column(d)
        self.h = 0.5 * (np.concatenate([zero, d], axis=-1) + np.concatenate([d, zero], axis=-1))
        self.inv_h = 1.0 / self.h
        n = numpy.shape(d)[-1]
        self.node_angle = numpy.concatenate([[1.0], numpy.full(n - 1, 0.5), [0.0]])
        self.ring = 2.0 * np.pi * self.h * numpy.concatenate([[0.0], numpy.ones(n)])
        self.cap = 0.25 * np.pi * d**2
        # sum_{j>k} d_j: the running sum from the edge, less the segment itself
        outside = np.cumsum(d[..., ::-1], axis=-1)[..., ::-1] - d
        self.area = np.pi * d * (d + 2.0 * outside)
        self.pi_d = np.pi * d
        self.two_pi_d = 2.0 * np.pi * d
        self.minus_d = -d
        self.minus_third_pi_d = -np.pi / 3.0 * d


@lru_cache(maxsize=32)
def _segments_of_bytes(key):
    seg = Segments(numpy.frombuffer(key, dtype=float).copy())
    for value in vars(seg).values():
        if isinstance(value, numpy.ndarray):
            value.setflags(write=False)  # shared by every profile of this distribution
    return seg


def segments_of(d):
    """The :class:`Segments` of the unit-scale lengths ``d``: kept (a small
    cache keyed on the values) for plain (n,) values, formed afresh
    otherwise (traced when ``d`` is an autograd value)."""
    if isinstance(d, Box):
        return Segments(d)
    d = numpy.asarray(d, dtype=float)
    return _segments_of_bytes(d.tobytes()) if d.ndim == 1 else Segments(d)


class Profile:
    """Nodes, curvatures, cell areas and volume of a polyline profile.

    Each quantity is computed when it is first read and then kept, so an
    energy that needs only some of them (a tether has no volume, a scene
    without linkers no heights but the pole's) traces only those: under
    autograd every operation not done is one not differentiated.  Build one
    with :func:`build_profile`, :func:`profile_for_area` or :meth:`scaled`.

    The geometry is formed at unit length scale (segment lengths ``d``) and
    scaled by the profile's length scale L (lengths ``L d``; L = 1 when the
    lengths are given directly): radii and heights go as L, curvatures as
    1/L, areas as L^2, the volume as L^3.  The weights of the sums over
    segments are constants of ``d`` (:class:`Segments`), and each scaled
    quantity costs one traced product more than its unit-scale form.

    Attributes (n segments, n + 1 nodes, pole first; a batch of profiles
    carries the same leading axes ``...`` on every one)
    -------------------------------------------------
    r : (..., n+1) node radii, nm; r[..., 0] = 0
    z : (..., n+1) node heights, nm; z[..., -1] = 0
    pole_height : (...,), z[..., 0], nm
    s : (..., n+1) arclength from the pole at the nodes, nm
    psi : (..., n) segment tangent angles, rad
    lengths : (..., n) segment lengths, nm
    scale : (..., 1) or None, the length scale L (None: 1, the lengths as given)
    psi_node : (..., n+1) tangent angle at the nodes, rad
    cell_length : (..., n+1) dual-cell arclength h_i, nm
    c1 : (..., n+1) meridional curvature d psi / ds, 1/nm
    c2 : (..., n+1) parallel curvature sin(psi) / r, 1/nm (c1 at a pole)
    H : (..., n+1) mean curvature, 1/nm, positive for a cap toward +z
    cell_area : (..., n+1) dual-cell areas, nm^2
    cell_bounds : (..., n+2) area coordinates of the dual-cell boundaries, nm^2
    a_node : (..., n+1) area coordinate (area from the pole) at the nodes, nm^2
    a_mid : (..., n) area coordinate at the segment midpoints, nm^2
    area : (...,), total area, nm^2
    volume : (...,), volume between the surface and z = 0, nm^3
    excess_area : (...,), area - pi r_edge^2, nm^2

    ``r``, ``z`` and ``a_node`` may be given instead (keywords of the same
    names, shapes as above): they are then taken as they are, not summed
    from the segments, and ``pole_height`` is ``z[..., 0]``.  Every quantity
    then reads them locally (a node's cell reads its own radius, the two
    segments' angles beside it and L), as the lifted energy of
    :mod:`energymin.solvers.reduced_hessian` needs; where the given values
    are the sums of the segments, every quantity is the one of the segments.
    """

    def __init__(self, psi, lengths, closed=False, psi_end=0.0, r=None, z=None, a_node=None):
        self.psi = psi
        self.closed = closed
        self.psi_end = psi_end
        self._scale_rule = None  # None: the lengths as given (L = 1)
        self._segments_d = lengths
        # Node quantities given instead of summed from the segments (the
        # lifted energy of :mod:`energymin.solvers.reduced_hessian`, where
        # they are unknowns of their own): everything downstream reads them.
        for name, value in (("r", r), ("z", z), ("a_node", a_node)):
            if value is not None:
                self.__dict__[name] = value
        self._r_given = r is not None
        self._z_given = z is not None
        self._a_given = a_node is not None

    @classmethod
    def scaled(cls, psi, dt, scale, r=None, z=None, a_node=None):
        """The profile of segment lengths ``scale * dt``.

        Parameters
        ----------
        psi : (..., n) float
            Segment angles, rad.
        dt : (n,) float
            Segment lengths at unit scale (a node distribution), not differentiated.
        scale : (..., 1) float, or callable
            The length scale L, nm per unit of ``dt``; or a function of the
            profile's :attr:`unit` view returning it (a scale condition on
            the unit-scale edge radius or area; not with ``r`` given).
        r, z, a_node : (..., n+1) float, optional
            Given node quantities, as in :class:`Profile`.
        """
        if callable(scale) and r is not None:
            raise ValueError("Profile.scaled: a scale condition (callable scale) reads the radii it would be given")
        p = cls(psi, dt, r=r, z=z, a_node=a_node)
        p._scale_rule = scale if callable(scale) else (lambda unit: scale)
        return p

    @property
    def n(self):
        """Number of segments."""
        return self.psi.shape[-1]

    # ---------------------------------------------------------- scaling
    @cached_property
    def scale(self):
        return None if self._scale_rule is None else self._scale_rule(self.unit)

    @cached_property
    def _seg(self):
        return segments_of(self._segments_d)

    def _power(self, k):
        """L^k, (..., 1): computed once per power."""
        cache = self.__dict__.setdefault("_powers", {0: 1.0, 1: self.scale})
        if k not in cache:
            cache[k] = 1.0 / self._power(-k) if k < 0 else self._power(k - 1) * self.scale
        return cache[k]

    def _scaled(self, unit, k):
        """A quantity of dimension length^k from its unit-scale value."""
        return unit if self.scale is None else unit * self._power(k)

    # ---------------------------------------------------- unit-scale parts
    @cached_property
    def _cos(self):
        return np.cos(self.psi)

    @cached_property
    def _sin(self):
        return np.sin(self.psi)

    @cached_property
    def _dr_unit(self):
        return self._seg.d * self._cos

    @cached_property
    def _r_unit(self):
        """(..., n+1) radii at unit scale."""
        if self._r_given:
            return self._scaled(self.r, -1)
        return np.concatenate([zero_column(self.psi), self._r_outer], axis=-1)

    @cached_property
    def _r_outer(self):
        """(..., n) unit-scale radius of each segment's outer node, r_{j+1}."""
        if self._r_given:
            return self._r_unit[..., 1:]
        return np.cumsum(self._dr_unit, axis=-1)

    @cached_property
    def _r_pair(self):
        """(..., n) unit-scale r_j + r_{j+1} of each segment (r_j = r_{j+1} - d_j cos psi_j)."""
        return 2.0 * self._r_outer - self._dr_unit

    @cached_property
    def _psi_ext(self):
        zero = zero_column(self.psi)
        return np.concatenate([zero, self.psi, zero + self.psi_end], axis=-1)  # pole, segments, edge

    @cached_property
    def _dpsi(self):
        return np.diff(self._psi_ext, axis=-1)

    @cached_property
    def _c1_unit(self):
        return self._dpsi * self._seg.inv_h

    @cached_property
    def _on_axis(self):
        on_axis = numpy.zeros(self.n + 1, dtype=bool)
        on_axis[0] = True
        if self.closed:
            on_axis[-1] = True
        return on_axis

    @cached_property
    def _r_divisor(self):
        """(..., n+1) unit-scale radii with 1 on the axis: the divisor of sin(psi)/r.
        On an open profile summed from the segments, the pole's 0 is padded as a
        1 (a pole cell's area gives it no weight, :attr:`Segments.ring`)."""
        if self._r_given or self.closed:
            return np.where(self._on_axis, 1.0, self._r_unit)
        return np.concatenate([numpy.ones(numpy.shape(self.psi)[:-1] + (1,)), self._r_outer], axis=-1)

    @cached_property
    def _c2_unit(self):
        # At a pole sin(psi)/r -> d psi/ds: both principal curvatures agree
        # (safe_divide with the divisor's 1 on the axis).
        return np.where(self._on_axis, self._c1_unit, np.sin(self.psi_node) / self._r_divisor)

    @cached_property
    def _cell_area_unit(self):
        # The two half frustums beside node i, with r_{i+-1} = r_i +- d cos psi:
        # pi r_i (d_{i-1} + d_i) + pi/4 (d_i^2 cos psi_i - d_{i-1}^2 cos psi_{i-1}).
        zero = zero_column(self.psi)
        corner = np.concatenate([zero, self._seg.cap * self._cos, zero], axis=-1)
        radii = self._r_unit if self.closed else self._r_divisor  # the pole's radius has no weight
        return self._seg.ring * radii + np.diff(corner, axis=-1)

    @cached_property
    def _H_unit(self):
        return -0.5 * (self._c1_unit + self._c2_unit)

    @property
    def unit(self):
        """The profile at unit length scale (L = 1, lengths ``dt``), as far as
        a scale-free integral needs it: ``unit.H`` is L H and ``unit.cell_area``
        A / L^2, so that a density such as H^2 dA (scale invariant) is summed
        without the scaling; the profile itself when its lengths are given.

        Not cached: a view kept in the profile would refer back to it, and
        that reference cycle would leave each evaluation's autograd graph to
        the cyclic garbage collector (586 objects per value_and_grad of the
        tether, and full collections over every live object of the process)
        instead of freeing it when the evaluation returns."""
        return self if self._scale_rule is None else _UnitScale(self)

    # -------------------------------------------------------- the geometry
    @cached_property
    def lengths(self):
        return self._scaled(self._segments_d, 1)

    @cached_property
    def dz(self):
        """(..., n) height change along each segment, nm."""
        return self._scaled(self._seg.d * self._sin, 1)

    @cached_property
    def r(self):
        return self._scaled(self._r_unit, 1)

    @cached_property
    def z(self):
        zc = _cumsum0(self._seg.d * self._sin)
        return self._scaled(zc - zc[..., -1:], 1)

    @cached_property
    def pole_height(self):
        if self._z_given:
            return self.z[..., 0]
        return _weighted_sum(self._scaled(self._sin, 1), self._seg.minus_d)

    @cached_property
    def s(self):
        return _cumsum0(self.lengths)

    @cached_property
    def cell_length(self):
        return self._scaled(self._seg.h, 1)

    @cached_property
    def c1(self):
        return self._scaled(self._c1_unit, -1)

    @cached_property
    def psi_node(self):
        return self._psi_ext[..., 1:] - self._seg.node_angle * self._dpsi

    @cached_property
    def c2(self):
        return self._scaled(self._c2_unit, -1)

    @cached_property
    def H(self):
        return self._scaled(self._H_unit, -1)

    @cached_property
    def cell_area(self):
        return self._scaled(self._cell_area_unit, 2)

    @cached_property
    def a_node(self):
        return self._scaled(_cumsum0(self._seg.pi_d * self._r_pair), 2)

    @cached_property
    def cell_bounds(self):
        if self._a_given:
            # a_mid_j = a_node_{j+1} less the half frustum inside it, pi d_j (r_j + 3 r_j+1) / 4
            # = pi d_j r_j+1 - pi d_j^2 cos psi_j / 4: local in the given a_node and r.
            outer_half = self._scaled(self._seg.pi_d * self._r_outer - self._seg.cap * self._cos, 2)
            zero = zero_column(outer_half)
            a = self.a_node
            return np.concatenate([a, a[..., -1:]], axis=-1) - np.concatenate([zero, outer_half, zero], axis=-1)
        return _cumsum0(self.cell_area)

    @cached_property
    def a_mid(self):
        return self.cell_bounds[..., 1:-1]

    @cached_property
    def area(self):
        if self._a_given:
            return self.a_node[..., -1]
        return _weighted_sum(self._scaled(self._cos, 2), self._seg.area)

    @cached_property
    def volume(self):
        # Volume between the surface and the plane z = 0, from the edge to
        # the pole: sum of pi (r_j^2 + r_j r_j+1 + r_j+1^2) dz_j / 3 over the
        # frustums (exact for the polyline), r_j^2 + r_j r_j+1 = r_j (r_j + r_j+1).
        outer = self._r_outer
        inner = outer - self._dr_unit
        squares = outer * outer + inner * self._r_pair
        return _weighted_sum(self._scaled(squares * self._sin, 3), self._seg.minus_third_pi_d)

    @cached_property
    def excess_area(self):
        # area - pi r_edge^2 as a sum of non-negative terms: per segment
        # pi (r_j + r_j+1) (l_j - dr_j) = 2 pi (r_j + r_j+1) l_j sin^2(psi_j / 2).
        # Exact for the polyline and free of the cancellation of the difference.
        half = np.sin(0.5 * self.psi)
        return _weighted_sum(self._scaled(self._r_pair * half * half, 2), self._seg.two_pi_d)


class _UnitScale:
    """:attr:`Profile.unit` of a scaled profile: its unit-scale H and cell areas,
    and the edge radius and area ((..., 1)) a scale condition reads."""

    def __init__(self, profile):
        self._profile = profile

    @property
    def edge_radius(self):
        return self._profile._r_outer[..., -1:]

    @property
    def area(self):
        p = self._profile
        return _weighted_sum(p._cos, p._seg.area, keepdims=True)

    @property
    def H(self):
        return self._profile._H_unit

    @property
    def cell_area(self):
        return self._profile._cell_area_unit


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

    Same as ``build_profile(psi, lengths_for_area(psi, dt, area))``: the
    lengths ``L dt`` with ``L = (sum(w cos psi) / area)^(-1/2)``, the area at
    unit scale linear in cos(psi) (:attr:`Segments.area`).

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
    return Profile.scaled(psi, dt, lambda unit: (unit.area * (1.0 / area)) ** -0.5)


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
    return profile_for_area(psi, dt, area).lengths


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
