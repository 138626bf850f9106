"""Anderson acceleration of a fixed-point iteration x = G(x).

Used for the linker steady state, phi = phi_eq(z(phi)): the plain (Picard)
iteration converges slowly, or oscillates, where detachment makes the map
steep.  Anderson mixing extrapolates from the last few iterates.
"""

import numpy

__all__ = ["Anderson"]


class Anderson:
    """Anderson (type II) mixing with a short memory.

    Parameters
    ----------
    memory : int
        Number of previous residual differences kept.
    mixing : float
        Damping beta of the residual in each update, in (0, 1].
    lower, upper : float
        Bounds the iterate is clipped to.
    """

    def __init__(self, memory=5, mixing=1.0, lower=0.0, upper=1.0):
        self.memory = memory
        self.mixing = mixing
        self.lower, self.upper = lower, upper
        self._x = []
        self._f = []

    def update(self, x, gx):
        """The next iterate from the current ``x`` and its image ``gx`` ((m,))."""
        x = numpy.asarray(x, float)
        f = numpy.asarray(gx, float) - x
        self._x.append(x)
        self._f.append(f)
        if len(self._x) > self.memory + 1:
            self._x.pop(0)
            self._f.pop(0)
        beta = self.mixing
        if len(self._x) == 1:
            new = x + beta * f
        else:
            dX = numpy.stack([self._x[i + 1] - self._x[i] for i in range(len(self._x) - 1)], axis=1)
            dF = numpy.stack([self._f[i + 1] - self._f[i] for i in range(len(self._f) - 1)], axis=1)
            gamma, *_ = numpy.linalg.lstsq(dF, f, rcond=1e-10)
            new = x + beta * f - (dX + beta * dF) @ gamma
        return numpy.clip(new, self.lower, self.upper)

    def reset(self):
        """Forget the history (after the grid of x has changed)."""
        self._x.clear()
        self._f.clear()
