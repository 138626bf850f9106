"""Scene files: parse and validate TOML scene descriptions (docs/scenes.md).

A scene file describes one membrane problem: the membrane itself (always), the
discretisation and solver settings, and each optional energy term as its own
TOML table. A table that is absent from the file is a term that is not
modelled, and the corresponding :class:`Scene` field is ``None``.

Everything is checked before anything runs. Every problem raises
:class:`SceneError`, whose message names the file, the dotted key
(``membrane.kappa``) and what is allowed there.

Units follow :mod:`energymin.physics.units`: nm, pN, pN nm, s, pN/nm^2, pN/nm.

Kinetics: ``[time]`` makes the scene a time course (the membrane at
mechanical equilibrium at each step); ``[lipids]`` adds PS kinetics that set
C = gamma [PS] on the coat; ``[noise]`` adds seeded noise on the linker
fraction phi. In a kinetics scene ``linkers.phi`` is the initial value.

The modules, one idea each:

========  ==============================================================
errors    :class:`SceneError` and how offending values are shown
tables    the frozen dataclasses, one per TOML table, and :class:`Scene`;
          their field defaults are the file's defaults (the one place)
spec      the schema language: :class:`KeySpec`, :class:`TableSpec`,
          :class:`Rule`, bounds
schema    :data:`TABLES` and :data:`SCENE_RULES`: every key's unit, range
          and derived default, and the checks across keys and tables
parser    TOML or a dict -> :class:`Scene` (:func:`load_scene`,
          :func:`scene_from_dict`)
dump      :class:`Scene` -> dict (:func:`scene_to_dict`)
changes   :func:`with_changes`, :func:`validate_scene`
summary   :func:`describe`, the text ``energymin check`` prints
accuracy  the ``--accuracy`` presets
========  ==============================================================
"""

from energymin.scene.changes import validate_scene, with_changes
from energymin.scene.dump import scene_to_dict
from energymin.scene.errors import SceneError
from energymin.scene.parser import load_scene, scene_from_dict
from energymin.scene.schema import SCENE_RULES, TABLES
from energymin.scene.spec import KeySpec, Rule, TableSpec
from energymin.scene import tables
from energymin.scene.summary import describe
from energymin.scene.tables import (
    Curvature,
    Force,
    Linkers,
    Lipids,
    Membrane,
    Mesh,
    Noise,
    Pole,
    Pressure,
    Scene,
    Solver,
    Time,
)

__all__ = [
    "SceneError",
    *tables.__all__,  # Membrane, Mesh, ..., Noise, Scene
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
