"""Which scene an output was made from: the scene dict's canonical form, its hash and
where two scenes differ.

A finished run folder keeps its scene in summary.json and a checkpoint keeps it with its
SHA-256 (:func:`scene_hash`); an output is continued or kept only for the same scene,
and a refusal names the keys that differ (:func:`scene_differences`;
:func:`finished_run` for a run folder).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Mapping

from energymin.output import folders
from energymin.output.formats import read_json, to_jsonable
from energymin.output.names import SUMMARY_FILE
from energymin.scene import scene_to_dict

__all__ = ["scene_hash", "scene_differences", "finished_run"]


def scene_hash(scene_dict):
    """SHA-256 (hex) of a scene dict's canonical JSON (sorted keys, no spaces)."""
    text = json.dumps(to_jsonable(scene_dict), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _canonical(obj):
    """``obj`` as plain JSON values (what a JSON write and read would give back)."""
    return json.loads(json.dumps(to_jsonable(obj), allow_nan=False))


def scene_differences(old: Mapping, new: Mapping, prefix: str = "") -> list[str]:
    """Where two scene dicts (:func:`energymin.scene.scene_to_dict`) differ.

    Returns
    -------
    list of str
        One ``"dotted.key: old -> new"`` per differing leaf (``absent`` for a missing
        key or table), sorted; empty when the scenes are the same.
    """
    old, new = _canonical(old), _canonical(new)
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, "absent"), new.get(key, "absent")
        dotted = f"{prefix}{key}"
        if isinstance(a, dict) and isinstance(b, dict):
            out.extend(scene_differences(a, b, dotted + "."))
        elif a != b:
            out.append(f"{dotted}: {json.dumps(a) if a != 'absent' else a} -> "
                       f"{json.dumps(b) if b != 'absent' else b}")
    return out

def finished_run(outdir, scene):
    """Whether ``outdir`` holds a finished energymin run of this very scene.

    False when it holds no energymin run; :class:`energymin.output.folders.OutputError`
    naming the keys when it holds a run of another scene.
    """
    outdir = Path(outdir)
    info = folders.folder_info(outdir)
    if info is None or info["family"] != "run" or not (outdir / SUMMARY_FILE).is_file():
        return False
    try:
        old = read_json(outdir / SUMMARY_FILE).get("scene")
    except (OSError, ValueError, AttributeError):
        old = None
    diff = scene_differences(old, scene_to_dict(scene)) if isinstance(old, dict) else ["scene unreadable"]
    if diff:
        raise folders.OutputError(outdir, "holds a finished run of a different scene (" + "; ".join(diff) + ")",
                                  "add --overwrite to replace it, or choose another folder")
    return True
