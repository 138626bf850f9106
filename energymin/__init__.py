"""energymin: axisymmetric membrane shapes by direct energy minimisation.

Quick start::

    import energymin
    scene = energymin.load_scene("examples/bud/bud.toml")
    eq = energymin.solve(scene)              # an Equilibrium: r, z, energy, converged
    print(eq.z_max, eq.converged)

The names below are loaded on first use (PEP 562), so ``import energymin`` and the
command line start without importing scipy or matplotlib. The layers, bottom to top:
physics, kinetics, scene, solvers, output, verify, app (docs/architecture.md).
"""

__version__ = "0.1.0"

# public name -> (module, attribute): loaded lazily, on first access (start-up time)
_PUBLIC = {
    "load_scene": ("energymin.scene", "load_scene"),
    "scene_from_dict": ("energymin.scene", "scene_from_dict"),
    "with_changes": ("energymin.scene", "with_changes"),
    "describe": ("energymin.scene", "describe"),
    "SceneError": ("energymin.scene", "SceneError"),
    "solve": ("energymin.solvers.equilibrium", "solve"),
    "check_gradient": ("energymin.solvers.minimizer", "check_gradient"),
    "simulate": ("energymin.app.simulate", "simulate"),
    "run_scene": ("energymin.app.run", "run_scene"),
    "run_kinetics": ("energymin.app.simulate", "run_kinetics"),
    "load_sweep": ("energymin.app.sweep", "load_sweep"),
    "run_sweep": ("energymin.app.sweep", "run_sweep"),
    "compare": ("energymin.verify.compare", "compare_runs"),
    "read_profile": ("energymin.verify.compare", "read_profile"),
    "solve_bvp": ("energymin.verify.bvp", "solve_scene"),
    "read_run": ("energymin.output.runs", "read_run"),
    "closed_forms": ("energymin.physics.closed_forms", None),
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name):
    try:
        module_name, attr = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'energymin' has no attribute {name!r}") from None
    import importlib  # lazy: the public face loads each layer on first use (start-up time)

    module = importlib.import_module(module_name)
    value = module if attr is None else getattr(module, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
