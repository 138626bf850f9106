"""Write a scene back: :class:`Scene` -> a dict in the file's layout, defaults filled in.

This is the ``"scene"`` entry of ``summary.json`` and what sweeps and
checkpoints store; :func:`~energymin.scene.parser.scene_from_dict` reads it
back to an equal scene.
"""

from energymin.scene.schema import TABLES
from energymin.scene.tables import Scene

__all__ = ["scene_to_dict"]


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
