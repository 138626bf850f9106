"""Fields carried by the membrane's material (area) coordinate.

The spontaneous curvature C and the bound-linker fraction phi belong to
the lipids and proteins, not to a point in space, so they are functions of
the area coordinate ``a`` (membrane area measured from the pole).  Under
any change of shape a coat of area ``a_coat`` keeps its area.

Two kinds of field are provided:

* :class:`CoatStep` -- a uniform value on the coat with a smooth tanh step
  of width ``w`` (in area) at its edge.  Its integrals over any interval of
  ``a`` are available in closed form, which the bending energy uses so that
  the coat edge costs no accuracy however it falls between nodes.
* :class:`MaterialField` -- values tabulated on an area grid, linearly
  interpolated (differentiably in ``a``), constant beyond the ends.

Every field is evaluated elementwise, so area coordinates with leading
batch axes ((..., m), a batch of profiles) give values of the same shape.
"""

import autograd.numpy as np
import numpy
from autograd.tracer import getval

__all__ = ["CoatStep", "ScaledCoat", "MaterialField", "UniformField"]

class CoatStep:
    """Spontaneous curvature ``C(a) = value * (1 - tanh((a - area)/width)) / 2``.

    Parameters
    ----------
    value : float
        Spontaneous curvature on the coat, 1/nm.
    area : float
        Coat area, nm^2 (the step is centred there).
    width : float
        Width of the step in area, nm^2.
    """

    def __init__(self, value, area, width):
        self.value = float(value)
        self.area = float(area)
        self.width = float(width)

    def _sigma(self, a):
        # sigma = (1 - tanh u)/2 = 1/(1 + e^(2u)), in a form that keeps its
        # relative precision far outside the coat (where 1 - tanh u is 0).
        return np.exp(-np.logaddexp(0.0, 2.0 * (a - self.area) / self.width))

    def at(self, a):
        """C at area coordinates ``a`` ((..., m) nm^2) -> (..., m) 1/nm."""
        return self.value * self._sigma(a)

    def _primitives(self, a):
        # With sigma = 1 / (1 + e^(2u)), u = (a - area)/width:
        #   F1 = int sigma da   = -(w/2) log(1 + e^(-2u)),
        #   F2 = int sigma^2 da = F1 + (w/2) sigma,
        # both -> 0 beyond the coat, so cells outside it integrate to zero
        # without cancellation, and both are exact differences inside it.
        w = self.width
        f1 = -0.5 * w * self._spread(a)
        f2 = f1 + 0.5 * w * self._sigma(a)
        return f1, f2

    def _spread(self, a):
        # log(1 + e^(-2u)) = -F1 / (w/2)
        return np.logaddexp(0.0, (a - self.area) * (-2.0 / self.width))

    def integral(self, bounds, a_node=None):
        """Integral of C over consecutive intervals of ``a``, (..., m) nm.

        Parameters as :meth:`integrals`: ``bounds`` (..., m+1) nm^2, ``a_node`` unused.
        """
        # value * (F1(b) - F1(a)), F1 of _primitives, its constant factor folded
        return (-0.5 * self.width * self.value) * np.diff(self._spread(bounds), axis=-1)

    def integrals(self, bounds, a_node=None):
        """Integrals of C and C^2 over consecutive intervals of ``a``.

        Parameters
        ----------
        bounds : (..., m+1) float
            Increasing area coordinates, nm^2 (leading axes: a batch).
        a_node : (..., m) float, optional
            A point inside each interval (unused here; see ScaledCoat).

        Returns
        -------
        int_c : (..., m) float
            Integral of C over each interval, nm.
        int_c2 : (..., m) float
            Integral of C^2 over each interval, dimensionless.
        """
        f1, f2 = self._primitives(bounds)
        return self.value * np.diff(f1, axis=-1), self.value**2 * np.diff(f2, axis=-1)


class ScaledCoat:
    """A coat whose curvature varies on the material: C(a) = g(a) sigma(a).

    ``sigma`` is the unit coat step (a :class:`CoatStep` of value 1) and ``g``
    a smooth field (e.g. gamma [PS] from the lipid kinetics).  Over a cell,
    g is taken at the node and the step is integrated exactly, so the coat
    edge keeps the accuracy of :class:`CoatStep`.

    Parameters
    ----------
    step : CoatStep
        The coat, of value 1.
    g : field with ``at(a)``
        Curvature on the coat, 1/nm.
    """

    def __init__(self, step, g):
        self.step = step
        self.g = g

    def at(self, a):
        """C at area coordinates ``a`` ((..., m)) -> (..., m) 1/nm."""
        return self.g.at(a) * self.step.at(a) / self.step.value

    def integral(self, bounds, a_node):
        """Integral of C over the cells (see :meth:`CoatStep.integral`)."""
        return self.step.integral(bounds) * (self.g.at(a_node) / self.step.value)

    def integrals(self, bounds, a_node):
        """Integrals of C and C^2 over the cells (see :meth:`CoatStep.integrals`)."""
        int_s, int_s2 = self.step.integrals(bounds)
        g = self.g.at(a_node) / self.step.value
        return g * int_s, g**2 * int_s2


class UniformField:
    """A field with the same value everywhere."""

    def __init__(self, value):
        self.value = float(value)

    def at(self, a):
        """Value at area coordinates ``a`` ((..., m)) -> (..., m), a constant."""
        return numpy.full(numpy.shape(a), self.value)


class MaterialField:
    """A field tabulated on the area coordinate.

    Interpolated by monotone piecewise-cubic Hermite polynomials (the PCHIP
    slopes of Fritsch and Carlson): continuously differentiable in ``a``,
    which L-BFGS needs (a piecewise-linear field puts a kink in the energy
    wherever a node crosses a table point), and free of overshoot, so a
    bound fraction stays in [0, 1].  Constant beyond the ends.

    Parameters
    ----------
    a : (m,) float
        Increasing area coordinates, nm^2.
    values : (m,) float
        Field values there.
    """

    def __init__(self, a, values):
        self.a = numpy.asarray(a, float)
        self.values = numpy.asarray(values, float)
        if self.a.shape != self.values.shape or self.a.ndim != 1 or self.a.size < 2:
            raise ValueError("MaterialField needs two 1-d arrays of equal length >= 2")
        if numpy.any(numpy.diff(self.a) <= 0):
            raise ValueError("MaterialField area coordinates must increase")
        self.slopes = _pchip_slopes(self.a, self.values)
        # The Hermite cubic of each interval in powers of t = (a - a_k) / h_k,
        # v0 + t (c1 + t (c2 + t c3)), row k + 1 of the tables; rows 0 and m
        # are the constants below and above the table (a zero 1/h: t = 0).
        h = numpy.diff(self.a)
        v0, v1 = self.values[:-1], self.values[1:]
        m0, m1 = self.slopes[:-1] * h, self.slopes[1:] * h
        ends = lambda inside, below, above: numpy.concatenate([[below], inside, [above]])
        self._start = ends(self.a[:-1], self.a[0], self.a[-1])
        self._inv_h = ends(1.0 / h, 0.0, 0.0)
        self._coefficients = (ends(v0, self.values[0], self.values[-1]), ends(m0, 0.0, 0.0),
                              ends(3.0 * (v1 - v0) - 2.0 * m0 - m1, 0.0, 0.0), ends(2.0 * (v0 - v1) + m0 + m1, 0.0, 0.0))

    def at(self, a):
        """Values at ``a`` ((..., k) nm^2) -> (..., k), differentiable in ``a``."""
        grid = self.a
        av = getval(a)
        # No clip on t: a node sits exactly on a table point whenever the
        # table was made from the current nodes, and a clipped t there would
        # lose its derivative to rounding.  Beyond the ends: constant.
        inside = numpy.clip(numpy.searchsorted(grid, av), 1, grid.size - 1)
        row = numpy.where(av < grid[0], 0, numpy.where(av > grid[-1], grid.size, inside))
        t = (a - self._start[row]) * self._inv_h[row]
        c0, c1, c2, c3 = (c[row] for c in self._coefficients)
        return c0 + t * (c1 + t * (c2 + t * c3))


def _pchip_slopes(x, y):
    """Fritsch-Carlson monotone slopes at the nodes, (m,)."""
    h = numpy.diff(x)
    delta = numpy.diff(y) / h
    m = numpy.zeros_like(y)
    if y.size > 2:
        w1 = 2 * h[1:] + h[:-1]
        w2 = h[1:] + 2 * h[:-1]
        d0, d1 = delta[:-1], delta[1:]
        # Where the two differences have one sign, the weighted harmonic mean
        # (w1 + w2) / (w1 / d0 + w2 / d1), multiplied out: w / d overflows
        # where a difference underflows (a stiff linker's phi ~ 1e-300 next
        # to 0).  The denominator vanishes only where both terms underflow,
        # where the mean (below 3 min |d|) is 0 to rounding.
        den = w1 * d1 + w2 * d0
        ok = (d0 * d1 > 0) & (den != 0)
        m[1:-1] = numpy.where(ok, (w1 + w2) * d0 * d1 / numpy.where(ok, den, 1.0), 0.0)
    # One-sided ends, limited so as not to overshoot.
    for end, d, d_next in ((0, delta[0], delta[1] if delta.size > 1 else delta[0]),
                           (-1, delta[-1], delta[-2] if delta.size > 1 else delta[-1])):
        m[end] = 0.0 if d == 0 else d if d * d_next > 0 else 0.0
    return m
