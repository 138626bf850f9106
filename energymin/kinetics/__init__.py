"""Kinetics: what advances the membrane's fields between mechanical equilibria.

* :mod:`energymin.kinetics.linkers` - Bell's-law binding of the membrane-cortex
  linkers, advanced exactly at fixed height.
* :mod:`energymin.kinetics.lipids` - PS exposure (scramblase/flippase) with
  curvature feedback, advanced exactly at fixed curvature; the presets.
* :mod:`energymin.kinetics.noise` - seeded initial and spatio-temporal noise on phi.

Time enters only here: the shape is at mechanical equilibrium at each step
(quasi-static); :mod:`energymin.app.simulate` alternates the two.
"""

from energymin.kinetics import linkers, lipids, noise

__all__ = ["linkers", "lipids", "noise"]
