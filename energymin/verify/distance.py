"""The distance between two profiles: the symmetric (Hausdorff) distance between polylines.

:func:`max_normal_distance` is the largest gap between two profiles measured
normal to either of them, nm; exact, by brute force over vertex-segment pairs
in chunks, or with a k-d tree on subdivided segments for large inputs.
"""

import numpy
from scipy.spatial import cKDTree

__all__ = ["max_normal_distance"]

#: Pairs (points x segments) per chunk of the brute-force distance.
_CHUNK_PAIRS = 2_000_000
#: Above this many pairs the distance uses a k-d tree on subdivided segments.
_BRUTE_MAX_PAIRS = 40_000_000


def _points_to_segments_brute(px, py, ax, ay):
    """Distance of each point to the nearest segment of a polyline, chunked: (m,)."""
    x0, y0 = ax[:-1], ay[:-1]
    dx, dy = numpy.diff(ax), numpy.diff(ay)
    len2 = dx * dx + dy * dy
    len2 = numpy.where(len2 > 0, len2, 1.0)  # a zero-length segment: t = 0, its endpoint
    out = numpy.empty(px.size)
    rows = max(1, _CHUNK_PAIRS // max(1, dx.size))
    for i in range(0, px.size, rows):
        qx = px[i:i + rows, None] - x0
        qy = py[i:i + rows, None] - y0
        t = numpy.clip((qx * dx + qy * dy) / len2, 0.0, 1.0)
        ex, ey = qx - t * dx, qy - t * dy
        out[i:i + rows] = numpy.sqrt(numpy.min(ex * ex + ey * ey, axis=1))
    return out


def _points_to_segments_tree(px, py, ax, ay):
    """The same as :func:`_points_to_segments_brute`, with a k-d tree: (m,).

    Segments are split into collinear pieces no longer than ``L0`` (which
    leaves the polyline unchanged); a piece within distance d of a point has
    its midpoint within d + L0/2, and the nearest piece midpoint bounds d
    from above, so the pieces in that ball are exactly the candidates.
    """

    dx, dy = numpy.diff(ax), numpy.diff(ay)
    L = numpy.hypot(dx, dy)
    positive = L[L > 0]
    if positive.size == 0:
        return numpy.hypot(px - ax[0], py - ay[0])
    L0 = max(float(numpy.median(positive)), float(L.sum()) / (8.0 * L.size))
    pieces = numpy.maximum(1, numpy.ceil(L / L0).astype(int))
    seg = numpy.repeat(numpy.arange(L.size), pieces)
    first = numpy.concatenate([[0], numpy.cumsum(pieces)[:-1]])
    k = numpy.arange(seg.size) - numpy.repeat(first, pieces)
    f0 = k / pieces[seg]
    f1 = (k + 1) / pieces[seg]
    x0 = ax[seg] + f0 * dx[seg]
    y0 = ay[seg] + f0 * dy[seg]
    sx = (f1 - f0) * dx[seg]
    sy = (f1 - f0) * dy[seg]
    half = 0.5 * numpy.hypot(sx, sy)
    tree = cKDTree(numpy.column_stack([x0 + 0.5 * sx, y0 + 0.5 * sy]))
    pts = numpy.column_stack([px, py])
    d_mid, _ = tree.query(pts)
    radius = d_mid + half.max() * (1.0 + 1e-12) + 1e-300
    balls = tree.query_ball_point(pts, radius)
    counts = numpy.fromiter((len(b) for b in balls), int, count=len(balls))
    j = numpy.fromiter((i for b in balls for i in b), int, count=int(counts.sum()))
    owner = numpy.repeat(numpy.arange(px.size), counts)
    len2 = sx[j] ** 2 + sy[j] ** 2
    len2 = numpy.where(len2 > 0, len2, 1.0)
    qx, qy = px[owner] - x0[j], py[owner] - y0[j]
    t = numpy.clip((qx * sx[j] + qy * sy[j]) / len2, 0.0, 1.0)
    d2 = (qx - t * sx[j]) ** 2 + (qy - t * sy[j]) ** 2
    best = numpy.full(px.size, numpy.inf)
    numpy.minimum.at(best, owner, d2)
    return numpy.sqrt(best)


def _points_to_polyline(px, py, ax, ay, method="auto"):
    if method == "brute" or (method == "auto" and px.size * (ax.size - 1) <= _BRUTE_MAX_PAIRS):
        return _points_to_segments_brute(px, py, ax, ay)
    return _points_to_segments_tree(px, py, ax, ay)


def max_normal_distance(ra, za, rb, zb, method="auto"):
    """Symmetric distance between two polylines (the Hausdorff distance), nm.

    For each vertex of one profile, the distance to the nearest point on the
    other's segments; the largest over the vertices of both.  It is the
    largest gap normal to either profile (at a vertex, the nearest point on
    the other curve is reached along that curve's normal, or at its end).

    Parameters
    ----------
    ra, za : (m,) float
        Nodes of profile A, nm.
    rb, zb : (k,) float
        Nodes of profile B, nm.
    method : {"auto", "brute", "tree"}
        "brute": all vertex-segment pairs, vectorised in chunks of about
        2e6 pairs; "tree": a k-d tree on subdivided segments (exact as
        well), for large inputs; "auto" takes the tree above 4e7 pairs.

    Returns
    -------
    float
    """
    ra, za, rb, zb = (numpy.asarray(v, float).ravel() for v in (ra, za, rb, zb))
    if ra.size != za.size or rb.size != zb.size:
        raise ValueError("r and z of a profile must have the same length")
    if ra.size < 2 or rb.size < 2:
        raise ValueError("each profile needs at least two nodes")
    d_ab = _points_to_polyline(ra, za, rb, zb, method)
    d_ba = _points_to_polyline(rb, zb, ra, za, method)
    return float(max(d_ab.max(), d_ba.max()))
