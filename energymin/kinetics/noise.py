"""Seeded noise on the bound-linker fraction phi.

Two kinds, as in the seed's Fig. S4: an initial Gaussian fluctuation of phi
(standard deviation ``initial``), and spatio-temporal noise added at every
step, a Wiener increment of standard deviation ``amplitude sqrt(dt)`` per
node (``amplitude`` in 1/sqrt(s)), so that the variance it adds over a run
does not depend on the step. Values are clipped to [0, 1].

Reproducibility: the caller owns the generator,
``rng = numpy.random.default_rng(seed)``, draws from it in a fixed order and
checkpoints ``rng.bit_generator.state``. An amplitude of 0 draws nothing, so
switching a noise off does not shift the stream of the other.
"""

from __future__ import annotations

import math

import numpy

__all__ = ["initial", "perturb"]


def _check(amplitude, name):
    if not (math.isfinite(amplitude) and amplitude >= 0):
        raise ValueError(f"{name} must be a finite number >= 0, got {amplitude!r}")


def initial(phi, amplitude, rng):
    """phi + amplitude N(0, 1) per entry, clipped to [0, 1].

    Parameters
    ----------
    phi : (n,) array_like
        Bound fraction.
    amplitude : float
        Standard deviation, >= 0. 0 returns phi unchanged and draws nothing.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray
        A new array (phi is not modified).
    """
    _check(amplitude, "amplitude")
    phi = numpy.array(phi, dtype=float)
    if amplitude == 0:
        return phi
    return numpy.clip(phi + amplitude * rng.standard_normal(phi.shape), 0.0, 1.0)


def perturb(phi, amplitude, dt, rng):
    """phi + amplitude sqrt(dt) N(0, 1) per entry, clipped to [0, 1].

    Parameters
    ----------
    phi : (n,) array_like
        Bound fraction.
    amplitude : float
        Noise strength, 1/sqrt(s), >= 0. 0 returns phi unchanged and draws
        nothing.
    dt : float
        Time step, s, >= 0.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray
        A new array.
    """
    _check(amplitude, "amplitude")
    if not (math.isfinite(dt) and dt >= 0):
        raise ValueError(f"dt must be a finite number >= 0, got {dt!r}")
    phi = numpy.array(phi, dtype=float)
    if amplitude == 0:
        return phi
    return numpy.clip(phi + amplitude * math.sqrt(dt) * rng.standard_normal(phi.shape), 0.0, 1.0)
