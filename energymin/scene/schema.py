"""The scene schema: every table and key of a scene file, its unit, range and checks.

:data:`TABLES` maps each TOML table to its :class:`~energymin.scene.spec.TableSpec`:
the dataclass it builds (:mod:`energymin.scene.tables`), its keys in checking
order (kind, :class:`~energymin.scene.spec.Bound`, unit, one-line doc) and its
cross-key rules. :data:`SCENE_RULES` are the checks across tables.

Defaults are not written here: a key's default is its dataclass field's
(:meth:`TableSpec.default <energymin.scene.spec.TableSpec.default>`), except
the few derived from other keys (``derive=``: ``curvature.edge_width =
area / 20``, ``time.save_every``, the ``[lipids]`` rates from the preset).
docs/scenes.md lists them; tests/test_scene.py checks that page against this
schema.

Adding a table means adding a frozen dataclass to
:mod:`energymin.scene.tables`, a :class:`TableSpec` here and a field of the
same name on :class:`~energymin.scene.tables.Scene`; a table whose stored
fields are derived from the keys as given (``[time]``: ``step`` or ``steps``)
normalises them in :attr:`TableSpec.finish`.
"""

import math

from energymin.kinetics.lipids import PRESETS as _PS_PRESETS
from energymin.physics.closed_forms import tether_radius
from energymin.physics.units import KBT
from energymin.scene.errors import toml_repr
from energymin.scene.spec import Bound, KeySpec, Rule, TableSpec, abs_le, ge, gt, interval, one_of
from energymin.scene.tables import (
    Curvature, Force, Linkers, Lipids, Membrane, Mesh, Noise, Pole, Pressure, Solver, Time,
)

__all__ = ["TABLES", "SCENE_RULES", "MAX_STEPS", "MAX_COAT_AREA", "MAX_FEEDBACK"]

# Bounds (docs/scenes.md, "Ranges", says what each is measured against).
#: Most time steps a kinetics scene may take (``time.steps``, or duration / step).
MAX_STEPS = 100_000
#: Largest coat area, nm^2: twice the seed's 5e4 (1e5 stops with a reason in 93 s;
#: 2e5 and 5e5 ran past 120 s, 1e6 past 150 s; docs/scenes.md, "Ranges").
MAX_COAT_AREA = 1.0e5
#: Largest |alpha|, |beta| of the PS curvature feedback, nm.
MAX_FEEDBACK = 100.0


TABLES: dict = {
    "membrane": TableSpec(
        "membrane",
        Membrane,
        (
            KeySpec("kappa", "float", interval(0.1, 1e6), "pN nm", "bending modulus (W = kappa (H - C)^2)"),
            KeySpec(
                "kappa_kBT", "float", interval(0.025, 2.4e5), "kBT",
                "bending modulus in units of kBT = 4.14 pN nm (converted to kappa)",
                field="kappa", scale=KBT, alias=True,
            ),
            KeySpec("tension", "float", interval(1e-8, 100), "pN/nm", "reservoir tension lambda0 at the edge"),
            KeySpec("area", "float", interval(1e3, 1e12), "nm^2", "total patch area (flat radius sqrt(area/pi))"),
            KeySpec(
                "edge", "str", one_of("paper", "frame"), "",
                "edge condition: lambda(S) = lambda0 (paper) or a frame tension lambda0 (frame)",
            ),
        ),
        required=True,
        exactly_one=(("kappa", "kappa_kBT"),),
        doc="the membrane patch",
    ),
    "mesh": TableSpec(
        "mesh",
        Mesh,
        (
            KeySpec("nodes", "int", interval(20, 5000), "", "profile nodes from pole to edge"),
            KeySpec(
                "distribution", "str", one_of("adaptive", "uniform"), "",
                "node placement",
            ),
        ),
        fill_defaults=True,
        doc="profile discretisation",
    ),
    "force": TableSpec(
        "force",
        Force,
        (KeySpec("value", "float", abs_le(100), "pN", "point force at the pole, outward positive"),),
        doc="point force at the pole",
    ),
    "pole": TableSpec(
        "pole",
        Pole,
        (
            KeySpec(
                "height", "float", Bound(lambda v: v != 0 and abs(v) <= 1e7, "!= 0 and with |value| <= 10**7"),
                "nm", "prescribed pole height",
            ),
        ),
        doc="pole-height control (reports the holding force)",
    ),
    "pressure": TableSpec(
        "pressure",
        Pressure,
        (
            KeySpec("value", "float", abs_le(0.01), "pN/nm^2", "pressure, outward positive"),
            KeySpec(
                "area", "optfloat", gt(0), "nm^2",
                "pressure on the inner membrane area a < area only (material coordinate); "
                "absent = the whole patch",
            ),
            KeySpec(
                "edge_width", "optfloat", gt(0),
                "nm^2", "width of the smooth step at the pressure region's edge (default area/20; only with area)",
                derive=lambda v: None if v["area"] is None else v["area"] / 20.0,
            ),
        ),
        rules=(
            Rule(
                "pressure.edge_width",
                lambda v: v["edge_width"] is None or v["area"] is not None,
                "only together with pressure.area (the step at the edge of the pressure region)",
                problem=lambda v: "given without pressure.area",
                value=lambda v: v["edge_width"],
            ),
            Rule(
                "pressure.edge_width",
                lambda v: v["edge_width"] is None or v["area"] is None or v["edge_width"] < v["area"],
                "a number > 0 and < pressure.area (nm^2)",
                problem=lambda v: f"wider than the pressure region (pressure.area = {toml_repr(v['area'])} nm^2)",
                value=lambda v: v["edge_width"],
            ),
        ),
        doc="pressure (whole patch, or the inner area a < pressure.area)",
    ),
    "curvature": TableSpec(
        "curvature",
        Curvature,
        (
            KeySpec(
                "value", "optfloat", abs_le(1.0), "1/nm",
                "spontaneous curvature C on the coat (required without [lipids], not allowed with it)",
            ),
            KeySpec("area", "float", interval(0, MAX_COAT_AREA, left="("), "nm^2", "coat area (material coordinate)"),
            KeySpec(
                "edge_width", "float", gt(0), "nm^2",
                "width of the smooth coat edge in the area coordinate (default area/20)",
                derive=lambda v: v["area"] / 20.0,
            ),
        ),
        rules=(
            Rule(
                "curvature.edge_width",
                lambda v: v["edge_width"] < v["area"],
                "a number > 0 and < curvature.area (nm^2)",
                problem=lambda v: f"wider than the coat (curvature.area = {toml_repr(v['area'])} nm^2)",
                value=lambda v: v["edge_width"],
            ),
        ),
        doc="spontaneous-curvature coat",
    ),
    "linkers": TableSpec(
        "linkers",
        Linkers,
        (
            KeySpec("stiffness", "float", interval(0, 100, left="("), "pN/nm", "spring constant k_lin per linker"),
            KeySpec("density", "float", interval(0, 1, left="("), "1/nm^2", "linker density rho"),
            KeySpec("bond_length", "float", interval(0, 1000), "nm", "Bell bond length delta"),
            KeySpec("k_on", "float", interval(1e-6, 1e6), "1/s", "binding rate"),
            KeySpec("zeta", "float", interval(1e-9, 1e6), "", "k_off0 / k_on"),
            KeySpec(
                "phi", "optfloat", interval(0, 1), "",
                "uniform bound fraction: held fixed in a static scene, the initial value "
                "with [time]; absent = steady state phi_eq(z)",
            ),
            KeySpec(
                "bell", "str", one_of("signed", "absolute"), "",
                "Bell's law k_off = k_off0 exp(k_lin z delta / kBT) with z signed (the seed's) or |z|",
            ),
        ),
        doc="membrane-cortex linkers",
    ),
    "solver": TableSpec(
        "solver",
        Solver,
        (
            KeySpec("gtol", "float", interval(0, 1e-2, left="("), "", "scaled-gradient tolerance"),
            KeySpec("maxiter", "int", interval(1, 10**7), "",
                    "iteration budget of one solve (all stages and outer loops)"),
            KeySpec("history", "int", interval(3, 200), "", "L-BFGS memory"),
            KeySpec(
                "method", "str", one_of("lbfgs", "trust-krylov", "newton", "lbfgs-newton"), "",
                "minimiser: L-BFGS-B (Newton finishes where its line searches stall near the minimum), trust-region"
                " Newton-Krylov, Newton with the structured exact Hessian, or L-BFGS then a Newton polish",
            ),
            KeySpec(
                "precondition", "str", one_of("gauss-newton", "hessian", "diagonal"), "",
                "change of variables of the minimiser",
            ),
            KeySpec(
                "stage_gtol", "float", interval(0, 1e-2, left="("), "",
                "scaled-gradient tolerance of the coarse-to-fine stages before the last "
                "(default: gtol; never tighter than gtol)",
            ),
        ),
        fill_defaults=True,
        doc="L-BFGS settings",
    ),
    "time": TableSpec(
        "time",
        Time,
        (
            KeySpec("duration", "float", interval(0, 1e7, left="("), "s", "length of the run"),
            KeySpec("step", "float", gt(0), "s", "time step (or give steps)"),
            KeySpec(
                "steps", "int", interval(1, MAX_STEPS), "", "number of steps (or give step)",
                alias=True,
            ),
            KeySpec(
                "save_every", "int", interval(1, 10**9), "",
                "save the shape every this many steps (default max(1, steps // 50))",
                derive=lambda v: max(1, _time_steps(v) // 50),
            ),
            KeySpec("checkpoint_every", "int", interval(1, 10**9), "", "write a checkpoint every this many steps"),
            KeySpec(
                "max_halvings", "int", interval(0, 12), "",
                "halvings of a step whose minimisation fails before giving up",
            ),
            KeySpec("regrid_every", "int", interval(1, 10**9), "", "redistribute the nodes every this many steps"),
            KeySpec(
                "pinch_radius", "float", interval(0, 1000, left="("), "nm",
                "a neck narrower than this ends the run (pinch-off)",
            ),
            KeySpec(
                "relative_gtol", "float", interval(0, 1, left="("), "",
                "each step's solve reduces the scaled gradient at its warm start by this factor "
                "(or to solver.gtol if smaller; never below 1e-9)",
            ),
            KeySpec(
                "coupling", "str", one_of("split", "heun"), "",
                "kinetics-equilibrium coupling: first-order splitting (one solve per step) or "
                "the second-order Heun predictor-corrector (two solves per step)",
            ),
            KeySpec(
                "runaway_steps", "int", Bound(lambda v: v == 0 or 2 <= v <= 1000, "0 (off) or in [2, 1000]"), "",
                "steps of unslowing rise (force above the tether barrier, pole linkers let go) that end "
                "the run as a runaway; 0 = off",
            ),
        ),
        exactly_one=(("step", "steps"),),
        rules=(
            Rule(
                "time.step",
                lambda v: v.get("step") is None or v["step"] <= v["duration"],
                "a number > 0 and <= time.duration (s)",
                problem=lambda v: f"longer than the run (time.duration = {toml_repr(v['duration'])} s)",
                value=lambda v: v["step"],
            ),
            Rule(
                "time.step",
                lambda v: v.get("step") is None or _time_steps(v) <= MAX_STEPS,
                f"a number >= time.duration / {MAX_STEPS} (s): at most {MAX_STEPS} steps",
                problem=lambda v: (f"time.duration / time.step = {v['duration'] / v['step']:.3g} steps "
                                   f"(time.duration = {toml_repr(v['duration'])} s)"),
                value=lambda v: v["step"],
            ),
        ),
        finish=lambda v: _finish_time(v),
        doc="time stepping (a kinetics scene)",
    ),
    "lipids": TableSpec(
        "lipids",
        Lipids,
        (
            KeySpec(
                "preset", "str", one_of("wt", "fast", "slow", "custom"), "",
                "rate preset; the rate keys default to its values",
            ),
            KeySpec(
                "k_scr", "float", interval(1e-9, 1e3), "conc/s",
                "scramblase rate", derive=lambda v: _preset_rate(v, "k_scr"),
            ),
            KeySpec(
                "K_m", "float", interval(1e-9, 1e9), "conc",
                "scramblase saturation constant", derive=lambda v: _preset_rate(v, "K_m"),
            ),
            KeySpec(
                "k_P4", "float", interval(1e-9, 1e3), "1/s", "flippase rate",
                derive=lambda v: _preset_rate(v, "k_P4"),
            ),
            KeySpec(
                "gamma", "float", interval(1e-9, 1), "1/(nm conc)",
                "spontaneous curvature per concentration, C = gamma [PS]",
                derive=lambda v: _preset_rate(v, "gamma"),
            ),
            KeySpec(
                "ps0", "float", interval(1e-9, 1e9), "conc",
                "initial [PS] on the coat", derive=lambda v: _preset_rate(v, "ps0"),
            ),
            KeySpec("alpha", "float", abs_le(MAX_FEEDBACK), "nm", "curvature feedback of the scramblase, e^(alpha H)"),
            KeySpec("beta", "float", abs_le(MAX_FEEDBACK), "nm", "curvature feedback of the flippase, e^(beta H)"),
        ),
        rules=tuple(
            Rule(
                f"lipids.{_k}",
                (lambda v, _k=_k: v[_k] is not None),
                f"a number > 0 ({_u}), required with lipids.preset = \"custom\"",
                problem=lambda v: 'missing (required with preset = "custom")',
            )
            for _k, _u in (
                ("k_scr", "conc/s"), ("K_m", "conc"), ("k_P4", "1/s"),
                ("gamma", "1/(nm conc)"), ("ps0", "conc"),
            )
        ),
        doc="PS kinetics on the coat (C = gamma [PS])",
    ),
    "noise": TableSpec(
        "noise",
        Noise,
        (
            KeySpec("initial", "float", interval(0, 1), "", "std of a Gaussian fluctuation of the initial phi"),
            KeySpec(
                "amplitude", "float", interval(0, 10), "1/sqrt(s)",
                "spatio-temporal noise on phi: std amplitude sqrt(dt) per node and step",
            ),
            KeySpec("seed", "int", ge(0), "", "seed of numpy.random.default_rng"),
        ),
        doc="seeded noise on the linker fraction phi",
    ),
}
"""Table name -> :class:`TableSpec`, in checking and writing order."""


def _tube_area(s) -> float:
    """Area of a tube of the tether radius as long as the prescribed pole height, nm^2."""
    m = s["membrane"]
    return 2.0 * math.pi * tether_radius(m["kappa"], m["tension"]) * abs(s["pole"]["height"])


SCENE_RULES: tuple = (
    Rule(
        "pole.height",
        lambda s: s["pole"] is None or _tube_area(s) < s["membrane"]["area"],
        "a height whose tube of the tether radius sqrt(kappa/(4 tension)) fits in the patch: "
        "2 pi R |height| < membrane.area",
        problem=lambda s: (
            f"a tube of radius {tether_radius(s['membrane']['kappa'], s['membrane']['tension']):.4g} nm "
            f"that long needs {_tube_area(s):.4g} nm^2, more than membrane.area = "
            f"{toml_repr(s['membrane']['area'])} nm^2"
        ),
        value=lambda s: s["pole"]["height"],
    ),
    Rule(
        "lipids.gamma",
        lambda s: s["lipids"] is None or _ps_curvature_max(s["lipids"]) <= 1.0,
        "gamma max([PS](0), [PS]*) <= 1 1/nm, like curvature.value ([PS]* = k_scr/k_P4 - K_m, the plateau)",
        problem=lambda s: f"the PS kinetics reach C = {_ps_curvature_max(s['lipids']):.4g} 1/nm",
        value=lambda s: s["lipids"]["gamma"],
    ),
    Rule(
        "pole",
        lambda s: not (s["force"] is not None and s["pole"] is not None),
        "at most one of [force] and [pole] (pole-height control reports the force itself)",
        problem=lambda s: "[force] and [pole] both given",
    ),
    Rule(
        "curvature.area",
        lambda s: s["curvature"] is None or s["curvature"]["area"] < s["membrane"]["area"],
        "a number > 0 and < membrane.area (nm^2)",
        problem=lambda s: (
            "coat larger than the patch "
            f"(membrane.area = {toml_repr(s['membrane']['area'])} nm^2)"
        ),
        value=lambda s: s["curvature"]["area"],
    ),
    Rule(
        "time",
        lambda s: s["lipids"] is None or s["time"] is not None,
        "a [time] table (duration and step) when [lipids] is given",
        problem=lambda s: "missing table (required by [lipids])",
    ),
    Rule(
        "curvature",
        lambda s: s["lipids"] is None or s["curvature"] is not None,
        "a [curvature] table with the coat area when [lipids] is given (C = lipids.gamma [PS] on the coat)",
        problem=lambda s: "missing table (required by [lipids])",
    ),
    Rule(
        "curvature.value",
        lambda s: s["lipids"] is None or s["curvature"] is None or s["curvature"]["value"] is None,
        "no curvature.value with [lipids]: C = lipids.gamma [PS] on the coat "
        "(set lipids.gamma and lipids.ps0 instead)",
        problem=lambda s: "given together with [lipids]",
        value=lambda s: s["curvature"]["value"],
    ),
    Rule(
        "curvature.value",
        lambda s: s["curvature"] is None or s["lipids"] is not None or s["curvature"]["value"] is not None,
        "a number with |value| <= 1 (1/nm)",
        problem=lambda s: "missing (required without [lipids])",
    ),
    Rule(
        "linkers",
        lambda s: s["noise"] is None or s["linkers"] is not None,
        "a [linkers] table when [noise] is given (the noise acts on the bound fraction phi)",
        problem=lambda s: "missing table (required by [noise])",
    ),
    Rule(
        "time",
        lambda s: s["noise"] is None or s["time"] is not None,
        "a [time] table (duration and step) when [noise] is given",
        problem=lambda s: "missing table (required by [noise])",
    ),
)
"""Checks across tables, run after every table passed."""


def _time_steps(v) -> int:
    """Number of steps from [time] values holding ``steps`` or ``step``.

    More than :data:`MAX_STEPS` (a denormal step gives infinitely many) is
    returned as ``MAX_STEPS + 1``, for the rule on ``time.step`` to refuse.
    """
    if v.get("steps") is not None:
        return int(v["steps"])
    ratio = v["duration"] / v["step"]
    if not ratio <= MAX_STEPS:  # also inf and nan
        return MAX_STEPS + 1
    return max(1, int(round(ratio)))


def _finish_time(v) -> dict:
    """[time] values with both ``steps`` and ``step`` stored: steps * step == duration."""
    out = dict(v)
    steps = _time_steps(v)
    out["steps"] = steps
    out["step"] = v["duration"] / steps
    return out


def _ps_curvature_max(v) -> float:
    """Largest C = gamma [PS] the PS kinetics reach without feedback, 1/nm."""
    plateau = max(v["k_scr"] / v["k_P4"] - v["K_m"], 0.0)
    return v["gamma"] * max(v["ps0"], plateau)


def _preset_rate(v, key):
    """Default of a [lipids] rate key: the preset's value (None for custom)."""
    preset = _PS_PRESETS.get(v.get("preset"))
    return None if preset is None else preset[key]
