"""The one style every energymin figure shares: symbols, units, sizes, colours.

Figures of a run, of a sweep and of the paper scripts label their axes from
the tables here, so a quantity has one symbol and one unit everywhere:

* :data:`QUANTITIES` - a profile or time-series column (``"H"``, ``"phi"``,
  ``"z_max"`` ...) to its mathtext symbol and unit;
* :data:`SCENE_KEYS` - a scene key (``"linkers.zeta"``, ``"membrane.tension"``
  ...) to its symbol and unit, for phase maps of sweeps;
* :func:`label` - ``"$H$ (1/nm)"`` from either table, the key itself for a
  name in neither;
* :func:`range_note` - the words that say a colour scale was fitted to the data.

Nothing here touches pyplot's global state (no ``rcParams``): the sizes and
colours are passed to each artist, so importing energymin never restyles a
user's notebook.
"""

from __future__ import annotations

import math

from matplotlib.figure import Figure
from matplotlib.backends.backend_agg import FigureCanvasAgg

__all__ = [
    "QUANTITIES",
    "SCENE_KEYS",
    "label",
    "symbol",
    "range_note",
    "new_figure",
    "DPI",
    "CMAP",
    "CORTEX",
    "SYMMETRY_AXIS",
    "MARK",
    "EVENT_COLORS",
    "TITLE_SIZE",
    "NOTE_SIZE",
    "PANEL_WIDTH",
    "PANEL_HEIGHT",
]

#: Profile and time-series columns: name -> (mathtext symbol, unit or None).
QUANTITIES = {
    "s": (r"$s$", "nm"),
    "r": (r"$r$", "nm"),
    "z": (r"$z$", "nm"),
    "psi": (r"$\psi$", "rad"),
    "H": (r"$H$", "1/nm"),
    "C": (r"$C$", "1/nm"),
    "phi": (r"$\phi$", None),
    "t": (r"$t$", "s"),
    "z_max": (r"$z_\mathrm{max}$", "nm"),
    "pole_height": (r"$z_\mathrm{pole}$", "nm"),
    "phi_pole": (r"$\phi_\mathrm{pole}$", None),
    "C_pole": (r"$C_\mathrm{pole}$", "1/nm"),
    "neck_radius": (r"$r_\mathrm{neck}$", "nm"),
    "first_overhang_t": (r"$t_\mathrm{overhang}$", "s"),
    "energy": (r"$E$", "pN nm"),
}

#: Words that say what a symbol of :data:`QUANTITIES` is, for colour bars.
MEANINGS = {
    "phi": "bound linker fraction",
    "C": "spontaneous curvature",
    "H": "mean curvature",
    "psi": "tangent angle",
    "z": "height",
}

#: Scene keys (docs/scenes.md) -> (mathtext symbol, unit or None), for the axes of
#: phase maps.  A key not listed is shown as written.
SCENE_KEYS = {
    "membrane.kappa": (r"$\kappa$", "pN nm"),
    "membrane.kappa_kBT": (r"$\kappa$", r"$k_BT$"),
    "membrane.tension": (r"$\lambda_0$", "pN/nm"),
    "membrane.area": (r"$A$", r"nm$^2$"),
    "membrane.edge": ("edge condition", None),
    "mesh.nodes": ("nodes", None),
    "mesh.distribution": ("node distribution", None),
    "force.value": (r"$F$", "pN"),
    "pole.height": (r"$z_\mathrm{pole}$", "nm"),
    "pressure.value": (r"$p$", r"pN/nm$^2$"),
    "pressure.area": (r"$a_p$", r"nm$^2$"),
    "curvature.value": (r"$C$", "1/nm"),
    "curvature.area": (r"$a_\mathrm{coat}$", r"nm$^2$"),
    "curvature.edge_width": (r"$w_\mathrm{coat}$", r"nm$^2$"),
    "linkers.stiffness": (r"$k_\mathrm{lin}$", "pN/nm"),
    "linkers.density": (r"$\rho$", r"1/nm$^2$"),
    "linkers.bond_length": (r"$\delta$", "nm"),
    "linkers.k_on": (r"$k_\mathrm{on}$", "1/s"),
    "linkers.zeta": (r"$\zeta$", None),
    "linkers.phi": (r"$\phi_0$", None),
    "lipids.preset": ("PS kinetics preset", None),
    "lipids.k_scr": (r"$k_\mathrm{scr}$", "conc/s"),
    "lipids.K_m": (r"$K_m$", "conc"),
    "lipids.k_P4": (r"$k_\mathrm{P4}$", "1/s"),
    "lipids.gamma": (r"$\gamma$", "1/(nm conc)"),
    "lipids.ps0": (r"$[\mathrm{PS}]_0$", "conc"),
    "lipids.alpha": (r"$\alpha$", "nm"),
    "lipids.beta": (r"$\beta$", "nm"),
    "noise.initial": (r"$\sigma_0$", None),
    "noise.amplitude": (r"$\sigma$", r"1/$\sqrt{\mathrm{s}}$"),
    "time.step": (r"$\Delta t$", "s"),
    "time.duration": (r"$T$", "s"),
    "solver.gtol": ("gtol", None),
}


def symbol(name: str) -> str:
    """The mathtext symbol of a quantity or scene key; the name itself if unknown."""
    entry = QUANTITIES.get(name) or SCENE_KEYS.get(name)
    return entry[0] if entry else name


def label(name: str, meaning: bool = False) -> str:
    """An axis or colour-bar label: symbol and unit, e.g. ``"$H$ (1/nm)"``.

    Parameters
    ----------
    name : str
        A column of :data:`QUANTITIES` or a scene key of :data:`SCENE_KEYS`;
        any other name is returned as written.
    meaning : bool
        Prefix the words of :data:`MEANINGS` (``"mean curvature $H$ (1/nm)"``).
    """
    entry = QUANTITIES.get(name) or SCENE_KEYS.get(name)
    if entry is None:
        return name
    sym, unit = entry
    text = f"{MEANINGS[name]} {sym}" if meaning and name in MEANINGS else sym
    return f"{text} ({unit})" if unit else text


def range_note(lo: float, hi: float) -> str:
    """``"colour range 0.80-0.91, fitted to the data"``: what a fitted scale shows."""
    return f"colour range {_short(lo)}-{_short(hi)}, fitted to the data"


def _short(v: float) -> str:
    if v == 0 or not math.isfinite(v):
        return f"{v:g}"
    digits = max(2, 1 - int(math.floor(math.log10(abs(v)))))
    return f"{v:.{digits}f}" if abs(v) >= 1e-3 else f"{v:.2g}"


def new_figure(width: float, height: float) -> Figure:
    """A figure (inches) on an Agg canvas, constrained layout; pyplot untouched."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


#: Resolution of the PNGs ``energymin plot`` writes.
DPI = 150
#: Colour map of every field drawn along a profile (perceptually uniform).
CMAP = "viridis"
#: The cortex plane z = 0 and the symmetry axis r = 0.
CORTEX = dict(color="0.6", lw=0.8, zorder=0)
SYMMETRY_AXIS = dict(color="0.8", lw=0.6, ls=":", zorder=0)
#: A reference value (1/(2 R0), the coat edge ...): thin, dashed, dark grey.
MARK = dict(color="0.35", lw=0.9, ls="--", zorder=1)
#: Events on a time course.
EVENT_COLORS = {"first overhang": "tab:orange", "pinch-off": "tab:purple", "stop": "tab:red"}
TITLE_SIZE = 10
NOTE_SIZE = 8
#: Size (inches) of one panel of a run's figures.
PANEL_WIDTH = 5.0
PANEL_HEIGHT = 4.2
