"""Units and physical constants used throughout energymin.

Lengths are in nm, forces in pN, energies in pN nm, times in s, pressures in
pN/nm^2 and tensions in pN/nm.
"""

#: Thermal energy at room temperature, pN nm.
KBT = 4.14
