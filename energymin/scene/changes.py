"""Change a scene: a new, validated :class:`Scene` from an old one.

:func:`with_changes` sets, removes or replaces dotted keys and tables
(``{"mesh.nodes": 400, "force": None}``) and validates the result like a
file; :func:`validate_scene` re-validates a scene built by hand. Both go
through the file's layout (:func:`~energymin.scene.dump.scene_to_dict`, then
:func:`~energymin.scene.parser.scene_from_dict`), so every check and every
error message is the parser's.
"""

import dataclasses
from typing import Any, Mapping, Optional

from energymin.scene.dump import scene_to_dict
from energymin.scene.errors import SceneError
from energymin.scene.parser import scene_from_dict
from energymin.scene.schema import TABLES
from energymin.scene.tables import Scene

__all__ = ["with_changes", "validate_scene"]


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
            if spec.derive is not None and f"{tname}.{spec.name}" not in allc:
                try:
                    if old[spec.target] == spec.derive(old):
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
