"""Pressure across the membrane: E_p = -p V.

``p`` (pN/nm^2) is positive when it pushes outward (+z); V is the volume
between the membrane and the cortex plane z = 0.
"""

from . import Term

__all__ = ["energy", "term"]


def energy(profile, pressure):
    """Pressure energy, pN nm."""
    return -pressure * profile.volume


def term(pressure):
    """Bind the parameters: a function of the profile alone."""
    return Term(lambda profile: energy(profile, pressure))
