"""Scene files: parse and validate TOML scene descriptions (docs/scenes.md)."""

from energymin.scene.schema import (
    SCENE_RULES,
    TABLES,
    Curvature,
    Force,
    KeySpec,
    Linkers,
    Lipids,
    Membrane,
    Mesh,
    Noise,
    Pole,
    Pressure,
    Rule,
    Scene,
    SceneError,
    Solver,
    TableSpec,
    Time,
    describe,
    load_scene,
    scene_from_dict,
    scene_to_dict,
    validate_scene,
    with_changes,
)
from energymin.scene.schema import __all__  # noqa: F401
