"""The model: profile geometry, fields on the material coordinate, energy terms, closed forms, units."""
