"""energymin: axisymmetric membrane shapes by direct energy minimisation."""

__version__ = "0.1.0"
