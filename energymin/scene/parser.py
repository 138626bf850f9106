"""Read a scene: TOML (or a dict in the file's layout) -> a validated :class:`Scene`.

Everything is checked before anything runs, in a fixed order (unknown
top-level entries, ``name``, each table of :data:`~energymin.scene.schema.TABLES`
in order, then :data:`~energymin.scene.schema.SCENE_RULES`), and the first
problem raises :class:`~energymin.scene.errors.SceneError` naming the file,
the dotted key and what is allowed there. A key left out takes its default
(:meth:`TableSpec.default <energymin.scene.spec.TableSpec.default>`).
"""

import math
import numbers
import os
from pathlib import Path
from typing import Mapping

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from energymin.scene.errors import SceneError, type_name
from energymin.scene.schema import SCENE_RULES, TABLES
from energymin.scene.spec import REQUIRED, KeySpec, Rule, TableSpec
from energymin.scene.tables import Scene

__all__ = ["scene_from_dict", "load_scene"]

_TOP_KEYS = ("name",)
_NAME_ALLOWED = "a non-empty string"


def _coerce(spec: KeySpec, raw, source: str, dotted: str):
    """Type-check and range-check one value; return it converted."""
    kind = spec.kind
    if kind == "optfloat" and raw is None:
        return None
    if kind in ("float", "optfloat"):
        if isinstance(raw, bool) or not isinstance(raw, numbers.Real):
            raise SceneError(source, dotted, spec.allowed, f"{type_name(raw)} is not a number", raw)
        try:
            val = float(raw)
        except (OverflowError, ValueError):
            raise SceneError(source, dotted, spec.allowed, "not a finite number", raw) from None
        if not math.isfinite(val):
            raise SceneError(source, dotted, spec.allowed, "not a finite number", raw)
    elif kind == "int":
        if isinstance(raw, bool) or not isinstance(raw, numbers.Integral):
            raise SceneError(source, dotted, spec.allowed, f"{type_name(raw)} is not an integer", raw)
        val = int(raw)
    elif kind == "str":
        if not isinstance(raw, str):
            raise SceneError(source, dotted, spec.allowed, f"{type_name(raw)} is not a string", raw)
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
        elif spec.derive is not None:
            values[spec.target] = spec.derive(values)
        else:
            default = tspec.default(spec.name)
            if default is REQUIRED:
                raise SceneError(source, dotted, spec.allowed, "missing (required)")
            values[spec.target] = default
    for rule in tspec.rules:
        _apply_rule(rule, values, source)
    if tspec.finish is not None:
        values = tspec.finish(values)
    return values


def _apply_rule(rule: Rule, values, source: str):
    """Raise the rule's :class:`SceneError` unless ``rule.ok(values)``."""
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
        raise SceneError(source, None, "a table of scene tables", f"{type_name(d)} given")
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
                source, tname, f"a table [{tname}]", f"{type_name(raw)} is not a table", raw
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
