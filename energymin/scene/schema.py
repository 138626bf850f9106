"""Scene files: parse and validate TOML scene descriptions.

A scene file describes one membrane problem: the membrane itself (always), the
discretisation and solver settings, and each optional energy term as its own
TOML table. A table that is absent from the file is a term that is not
modelled, and the corresponding :class:`Scene` field is ``None``.

Everything is checked before anything runs. Every problem raises
:class:`SceneError`, whose message names the file, the dotted key
(``membrane.kappa``) and what is allowed there.

Units follow :mod:`energymin.physics.units`: nm, pN, pN nm, s, pN/nm^2, pN/nm.

The schema is table driven: :data:`TABLES` maps each TOML table to its
dataclass and a list of :class:`KeySpec`; cross-key rules are :class:`Rule`
entries on the table (:attr:`TableSpec.rules`) and cross-table rules live in
:data:`SCENE_RULES`. Adding a table means adding a frozen dataclass, a
:class:`TableSpec` in :data:`TABLES` and a field of the same name on
:class:`Scene`; a table whose stored fields are derived from the keys as
given (``[time]``: ``step`` or ``steps``) normalises them in
:attr:`TableSpec.finish`.

Kinetics: ``[time]`` makes the scene a time course (the membrane at
mechanical equilibrium at each step); ``[lipids]`` adds PS kinetics that set
C = gamma [PS] on the coat; ``[noise]`` adds seeded noise on the linker
fraction phi. In a kinetics scene ``linkers.phi`` is the initial value.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from energymin.kinetics import lipids as _lip
from energymin.kinetics.lipids import PRESETS as _PS_PRESETS
from energymin.physics.units import KBT

__all__ = [
    "SceneError",
    "Membrane",
    "Mesh",
    "Force",
    "Pole",
    "Pressure",
    "Curvature",
    "Linkers",
    "Solver",
    "Time",
    "Lipids",
    "Noise",
    "Scene",
    "KeySpec",
    "Rule",
    "TableSpec",
    "TABLES",
    "SCENE_RULES",
    "load_scene",
    "scene_from_dict",
    "scene_to_dict",
    "validate_scene",
    "with_changes",
    "describe",
]


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------

_NOVALUE = object()


class SceneError(ValueError):
    """A scene file or scene dict that cannot be used.

    Parameters
    ----------
    source : str
        The file path, or ``"<dict>"`` for scenes built from a dict.
    key : str or None
        Dotted name of the offending entry (``"membrane.kappa"``), a table
        name (``"pole"``), or ``None`` when the whole file is at fault
        (missing file, TOML syntax error).
    allowed : str
        Human-readable text of what is allowed there, e.g.
        ``"a number > 0 (pN nm)"``.
    problem : str, optional
        What is wrong, when the value alone does not say it.
    value : object, optional
        The offending value as read.

    Notes
    -----
    ``str(err)`` reads like
    ``tether.toml: membrane.kappa = -1.0: must be a number > 0 (pN nm)``.
    """

    def __init__(self, source, key, allowed, problem=None, value=_NOVALUE):
        self.source = str(source)
        self.key = key
        self.allowed = allowed
        self.problem = problem
        self.value = None if value is _NOVALUE else value
        parts = [self.source]
        if key is not None:
            label = key
            if value is not _NOVALUE:
                label += " = " + _toml_repr(value)
            parts.append(label)
        if value is not _NOVALUE:
            tail = f"must be {allowed}"
        else:
            tail = f"allowed: {allowed}"
        if problem:
            tail = f"{problem}; {tail}"
        parts.append(tail)
        super().__init__(": ".join(parts))


def _type_name(value) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, (list, tuple)):
        return "an array"
    if isinstance(value, numbers.Integral):
        return "an integer"
    if isinstance(value, numbers.Real):
        return "a float"
    if value is None:
        return "null"
    return f"a {type(value).__name__}"


def _toml_repr(value) -> str:
    """Render a value roughly as it would appear in a TOML file."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, Mapping):
        return "{...}" if value else "{}"
    if isinstance(value, (list, tuple)):
        return "[...]" if value else "[]"
    if value is None:
        return "null"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


# ---------------------------------------------------------------------------
# Dataclasses
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Membrane:
    """The membrane patch.

    Parameters
    ----------
    kappa : float
        Bending modulus, pN nm, in the convention W = kappa (H - C)^2 (no
        factor 1/2; twice the "standard" Helfrich modulus). The file may
        give it as ``kappa`` (pN nm) or ``kappa_kBT`` (units of k_BT =
        4.14 pN nm), exactly one of the two.
    tension : float
        Reservoir tension lambda0 at the patch edge, pN/nm.
    area : float
        Total membrane area of the patch, nm^2 (flat radius sqrt(area/pi)).
    edge : str
        Edge condition: ``"paper"`` (lambda(S) = lambda0, the seed's
        boundary-value condition) or ``"frame"`` (the edge radius is free
        and balances a frame tension lambda0: lambda(S) = lambda0 +
        kappa c1(S)^2 / 4).  docs/model.md.
    """

    kappa: float
    tension: float = 0.001
    area: float = 4.0e7
    edge: str = "paper"


@dataclass(frozen=True)
class Mesh:
    """Profile discretisation.

    Parameters
    ----------
    nodes : int
        Number of profile nodes from the pole to the edge, 20 to 5000.
    distribution : str
        Node placement: ``"adaptive"`` (refined where the shape bends) or
        ``"uniform"`` (uniform in arclength).
    """

    nodes: int = 200
    distribution: str = "adaptive"


@dataclass(frozen=True)
class Force:
    """Point force at the pole.

    Parameters
    ----------
    value : float
        Force, pN; positive pulls outward (toward +z). E = -F z_pole.
    """

    value: float


@dataclass(frozen=True)
class Pole:
    """Pole-height control: prescribe z_pole and report the holding force.

    Parameters
    ----------
    height : float
        Prescribed pole height z_pole, nm; nonzero (positive is outward).
    """

    height: float


@dataclass(frozen=True)
class Pressure:
    """Pressure difference across the membrane.

    Parameters
    ----------
    value : float
        Pressure p, pN/nm^2; positive pushes outward. On the whole patch
        E = -p V.
    area : float or None
        ``None`` (default): the pressure acts on the whole patch.  A number
        (nm^2): it acts on the inner membrane area only, a(s) < area in the
        material (area) coordinate, as the lab's solve_bvp code applies it
        on the coat: a normal load p sigma(a) with a smooth step sigma at
        the region's edge.  That load is not conservative (docs/model.md,
        "Pressure on part of the membrane"); area >= membrane.area is the
        whole patch.
    edge_width : float or None
        Width of the step at the region's edge in the area coordinate, nm^2
        (default area/20, the coat's default rule); only with ``area``.
    """

    value: float
    area: Optional[float] = None
    edge_width: Optional[float] = None


@dataclass(frozen=True)
class Curvature:
    """Spontaneous-curvature coat around the pole.

    Parameters
    ----------
    value : float or None
        Spontaneous curvature C on the coat, 1/nm, |C| <= 1; positive
        favours outward buds. Required without ``[lipids]``; ``None`` (and
        not allowed in the file) with ``[lipids]``, where C = gamma [PS] on
        the coat evolves in time.
    area : float
        Coat area a_coat, nm^2, carried by the material area coordinate;
        0 < area < membrane.area.
    edge_width : float
        Width of the smooth step at the coat edge, in the area coordinate,
        nm^2; 0 < edge_width < area (default area/20).
    """

    value: Optional[float]
    area: float
    edge_width: float


@dataclass(frozen=True)
class Linkers:
    """Membrane-cortex linkers: linear springs to the plane z = 0.

    Parameters
    ----------
    stiffness : float
        Spring constant k_lin of one linker, pN/nm.
    density : float
        Areal density rho of linker sites, 1/nm^2.
    bond_length : float
        Bell's-law bond length delta, nm (k_off = k_off0 exp(k_lin z delta / k_BT)).
    k_on : float
        Binding rate, 1/s.
    zeta : float
        k_off0 / k_on, dimensionless.
    phi : float or None
        Bound fraction. ``None``: solve to the linker steady state
        phi = phi_eq(z) consistent with the shape. A number in [0, 1]: in a
        static scene hold phi fixed and uniform; in a kinetics scene (with
        ``[time]``) the uniform initial value, which then evolves by Bell's
        law.
    bell : str
        The height in Bell's exponent: ``"signed"`` (the seed's k_lin z
        delta / k_BT: below the cortex a linker binds longer) or
        ``"absolute"`` (k_lin |z| delta / k_BT: stretched or compressed, it
        lets go faster).
    """

    stiffness: float
    density: float = 4.0e-4
    bond_length: float = 0.5
    k_on: float = 0.1
    zeta: float = 0.01
    phi: Optional[float] = None
    bell: str = "signed"


@dataclass(frozen=True)
class Solver:
    """L-BFGS settings.

    Parameters
    ----------
    gtol : float
        Convergence threshold on the scaled gradient, in (0, 1e-2].
    maxiter : int
        Iteration budget of one solve, 1 to 10**7: all coarse-to-fine stages,
        pole-height and linker loops together (a kinetics step is one solve).
    history : int
        Number of L-BFGS correction pairs kept, 3 to 200.
    method : str
        ``"lbfgs"`` (default) or ``"trust-krylov"`` (trust-region Newton with
        autograd Hessian-vector products; measured slower, docs/accuracy.md).
    precondition : str
        ``"gauss-newton"`` (default) or ``"diagonal"``.
    """

    gtol: float = 1e-6
    maxiter: int = 20000
    history: int = 40
    method: str = "lbfgs"
    precondition: str = "gauss-newton"


@dataclass(frozen=True)
class Time:
    """Time stepping of a kinetics scene.

    The file gives ``duration`` and exactly one of ``step`` or ``steps``;
    both are stored, normalised so that ``steps * step == duration``:
    ``steps = max(1, round(duration / step))``, ``step = duration / steps``.

    Parameters
    ----------
    duration : float
        Length of the run, s, > 0.
    step : float
        Time step, s, 0 < step <= duration.
    steps : int
        Number of steps, >= 1.
    save_every : int
        Save the shape every this many steps (default max(1, steps // 50)).
    checkpoint_every : int
        Write a checkpoint every this many steps.
    max_halvings : int
        How many times a step whose minimisation fails is halved before the
        run gives up, 0 to 12.
    regrid_every : int
        Redistribute the nodes every this many steps.
    pinch_radius : float
        A neck narrower than this ends the run as a pinch-off, nm, > 0.
    relative_gtol : float
        Each step's equilibrium stops once the scaled gradient is below
        ``relative_gtol`` times its value at the warm start (or
        ``solver.gtol``, whichever is smaller; never below 1e-9), so that the
        solve's error shrinks with the step; in (0, 1].
    coupling : str
        ``"split"``: first-order operator splitting, the kinetics see the
        shape at the start of the step (one solve per step). ``"heun"``: a
        second-order predictor-corrector, the kinetics see the mean of the
        shapes at the start and (predicted) end of the step (two solves).
    runaway_steps : int
        A point force above the tether barrier whose pole linkers have let
        go and whose pole keeps rising over this many steps ends the run as
        a runaway (no steady state; exit code 1); 0 switches the check off.
    """

    duration: float
    step: Optional[float] = None
    steps: Optional[int] = None
    save_every: Optional[int] = None
    checkpoint_every: int = 10
    max_halvings: int = 5
    regrid_every: int = 10
    pinch_radius: float = 3.0
    relative_gtol: float = 1e-2
    coupling: str = "split"
    runaway_steps: int = 5


@dataclass(frozen=True)
class Lipids:
    """PS kinetics on the coat; sets C = gamma [PS] there.

    d[PS]/dt = k_scr/(K_m + [PS]) e^(alpha H) [PS] - k_P4 [PS] e^(beta H),
    with H the local mean curvature (1/nm). [PS] is in an arbitrary
    concentration unit ("conc"); the presets use [PS](0) = ps0 = 1. See
    :mod:`energymin.kinetics.lipids` for the calibration of the presets.

    Parameters
    ----------
    preset : str
        ``"wt"``, ``"fast"`` (constitutively active scramblase), ``"slow"``
        (Scott-syndrome-like defect) or ``"custom"``. The rate keys default to
        the preset's values; with ``"custom"`` k_scr, K_m, k_P4, gamma and ps0
        are required.
    k_scr : float
        Scramblase rate, conc/s, > 0.
    K_m : float
        Scramblase saturation constant, conc, > 0.
    k_P4 : float
        Flippase rate, 1/s, > 0.
    gamma : float
        Spontaneous curvature per concentration, 1/(nm conc), > 0.
    ps0 : float
        Initial [PS] on the coat, conc, > 0.
    alpha, beta : float
        Curvature feedback of the scramblase and flippase, nm; 0 = off.
    """

    preset: str = "wt"
    k_scr: float = _PS_PRESETS["wt"]["k_scr"]
    K_m: float = _PS_PRESETS["wt"]["K_m"]
    k_P4: float = _PS_PRESETS["wt"]["k_P4"]
    gamma: float = _PS_PRESETS["wt"]["gamma"]
    ps0: float = _PS_PRESETS["wt"]["ps0"]
    alpha: float = 0.0
    beta: float = 0.0


@dataclass(frozen=True)
class Noise:
    """Seeded noise on the linker bound fraction phi.

    Parameters
    ----------
    initial : float
        Standard deviation of a Gaussian fluctuation added to the initial phi
        (per node), >= 0.
    amplitude : float
        Spatio-temporal noise: standard deviation per sqrt(second) added to
        phi at each step (amplitude sqrt(dt) per node), 1/sqrt(s), >= 0.
    seed : int
        Seed of ``numpy.random.default_rng``, >= 0.
    """

    initial: float = 0.0
    amplitude: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class Scene:
    """A validated scene.

    Parameters
    ----------
    name : str
        Scene name (top-level ``name``; default the file stem, or
        ``"scene"`` for dicts).
    membrane : Membrane
        Always present.
    mesh : Mesh
        Discretisation (defaults when ``[mesh]`` is absent).
    force, pole, pressure, curvature, linkers : optional
        Each ``None`` when its table is absent: that term is not modelled.
    solver : Solver
        Solver settings (defaults when ``[solver]`` is absent).
    time, lipids, noise : optional
        The kinetics tables; ``None`` when absent (``time is None``: a static
        scene).
    source : str
        Where the scene came from (file path or ``"<dict>"``). Not part of
        equality, so a scene equals its own round trip through a dict.
    """

    name: str
    membrane: Membrane
    mesh: Mesh = field(default_factory=Mesh)
    force: Optional[Force] = None
    pole: Optional[Pole] = None
    pressure: Optional[Pressure] = None
    curvature: Optional[Curvature] = None
    linkers: Optional[Linkers] = None
    solver: Solver = field(default_factory=Solver)
    time: Optional[Time] = None
    lipids: Optional[Lipids] = None
    noise: Optional[Noise] = None
    source: str = field(default="<dict>", compare=False)


# ---------------------------------------------------------------------------
# Schema
# ---------------------------------------------------------------------------

REQUIRED = object()  #: sentinel: a key with no default


@dataclass(frozen=True)
class Bound:
    """A range check with its human-readable text."""

    check: Callable[[Any], bool]
    text: str


def _fmt(x) -> str:
    if isinstance(x, int) and not isinstance(x, bool):
        if abs(x) >= 10**6 and str(x).rstrip("0") == "1":
            return f"10**{len(str(x)) - 1}"
        return str(x)
    return f"{x:g}"


def gt(a) -> Bound:
    return Bound(lambda v: v > a, f"> {_fmt(a)}")


def ge(a) -> Bound:
    return Bound(lambda v: v >= a, f">= {_fmt(a)}")


def interval(a, b, left="[", right="]") -> Bound:
    lo = (lambda v: v >= a) if left == "[" else (lambda v: v > a)
    hi = (lambda v: v <= b) if right == "]" else (lambda v: v < b)
    return Bound(lambda v: lo(v) and hi(v), f"in {left}{_fmt(a)}, {_fmt(b)}{right}")


def abs_le(a) -> Bound:
    return Bound(lambda v: abs(v) <= a, f"with |value| <= {_fmt(a)}")


def nonzero() -> Bound:
    return Bound(lambda v: v != 0, "!= 0")


def one_of(*choices) -> Bound:
    return Bound(lambda v: v in choices, "one of " + ", ".join(_toml_repr(c) for c in choices))


_KIND_TEXT = {
    "float": "a number",
    "optfloat": "a number",
    "int": "an integer",
    "str": "a string",
}


@dataclass(frozen=True)
class KeySpec:
    """One key of a scene table.

    Parameters
    ----------
    name : str
        Key as written in the file.
    kind : {"float", "int", "str", "optfloat"}
        ``float``: finite int or float, not bool (stored as float).
        ``int``: an integer, not bool and not a float. ``str``: a string.
        ``optfloat``: like ``float`` but optional with no default (``None``).
    default : object
        Default value, :data:`REQUIRED`, or a callable ``f(values) -> value``
        of the table's values parsed so far (keys earlier in the list).
    bound : Bound or None
        Range check and its text.
    unit : str
        Unit text ("" for dimensionless).
    doc : str
        One-line description (used by docs and :func:`describe`).
    field : str or None
        Dataclass field it fills (default: ``name``).
    scale : float
        Factor applied when filling ``field`` (``kappa_kBT`` -> kBT).
    alias : bool
        True for an alternative spelling (``kappa_kBT``) that
        :func:`scene_to_dict` never writes.
    """

    name: str
    kind: str
    default: Any = REQUIRED
    bound: Optional[Bound] = None
    unit: str = ""
    doc: str = ""
    field: Optional[str] = None
    scale: float = 1.0
    alias: bool = False

    @property
    def target(self) -> str:
        return self.field or self.name

    @property
    def allowed(self) -> str:
        if self.kind == "str" and self.bound is not None:
            return self.bound.text
        if self.bound is None:
            text = "a finite number" if self.kind in ("float", "optfloat") else _KIND_TEXT[self.kind]
        else:
            text = _KIND_TEXT[self.kind] + " " + self.bound.text
        if self.kind in ("float", "optfloat"):
            text += f" ({self.unit})" if self.unit else " (dimensionless)"
        return text


@dataclass(frozen=True)
class Rule:
    """A check across several keys (of one table, or of the whole scene).

    Parameters
    ----------
    key : str
        Dotted key reported when the rule fails.
    ok : callable
        ``ok(values) -> bool``. For table rules ``values`` is the dict of the
        table's dataclass fields; for scene rules it is a dict table name ->
        field dict (or ``None`` for an absent table).
    allowed : str
        What is allowed.
    problem : callable or None
        ``problem(values) -> str``, a description of the failure.
    value : callable or None
        ``value(values) -> object``, the offending value to print.
    """

    key: str
    ok: Callable[[Any], bool]
    allowed: str
    problem: Optional[Callable[[Any], str]] = None
    value: Optional[Callable[[Any], Any]] = None


@dataclass(frozen=True)
class TableSpec:
    """One TOML table of the scene file.

    Parameters
    ----------
    name : str
        Table name, also the :class:`Scene` field it fills.
    cls : type
        The frozen dataclass built from it.
    keys : sequence of KeySpec
        Its keys, in checking order.
    required : bool
        Whether the table must be present.
    fill_defaults : bool
        When absent and not required: ``True`` builds the dataclass from
        defaults (mesh, solver); ``False`` leaves the field ``None`` (the
        term is not modelled).
    exactly_one : sequence of tuple of str
        Groups of keys of which exactly one must be given.
    rules : sequence of Rule
        Cross-key checks, run after every key passed.
    doc : str
        One-line description.
    finish : callable or None
        ``finish(values) -> values``, run after the rules: fills fields
        derived from the keys as given (``[time]`` stores both ``step`` and
        ``steps``).
    """

    name: str
    cls: type
    keys: Sequence[KeySpec]
    required: bool = False
    fill_defaults: bool = False
    exactly_one: Sequence[tuple] = ()
    rules: Sequence[Rule] = ()
    doc: str = ""
    finish: Optional[Callable[[dict], dict]] = None

    def key(self, name: str) -> KeySpec:
        for spec in self.keys:
            if spec.name == name:
                return spec
        raise KeyError(name)


def _spec_list(*specs):
    return tuple(specs)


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
        _spec_list(
            KeySpec("kappa", "float", REQUIRED, interval(0.1, 1e6), "pN nm", "bending modulus (W = kappa (H - C)^2)"),
            KeySpec(
                "kappa_kBT", "float", REQUIRED, interval(0.025, 2.4e5), "kBT",
                "bending modulus in units of kBT = 4.14 pN nm (converted to kappa)",
                field="kappa", scale=KBT, alias=True,
            ),
            KeySpec("tension", "float", 0.001, interval(1e-8, 100), "pN/nm", "reservoir tension lambda0 at the edge"),
            KeySpec("area", "float", 4.0e7, interval(1e3, 1e12), "nm^2", "total patch area (flat radius sqrt(area/pi))"),
            KeySpec(
                "edge", "str", "paper", one_of("paper", "frame"), "",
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
        _spec_list(
            KeySpec("nodes", "int", 200, interval(20, 5000), "", "profile nodes from pole to edge"),
            KeySpec(
                "distribution", "str", "adaptive", one_of("adaptive", "uniform"), "",
                "node placement",
            ),
        ),
        fill_defaults=True,
        doc="profile discretisation",
    ),
    "force": TableSpec(
        "force",
        Force,
        _spec_list(KeySpec("value", "float", REQUIRED, abs_le(100), "pN", "point force at the pole, outward positive")),
        doc="point force at the pole",
    ),
    "pole": TableSpec(
        "pole",
        Pole,
        _spec_list(KeySpec("height", "float", REQUIRED, Bound(lambda v: v != 0 and abs(v) <= 1e7, "!= 0 and with |value| <= 10**7"),
                           "nm", "prescribed pole height")),
        doc="pole-height control (reports the holding force)",
    ),
    "pressure": TableSpec(
        "pressure",
        Pressure,
        _spec_list(
            KeySpec("value", "float", REQUIRED, abs_le(0.01), "pN/nm^2", "pressure, outward positive"),
            KeySpec(
                "area", "optfloat", None, gt(0), "nm^2",
                "pressure on the inner membrane area a < area only (material coordinate); "
                "absent = the whole patch",
            ),
            KeySpec(
                "edge_width", "optfloat", lambda v: None if v["area"] is None else v["area"] / 20.0, gt(0),
                "nm^2", "width of the smooth step at the pressure region's edge (default area/20; only with area)",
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
                problem=lambda v: f"wider than the pressure region (pressure.area = {_toml_repr(v['area'])} nm^2)",
                value=lambda v: v["edge_width"],
            ),
        ),
        doc="pressure (whole patch, or the inner area a < pressure.area)",
    ),
    "curvature": TableSpec(
        "curvature",
        Curvature,
        _spec_list(
            KeySpec(
                "value", "optfloat", None, abs_le(1.0), "1/nm",
                "spontaneous curvature C on the coat (required without [lipids], not allowed with it)",
            ),
            KeySpec("area", "float", REQUIRED, interval(0, MAX_COAT_AREA, left="("), "nm^2", "coat area (material coordinate)"),
            KeySpec(
                "edge_width", "float", lambda v: v["area"] / 20.0, gt(0), "nm^2",
                "width of the smooth coat edge in the area coordinate (default area/20)",
            ),
        ),
        rules=(
            Rule(
                "curvature.edge_width",
                lambda v: v["edge_width"] < v["area"],
                "a number > 0 and < curvature.area (nm^2)",
                problem=lambda v: f"wider than the coat (curvature.area = {_toml_repr(v['area'])} nm^2)",
                value=lambda v: v["edge_width"],
            ),
        ),
        doc="spontaneous-curvature coat",
    ),
    "linkers": TableSpec(
        "linkers",
        Linkers,
        _spec_list(
            KeySpec("stiffness", "float", REQUIRED, interval(0, 100, left="("), "pN/nm", "spring constant k_lin per linker"),
            KeySpec("density", "float", 4.0e-4, interval(0, 1, left="("), "1/nm^2", "linker density rho"),
            KeySpec("bond_length", "float", 0.5, interval(0, 1000), "nm", "Bell bond length delta"),
            KeySpec("k_on", "float", 0.1, interval(1e-6, 1e6), "1/s", "binding rate"),
            KeySpec("zeta", "float", 0.01, interval(1e-9, 1e6), "", "k_off0 / k_on"),
            KeySpec(
                "phi", "optfloat", None, interval(0, 1), "",
                "uniform bound fraction: held fixed in a static scene, the initial value "
                "with [time]; absent = steady state phi_eq(z)",
            ),
            KeySpec(
                "bell", "str", "signed", one_of("signed", "absolute"), "",
                "Bell's law k_off = k_off0 exp(k_lin z delta / kBT) with z signed (the seed's) or |z|",
            ),
        ),
        doc="membrane-cortex linkers",
    ),
    "solver": TableSpec(
        "solver",
        Solver,
        _spec_list(
            KeySpec("gtol", "float", 1e-6, interval(0, 1e-2, left="("), "", "scaled-gradient tolerance"),
            KeySpec("maxiter", "int", 20000, interval(1, 10**7), "",
                    "iteration budget of one solve (all stages and outer loops)"),
            KeySpec("history", "int", 40, interval(3, 200), "", "L-BFGS memory"),
            KeySpec(
                "method", "str", "lbfgs", one_of("lbfgs", "trust-krylov"), "",
                "minimiser: L-BFGS-B or trust-region Newton-Krylov",
            ),
            KeySpec(
                "precondition", "str", "gauss-newton", one_of("gauss-newton", "diagonal"), "",
                "change of variables of the minimiser",
            ),
        ),
        fill_defaults=True,
        doc="L-BFGS settings",
    ),
    "time": TableSpec(
        "time",
        Time,
        _spec_list(
            KeySpec("duration", "float", REQUIRED, interval(0, 1e7, left="("), "s", "length of the run"),
            KeySpec("step", "float", REQUIRED, gt(0), "s", "time step (or give steps)"),
            KeySpec(
                "steps", "int", REQUIRED, interval(1, MAX_STEPS), "", "number of steps (or give step)",
                alias=True,
            ),
            KeySpec(
                "save_every", "int", lambda v: max(1, _time_steps(v) // 50), interval(1, 10**9), "",
                "save the shape every this many steps (default max(1, steps // 50))",
            ),
            KeySpec("checkpoint_every", "int", 10, interval(1, 10**9), "", "write a checkpoint every this many steps"),
            KeySpec(
                "max_halvings", "int", 5, interval(0, 12), "",
                "halvings of a step whose minimisation fails before giving up",
            ),
            KeySpec("regrid_every", "int", 10, interval(1, 10**9), "", "redistribute the nodes every this many steps"),
            KeySpec(
                "pinch_radius", "float", 3.0, interval(0, 1000, left="("), "nm",
                "a neck narrower than this ends the run (pinch-off)",
            ),
            KeySpec(
                "relative_gtol", "float", 1e-2, interval(0, 1, left="("), "",
                "each step's solve reduces the scaled gradient at its warm start by this factor "
                "(or to solver.gtol if smaller; never below 1e-9)",
            ),
            KeySpec(
                "coupling", "str", "split", one_of("split", "heun"), "",
                "kinetics-equilibrium coupling: first-order splitting (one solve per step) or "
                "the second-order Heun predictor-corrector (two solves per step)",
            ),
            KeySpec(
                "runaway_steps", "int", 5, Bound(lambda v: v == 0 or 2 <= v <= 1000, "0 (off) or in [2, 1000]"), "",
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
                problem=lambda v: f"longer than the run (time.duration = {_toml_repr(v['duration'])} s)",
                value=lambda v: v["step"],
            ),
            Rule(
                "time.step",
                lambda v: v.get("step") is None or _time_steps(v) <= MAX_STEPS,
                f"a number >= time.duration / {MAX_STEPS} (s): at most {MAX_STEPS} steps",
                problem=lambda v: (f"time.duration / time.step = {v['duration'] / v['step']:.3g} steps "
                                   f"(time.duration = {_toml_repr(v['duration'])} s)"),
                value=lambda v: v["step"],
            ),
        ),
        finish=lambda v: _finish_time(v),
        doc="time stepping (a kinetics scene)",
    ),
    "lipids": TableSpec(
        "lipids",
        Lipids,
        _spec_list(
            KeySpec(
                "preset", "str", "wt", one_of("wt", "fast", "slow", "custom"), "",
                "rate preset; the rate keys default to its values",
            ),
            KeySpec(
                "k_scr", "float", lambda v: _preset_rate(v, "k_scr"), interval(1e-9, 1e3), "conc/s",
                "scramblase rate",
            ),
            KeySpec(
                "K_m", "float", lambda v: _preset_rate(v, "K_m"), interval(1e-9, 1e9), "conc",
                "scramblase saturation constant",
            ),
            KeySpec("k_P4", "float", lambda v: _preset_rate(v, "k_P4"), interval(1e-9, 1e3), "1/s", "flippase rate"),
            KeySpec(
                "gamma", "float", lambda v: _preset_rate(v, "gamma"), interval(1e-9, 1), "1/(nm conc)",
                "spontaneous curvature per concentration, C = gamma [PS]",
            ),
            KeySpec(
                "ps0", "float", lambda v: _preset_rate(v, "ps0"), interval(1e-9, 1e9), "conc",
                "initial [PS] on the coat",
            ),
            KeySpec("alpha", "float", 0.0, abs_le(MAX_FEEDBACK), "nm", "curvature feedback of the scramblase, e^(alpha H)"),
            KeySpec("beta", "float", 0.0, abs_le(MAX_FEEDBACK), "nm", "curvature feedback of the flippase, e^(beta H)"),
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
        _spec_list(
            KeySpec("initial", "float", 0.0, interval(0, 1), "", "std of a Gaussian fluctuation of the initial phi"),
            KeySpec(
                "amplitude", "float", 0.0, interval(0, 10), "1/sqrt(s)",
                "spatio-temporal noise on phi: std amplitude sqrt(dt) per node and step",
            ),
            KeySpec("seed", "int", 0, ge(0), "", "seed of numpy.random.default_rng"),
        ),
        doc="seeded noise on the linker fraction phi",
    ),
}
"""Table name -> :class:`TableSpec`, in checking and writing order."""


def _tube_area(s) -> float:
    """Area of a tube of the tether radius as long as the prescribed pole height, nm^2."""
    m = s["membrane"]
    radius = math.sqrt(m["kappa"] / (4.0 * m["tension"]))
    return 2.0 * math.pi * radius * abs(s["pole"]["height"])


SCENE_RULES: tuple = (
    Rule(
        "pole.height",
        lambda s: s["pole"] is None or _tube_area(s) < s["membrane"]["area"],
        "a height whose tube of the tether radius sqrt(kappa/(4 tension)) fits in the patch: "
        "2 pi R |height| < membrane.area",
        problem=lambda s: (
            f"a tube of radius {math.sqrt(s['membrane']['kappa'] / (4 * s['membrane']['tension'])):.4g} nm "
            f"that long needs {_tube_area(s):.4g} nm^2, more than membrane.area = "
            f"{_toml_repr(s['membrane']['area'])} nm^2"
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
            f"(membrane.area = {_toml_repr(s['membrane']['area'])} nm^2)"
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

_TOP_KEYS = ("name",)
_NAME_ALLOWED = "a non-empty string"


# ---------------------------------------------------------------------------
# Parsing
# ---------------------------------------------------------------------------


def _coerce(spec: KeySpec, raw, source: str, dotted: str):
    """Type-check and range-check one value; return it converted."""
    kind = spec.kind
    if kind == "optfloat" and raw is None:
        return None
    if kind in ("float", "optfloat"):
        if isinstance(raw, bool) or not isinstance(raw, numbers.Real):
            raise SceneError(source, dotted, spec.allowed, f"{_type_name(raw)} is not a number", raw)
        try:
            val = float(raw)
        except (OverflowError, ValueError):
            raise SceneError(source, dotted, spec.allowed, "not a finite number", raw) from None
        if not math.isfinite(val):
            raise SceneError(source, dotted, spec.allowed, "not a finite number", raw)
    elif kind == "int":
        if isinstance(raw, bool) or not isinstance(raw, numbers.Integral):
            raise SceneError(source, dotted, spec.allowed, f"{_type_name(raw)} is not an integer", raw)
        val = int(raw)
    elif kind == "str":
        if not isinstance(raw, str):
            raise SceneError(source, dotted, spec.allowed, f"{_type_name(raw)} is not a string", raw)
        val = raw
    else:  # pragma: no cover - schema error
        raise TypeError(f"unknown key kind {kind!r}")
    if spec.bound is not None and not spec.bound.check(val):
        raise SceneError(source, dotted, spec.allowed, value=raw)
    return val


def _parse_table(tspec: TableSpec, raw: Mapping, source: str) -> dict:
    """Validate one table; return the dict of dataclass field values."""
    known = {k.name for k in tspec.keys}
    for key in raw:
        if key not in known:
            raise SceneError(
                source,
                f"{tspec.name}.{key}",
                f"keys of [{tspec.name}]: " + ", ".join(k.name for k in tspec.keys),
                "unknown key",
            )
    present = {k for k, v in raw.items() if v is not None}
    grouped = set()
    for group in tspec.exactly_one:
        grouped.update(group)
        given = [k for k in group if k in present]
        if len(given) != 1:
            allowed = "exactly one of " + " or ".join(
                f"{tspec.name}.{k} ({tspec.key(k).unit})" for k in group
            )
            if given:
                problem = " and ".join(f"{tspec.name}.{k}" for k in given) + " given together"
            else:
                problem = "missing (required)"
            raise SceneError(source, f"{tspec.name}.{group[0]}", allowed, problem)

    values: dict = {}
    for spec in tspec.keys:
        dotted = f"{tspec.name}.{spec.name}"
        if spec.name in present:
            val = _coerce(spec, raw[spec.name], source, dotted)
            if val is not None and spec.scale != 1.0:
                val = val * spec.scale
            values[spec.target] = val
        elif spec.name in grouped:
            continue  # another member of its group supplied the field
        elif spec.default is REQUIRED:
            raise SceneError(source, dotted, spec.allowed, "missing (required)")
        elif callable(spec.default):
            values[spec.target] = spec.default(values)
        else:
            values[spec.target] = spec.default
    for rule in tspec.rules:
        _apply_rule(rule, values, source)
    if tspec.finish is not None:
        values = tspec.finish(values)
    return values


def _apply_rule(rule: Rule, values, source: str):
    if rule.ok(values):
        return
    problem = rule.problem(values) if rule.problem else None
    if rule.value is not None:
        raise SceneError(source, rule.key, rule.allowed, problem, rule.value(values))
    raise SceneError(source, rule.key, rule.allowed, problem)


def scene_from_dict(d: Mapping, source: str = "<dict>", default_name: str = "scene") -> Scene:
    """Build a validated :class:`Scene` from a dict in the file's layout.

    Parameters
    ----------
    d : Mapping
        ``{"name": ..., "membrane": {...}, "mesh": {...}, ...}``, as
        :func:`tomllib.load` returns it. A ``None`` value is treated as
        absent (a ``None`` table is a term not modelled, a ``None`` key takes
        its default), so dicts that went through JSON load too.
    source : str
        Named in error messages (file path or ``"<dict>"``).
    default_name : str
        Scene name when ``d`` has no ``name``.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        On the first problem found, in a fixed order: unknown top-level
        entries, ``name``, then each table in :data:`TABLES` order (unknown
        keys, exactly-one groups, keys in schema order, table rules), then
        :data:`SCENE_RULES`.
    """
    source = str(source)
    if not isinstance(d, Mapping):
        raise SceneError(source, None, "a table of scene tables", f"{_type_name(d)} given")
    allowed_top = "top-level keys: " + ", ".join(_TOP_KEYS) + "; tables: " + ", ".join(
        f"[{t}]" for t in TABLES
    )
    for key in d:
        if key not in TABLES and key not in _TOP_KEYS:
            kind = "unknown table" if isinstance(d[key], Mapping) else "unknown key"
            raise SceneError(source, str(key), allowed_top, kind)

    name = d.get("name")
    if name is None:
        name = default_name
    elif not isinstance(name, str) or not name.strip():
        raise SceneError(source, "name", _NAME_ALLOWED, value=name)

    parsed: dict = {}
    for tname, tspec in TABLES.items():
        raw = d.get(tname)
        if raw is None:
            if tspec.required:
                raise SceneError(
                    source, tname, f"a [{tname}] table ({tspec.doc})", "missing table"
                )
            parsed[tname] = _parse_table(tspec, {}, source) if tspec.fill_defaults else None
            continue
        if not isinstance(raw, Mapping):
            raise SceneError(
                source, tname, f"a table [{tname}]", f"{_type_name(raw)} is not a table", raw
            )
        parsed[tname] = _parse_table(tspec, raw, source)

    for rule in SCENE_RULES:
        _apply_rule(rule, parsed, source)

    objects = {
        tname: (None if vals is None else TABLES[tname].cls(**vals)) for tname, vals in parsed.items()
    }
    return Scene(name=name, source=source, **objects)


def load_scene(path) -> Scene:
    """Read and validate a scene TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The scene file. Its stem is the scene name unless the file sets
        ``name``.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        If the file cannot be read, is not valid TOML, or fails validation.
    """
    source = os.fspath(path)
    try:
        with open(source, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise SceneError(source, None, "an existing scene file (TOML)", "file not found") from None
    except IsADirectoryError:
        raise SceneError(source, None, "a scene file (TOML)", "is a directory") from None
    except OSError as exc:
        raise SceneError(source, None, "a readable scene file (TOML)", f"cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise SceneError(source, None, "a valid TOML document (UTF-8)", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(source, None, "a valid TOML document", f"TOML syntax error: {exc}") from None
    except RecursionError:
        raise SceneError(source, None, "a scene file: tables of keys (TOML)",
                         "arrays or tables nested too deeply") from None
    return scene_from_dict(data, source=source, default_name=Path(source).stem or "scene")


# ---------------------------------------------------------------------------
# Writing and changing
# ---------------------------------------------------------------------------


def scene_to_dict(scene: Scene) -> dict:
    """The scene in the file's layout, defaults filled in.

    Only the canonical spelling of each key is written (``kappa`` in pN nm,
    never ``kappa_kBT``); absent tables and ``None`` values (such as
    ``linkers.phi`` at steady state) are omitted; ``source`` is not written.
    The result is JSON- and TOML-serialisable and
    ``scene_from_dict(scene_to_dict(s)) == s``.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    dict
    """
    out: dict = {"name": scene.name}
    for tname, tspec in TABLES.items():
        obj = getattr(scene, tname)
        if obj is None:
            continue
        table = {}
        for spec in tspec.keys:
            if spec.alias:
                continue
            val = getattr(obj, spec.target)
            if val is None:
                continue
            table[spec.name] = val
        out[tname] = table
    return out


def validate_scene(scene: Scene) -> Scene:
    """Re-validate a scene built by hand; return the validated copy.

    Raises
    ------
    SceneError
    """
    new = scene_from_dict(scene_to_dict(scene), source=scene.source)
    return dataclasses.replace(new, source=scene.source)


def with_changes(scene: Scene, changes: Optional[Mapping[str, Any]] = None, **kwargs) -> Scene:
    """A new, validated scene with some entries changed.

    Parameters
    ----------
    scene : Scene
    changes : Mapping, optional
        Dotted keys to values, e.g. ``{"mesh.nodes": 400, "force.value": 5.0}``.
        ``"table.key": value`` sets a key (creating the table if absent);
        ``"table.key": None`` removes it (back to its default);
        ``"table": {...}`` replaces a whole table; ``"table": None`` removes
        it (the term is no longer modelled); ``"name": "..."`` renames.
        Setting one key of an exactly-one group (``membrane.kappa_kBT``)
        drops the others (``membrane.kappa``).
    **kwargs
        The same, with ``__`` for the dot: ``with_changes(s, mesh__nodes=400)``.

    Returns
    -------
    Scene
        Validated like a file; ``source`` is kept from ``scene``.

    Raises
    ------
    SceneError
        If the changed scene is invalid (the source reads
        ``"<source> (with changes)"``).
    """
    allc = dict(changes or {})
    allc.update({k.replace("__", "."): v for k, v in kwargs.items()})
    d = scene_to_dict(scene)
    source = f"{scene.source} (with changes)"
    # A key still at its derived default (curvature.edge_width = area/20)
    # follows the keys it derives from, unless it is changed itself.
    for tname, tspec in TABLES.items():
        obj = getattr(scene, tname)
        if obj is None or not any(str(k).split(".")[0] == tname for k in allc):
            continue
        old = dataclasses.asdict(obj)
        for spec in tspec.keys:
            if callable(spec.default) and f"{tname}.{spec.name}" not in allc:
                try:
                    if old[spec.target] == spec.default(old):
                        d[tname].pop(spec.name, None)
                except Exception:  # pragma: no cover - defensive
                    pass
    for dotted, value in allc.items():
        parts = str(dotted).split(".")
        if len(parts) == 1:
            if value is None:
                d.pop(parts[0], None)
            else:
                d[parts[0]] = dict(value) if isinstance(value, Mapping) else value
        elif len(parts) == 2:
            tname, key = parts
            table = d.get(tname)
            if table is None:
                table = {}
            elif not isinstance(table, dict):
                raise SceneError(source, tname, f"a table [{tname}]", "not a table", table)
            else:
                table = dict(table)
            tspec = TABLES.get(tname)
            if tspec is not None:
                for group in tspec.exactly_one:
                    if key in group:
                        for other in group:
                            if other != key:
                                table.pop(other, None)
            if value is None:
                table.pop(key, None)
            else:
                table[key] = value
            d[tname] = table
        else:
            raise SceneError(source, str(dotted), "a key \"table.key\" or a table/top-level name", "too many dots")
    new = scene_from_dict(d, source=source)
    return dataclasses.replace(new, source=scene.source)


# ---------------------------------------------------------------------------
# Summary
# ---------------------------------------------------------------------------


def _g(x, digits=4) -> str:
    return f"{x:.{digits}g}"


def describe(scene: Scene) -> str:
    """A human-readable, multi-line summary of what the scene models.

    Lists every modelled energy term with its parameters (defaults filled,
    with units), derived scales (kappa in kBT, flat patch radius, tether
    radius and force, bending-tension length, linker confinement), and the
    mesh and solver settings. Terms that are not modelled are not listed.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    str
    """
    m = scene.membrane
    kappa, lam = m.kappa, m.tension
    lines = [f'scene "{scene.name}" ({scene.source})', "energy terms modelled:"]

    def term(label, text):
        lines.append(f"  {label:<22}{text}")

    term(
        "bending",
        f"kappa = {_g(kappa)} pN nm ({_g(kappa / KBT)} kBT), W = kappa (H - C)^2; "
        "Gaussian term constant (Gauss-Bonnet), omitted",
    )
    term(
        "tension reservoir",
        f"lambda0 = {_g(lam)} pN/nm at the edge, E = lambda0 (A - pi r_edge^2); "
        f"patch area {_g(m.area)} nm^2",
    )
    if m.edge == "paper":
        term("edge condition", "paper: lambda(S) = lambda0 (the seed's BVP; edge radius found for membrane.area)")
    else:
        term("edge condition", "frame: the free edge balances a frame tension lambda0, "
             "lambda(S) = lambda0 + kappa c1(S)^2/4")
    f0 = 2 * math.pi * math.sqrt(kappa * lam)
    if scene.pressure is not None:
        pr = scene.pressure
        if pr.area is None or pr.area >= m.area:
            where = "on the whole patch" + ("" if pr.area is None else
                                            f" (pressure.area {_g(pr.area)} >= membrane.area)")
            term("pressure", f"p = {_g(pr.value)} pN/nm^2 (outward positive) {where}, E = -p V")
        else:
            term(
                "pressure",
                f"p = {_g(pr.value)} pN/nm^2 (outward positive) on the inner area a < {_g(pr.area)} nm^2 only "
                f"(flat radius {_g(math.sqrt(pr.area / math.pi))} nm), step width {_g(pr.edge_width)} nm^2",
            )
            term(
                "",
                "a normal load p sigma(a), not conservative: solved as a fixed point of a frozen ring force "
                "at the region's edge (docs/model.md); reported energy -p V_region",
            )
    if scene.force is not None:
        F = scene.force.value
        term(
            "point force",
            f"F = {_g(F)} pN at the pole (outward positive), E = -F z_pole; F/f0 = {_g(F / f0, 3)}",
        )
    if scene.pole is not None:
        term(
            "pole-height control",
            f"z_pole = {_g(scene.pole.height)} nm prescribed; the holding force is reported",
        )
    if scene.curvature is not None:
        c = scene.curvature
        if c.value is None:
            inv = ""
            ctext = "C = gamma [PS] (PS kinetics, below)"
        else:
            inv = f"1/|C| = {_g(1 / abs(c.value))} nm; " if c.value != 0 else ""
            ctext = f"C = {_g(c.value)} 1/nm"
        term(
            "spontaneous curvature",
            f"{ctext} on a coat of area {_g(c.area)} nm^2, "
            f"edge width {_g(c.edge_width)} nm^2",
        )
        term(
            "",
            f"{inv}coat flat radius {_g(math.sqrt(c.area / math.pi))} nm, "
            f"closed-bud radius sqrt(a/4pi) = {_g(math.sqrt(c.area / (4 * math.pi)))} nm",
        )
    if scene.linkers is not None:
        lk = scene.linkers
        kinetic = scene.time is not None
        if lk.phi is None:
            mode = "steady state phi = phi_eq(z)"
            if kinetic:
                mode = "Bell kinetics from the unstretched steady state phi_eq(0) = 1/(1 + zeta)"
            phi0 = 1.0 / (1.0 + lk.zeta)
            phitext = f"phi_eq(0) = 1/(1+zeta) = {_g(phi0)}"
        else:
            if kinetic:
                mode = f"Bell kinetics from initial uniform phi = {_g(lk.phi)}"
            else:
                mode = f"fixed uniform phi = {_g(lk.phi)}"
            phi0 = lk.phi
            phitext = f"phi = {_g(phi0)}"
        term(
            "linkers",
            f"{mode}; k_lin = {_g(lk.stiffness)} pN/nm, rho = {_g(lk.density)} 1/nm^2, "
            f"delta = {_g(lk.bond_length)} nm, k_on = {_g(lk.k_on)} 1/s, zeta = {_g(lk.zeta)}",
        )
        term(
            "",
            "Bell's law k_off = k_off0 exp(k_lin z delta / kBT), z signed (below the cortex binds longer)"
            if lk.bell == "signed" else
            "Bell's law k_off = k_off0 exp(k_lin |z| delta / kBT) (stretched or compressed alike)",
        )
        k = lk.density * lk.stiffness * phi0
        extra = f"confinement rho k_lin phi = {_g(k)} pN/nm^3 ({phitext})"
        if k > 0:
            extra += f", length (kappa/(2k))^(1/4) = {_g((kappa / (2 * k)) ** 0.25)} nm"
        term("", extra)
        if lk.bond_length > 0:
            term(
                "",
                f"Bell force scale kBT/delta = {_g(KBT / lk.bond_length)} pN per linker "
                f"(height kBT/(k_lin delta) = {_g(KBT / (lk.stiffness * lk.bond_length))} nm)",
            )
        else:
            term("", "bond_length = 0: k_off does not depend on the force")
        if kinetic:
            term(
                "",
                f"k_off0 = zeta k_on = {_g(lk.zeta * lk.k_on)} 1/s; relaxation time "
                f"1/(k_on + k_off0) = {_g(1 / (lk.k_on * (1 + lk.zeta)))} s at z = 0",
            )
    if scene.lipids is not None:

        lp = scene.lipids
        rates = _lip.params(lp)
        label = "custom rates" if lp.preset == "custom" else f'preset "{lp.preset}"'
        term(
            "PS kinetics",
            f"{label}: k_scr = {_g(lp.k_scr)} conc/s, K_m = {_g(lp.K_m)} conc, "
            f"k_P4 = {_g(lp.k_P4)} 1/s, gamma = {_g(lp.gamma)} 1/(nm conc), ps0 = {_g(lp.ps0)} conc",
        )
        term(
            "",
            "d[PS]/dt = k_scr e^(alpha H) [PS]/(K_m + [PS]) - k_P4 e^(beta H) [PS], "
            "C = gamma [PS] on the coat",
        )
        cstar = rates.C_plateau
        text = f"C(0) = {_g(rates.C0)} 1/nm, plateau C* = {_g(cstar)} 1/nm (without feedback)"
        if cstar != rates.C0:
            t99 = _lip.saturation_time(rates, 0.99)
            text += f"; 99% of the way after {_g(t99)} s ({_g(t99 / 60, 3)} min)"
            if scene.time is not None:
                ps_end = float(_lip.step(rates.ps0, 0.0, scene.time.duration, rates))
                frac = (ps_end - rates.ps0) / (rates.plateau - rates.ps0)
                text += f", {_g(100 * frac, 3)}% at the end of the run"
        term("", text)
        if lp.alpha == 0 and lp.beta == 0:
            term("", "curvature feedback off (alpha = beta = 0)")
        else:
            term("", f"curvature feedback alpha = {_g(lp.alpha)} nm, beta = {_g(lp.beta)} nm")
    if scene.noise is not None:
        nz = scene.noise
        term(
            "noise on phi",
            f"initial std {_g(nz.initial)}, spatio-temporal {_g(nz.amplitude)}/sqrt(s) "
            f"(std amplitude sqrt(dt) per node and step), seed {nz.seed}",
        )
    if scene.time is not None:
        t = scene.time
        evolves = [n for n, o in (("phi", scene.linkers), ("[PS]", scene.lipids)) if o is not None]
        lines.append(
            f"time: {_g(t.duration)} s ({_g(t.duration / 60, 3)} min) in {t.steps} steps of "
            f"{_g(t.step)} s; " + ("evolving " + " and ".join(evolves) if evolves
                                    else "nothing evolves (no [linkers] or [lipids])")
        )
        lines.append(
            f"  save every {t.save_every} steps, checkpoint every {t.checkpoint_every}, "
            f"regrid every {t.regrid_every}; a failed step is halved up to {t.max_halvings} times; "
            f"a neck narrower than {_g(t.pinch_radius)} nm ends the run (pinch-off)"
        )
        coupling = ("first-order splitting, one solve per step" if t.coupling == "split"
                    else "second-order Heun predictor-corrector, two solves per step")
        lines.append(
            f"  coupling: {coupling}; each step's solve to min(gtol, {_g(t.relative_gtol)} x its starting "
            "scaled gradient)"
        )
        if scene.force is not None and scene.linkers is not None:
            lines.append(
                "  runaway check: " + (
                    "off" if t.runaway_steps == 0 else
                    f"a force above the tether barrier with phi_pole < 0.01 and a pole rising over "
                    f"{t.runaway_steps} steps ends the run (exit code 1)")
            )

    lines.append("derived scales:")
    derived = [
        ("patch flat radius sqrt(area/pi)", math.sqrt(m.area / math.pi), "nm"),
        ("tether radius sqrt(kappa/(4 lambda0))", math.sqrt(kappa / (4 * lam)), "nm"),
        ("tether force 2 pi sqrt(kappa lambda0)", f0, "pN"),
        ("bending-tension length sqrt(kappa/(2 lambda0))", math.sqrt(kappa / (2 * lam)), "nm"),
    ]
    width = max(len(label) for label, _, _ in derived)
    for label, val, unit in derived:
        lines.append(f"  {label:<{width}}  {_g(val)} {unit}")
    lines.append(f"mesh: {scene.mesh.nodes} nodes, {scene.mesh.distribution} distribution")
    s = scene.solver
    lines.append(f"solver: L-BFGS, gtol = {_g(s.gtol)}, maxiter = {s.maxiter}, history = {s.history}")
    return "\n".join(lines)
