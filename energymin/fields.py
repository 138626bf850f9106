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
"""

import autograd.numpy as np
import numpy
from autograd.tracer import getval

__all__ = ["CoatStep", "MaterialField", "UniformField"]

_LOG2 = float(numpy.log(2.0))


def _logcosh(u):
    """log(cosh(u)), overflow-free."""
    return np.logaddexp(u, -u) - _LOG2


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
        return 0.5 * (1.0 - np.tanh((a - self.area) / self.width))

    def at(self, a):
        """C at area coordinates ``a`` ((m,) nm^2) -> (m,) 1/nm."""
        return self.value * self._sigma(a)

    def _primitives(self, a):
        u = (a - self.area) / self.width
        lc = self.width * _logcosh(u)
        # F1 = int sigma da, F2 = int sigma^2 da, measured from the coat
        # edge so that the values stay O(width) and differences are exact.
        d = a - self.area
        f1 = 0.5 * (d - lc)
        f2 = 0.25 * (2.0 * d - 2.0 * lc - self.width * np.tanh(u))
        return f1, f2

    def integrals(self, bounds):
        """Integrals of C and C^2 over consecutive intervals of ``a``.

        Parameters
        ----------
        bounds : (m+1,) float
            Increasing area coordinates, nm^2.

        Returns
        -------
        int_c : (m,) float
            Integral of C over each interval, nm.
        int_c2 : (m,) float
            Integral of C^2 over each interval, dimensionless.
        """
        f1, f2 = self._primitives(bounds)
        return (self.value * (f1[1:] - f1[:-1]), self.value**2 * (f2[1:] - f2[:-1]))


class UniformField:
    """A field with the same value everywhere."""

    def __init__(self, value):
        self.value = float(value)

    def at(self, a):
        """Value at area coordinates ``a`` ((m,)) -> (m,)."""
        return self.value + 0.0 * a


class MaterialField:
    """A field tabulated on the area coordinate.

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

    def at(self, a):
        """Linear interpolation at ``a`` ((k,) nm^2), differentiable in ``a``."""
        grid = self.a
        k = numpy.clip(numpy.searchsorted(grid, getval(a)) - 1, 0, grid.size - 2)
        a0 = grid[k]
        a1 = grid[k + 1]
        w = np.clip((a - a0) / (a1 - a0), 0.0, 1.0)
        v0 = self.values[k]
        return v0 + w * (self.values[k + 1] - v0)
