"""The small language the scene schema is written in.

A scene table is a :class:`TableSpec`: its dataclass, its keys (each a
:class:`KeySpec` with a kind, a :class:`Bound` on its range, a unit and a
one-line description) and its cross-key :class:`Rule` checks. The schema
itself (:data:`energymin.scene.schema.TABLES`) is written in these terms; the
parser (:mod:`energymin.scene.parser`) reads them.

Defaults live in one place, the dataclass fields (:mod:`energymin.scene.tables`):
a :class:`KeySpec` states no default of its own, only a ``derive`` rule for a
default computed from other keys (``curvature.edge_width = area / 20``), and
:meth:`TableSpec.default` reads the rest from the dataclass.
"""

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence

from energymin.scene.errors import toml_repr

__all__ = [
    "REQUIRED",
    "Bound",
    "gt",
    "ge",
    "interval",
    "abs_le",
    "one_of",
    "KeySpec",
    "Rule",
    "TableSpec",
]

REQUIRED = object()  #: sentinel: a key with no default


@dataclass(frozen=True)
class Bound:
    """A range check with its human-readable text.

    Parameters
    ----------
    check : callable
        ``check(value) -> bool`` on the value after its type check.
    text : str
        What is allowed, as error messages print it (``"in [0.1, 1e+06]"``).
    """

    check: Callable[[Any], bool]
    text: str


def _fmt(x) -> str:
    """A bound's number as its text shows it: ``10**7`` for a large power of ten, else ``%g``."""
    if isinstance(x, int) and not isinstance(x, bool):
        if abs(x) >= 10**6 and str(x).rstrip("0") == "1":
            return f"10**{len(str(x)) - 1}"
        return str(x)
    return f"{x:g}"


def gt(a) -> Bound:
    """Values > ``a``."""
    return Bound(lambda v: v > a, f"> {_fmt(a)}")


def ge(a) -> Bound:
    """Values >= ``a``."""
    return Bound(lambda v: v >= a, f">= {_fmt(a)}")


def interval(a, b, left="[", right="]") -> Bound:
    """Values in an interval; ``left`` and ``right`` are ``"["``/``"("`` and ``"]"``/``")"``."""
    lo = (lambda v: v >= a) if left == "[" else (lambda v: v > a)
    hi = (lambda v: v <= b) if right == "]" else (lambda v: v < b)
    return Bound(lambda v: lo(v) and hi(v), f"in {left}{_fmt(a)}, {_fmt(b)}{right}")


def abs_le(a) -> Bound:
    """Values with ``|value| <= a``."""
    return Bound(lambda v: abs(v) <= a, f"with |value| <= {_fmt(a)}")


def one_of(*choices) -> Bound:
    """One of the given choices (the strings of a ``str`` key)."""
    return Bound(lambda v: v in choices, "one of " + ", ".join(toml_repr(c) for c in choices))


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
        ``optfloat``: like ``float`` but optional: absent is ``None``.
    bound : Bound or None
        Range check and its text.
    unit : str
        Unit text ("" for dimensionless).
    doc : str
        One-line description.
    field : str or None
        Dataclass field it fills (default: ``name``).
    scale : float
        Factor applied when filling ``field`` (``kappa_kBT`` -> kBT).
    alias : bool
        True for an alternative spelling (``kappa_kBT``, ``time.steps``)
        that :func:`~energymin.scene.dump.scene_to_dict` never writes.
    derive : callable or None
        A default computed from the table's values parsed so far (keys
        earlier in the list): ``derive(values) -> value``. ``None``: the
        default is the dataclass field's (:meth:`TableSpec.default`).
    """

    name: str
    kind: str
    bound: Optional[Bound] = None
    unit: str = ""
    doc: str = ""
    field: Optional[str] = None
    scale: float = 1.0
    alias: bool = False
    derive: Optional[Callable[[dict], Any]] = None

    @property
    def target(self) -> str:
        """The dataclass field this key fills."""
        return self.field or self.name

    @property
    def allowed(self) -> str:
        """What is allowed, as error messages print it (``"a number in [0.1, 1e+06] (pN nm)"``)."""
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
        Table name, also the :class:`~energymin.scene.tables.Scene` field it fills.
    cls : type
        The frozen dataclass built from it; its field defaults are the
        table's defaults (:meth:`default`).
    keys : sequence of KeySpec
        Its keys, in checking order. Every field of ``cls`` is filled by a key.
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

    Raises
    ------
    TypeError
        If the keys and the dataclass disagree (a key filling no field, a
        field no key fills, an ``optfloat`` field whose default is not
        ``None``): a defect of the schema, found at import.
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

    def __post_init__(self):
        fields = {f.name: f for f in dataclasses.fields(self.cls)}
        targets = {spec.target for spec in self.keys}
        if targets - set(fields) or set(fields) - targets:
            raise TypeError(
                f"[{self.name}]: keys fill {sorted(targets)}, {self.cls.__name__} has {sorted(fields)}"
            )
        for spec in self.keys:
            default = fields[spec.target].default
            if spec.kind == "optfloat" and default not in (None, dataclasses.MISSING):
                raise TypeError(f"{self.name}.{spec.name}: an optfloat whose field default is {default!r}")

    def key(self, name: str) -> KeySpec:
        """The :class:`KeySpec` of key ``name``; ``KeyError`` if there is none."""
        for spec in self.keys:
            if spec.name == name:
                return spec
        raise KeyError(name)

    def default(self, name: str):
        """The default of key ``name`` when the file leaves it out.

        Parameters
        ----------
        name : str
            A key of this table.

        Returns
        -------
        object
            :data:`REQUIRED` for a key with no default (a dataclass field
            without one, or a member of an exactly-one group, which its group
            rule decides); the ``derive`` callable of a derived default; else
            the value: ``None`` for an ``optfloat``, the dataclass field's
            default otherwise.
        """
        spec = self.key(name)
        if any(name in group for group in self.exactly_one):
            return REQUIRED
        if spec.derive is not None:
            return spec.derive
        if spec.kind == "optfloat":
            return None
        default = next(f.default for f in dataclasses.fields(self.cls) if f.name == spec.target)
        return REQUIRED if default is dataclasses.MISSING else default
