"""energymin: axisymmetric membrane shapes by direct energy minimisation.

Quick start, from the repository root (docs/api.md lists every name)::

    import energymin
    scene = energymin.load_scene("examples/tether/tether.toml")  # a tether held at 3 um
    eq = energymin.solve(scene)                                  # its equilibrium
    f0 = energymin.closed_forms.tether_force(scene.membrane.kappa, scene.membrane.tension)
    print(eq.converged, eq.pole_force, f0)                       # converged; force, closed form (pN)

``eq.to_dict()`` gives its numbers as plain Python values, ``eq.to_frame()``
its profile as a pandas table (the pandas extra).  The names are loaded on
first use (PEP 562), so ``import energymin`` and the command line start
without scipy or matplotlib.  The layers, bottom to top: physics, kinetics,
scene, solvers, output, verify, app (docs/architecture.md).
"""

__version__ = "0.1.0"

# public name -> (module, attribute): loaded lazily, on first access (start-up time).
# docs/make_api.py writes docs/api.md from this table, in this order.
_PUBLIC = {
    # scenes
    "load_scene": ("energymin.scene", "load_scene"),
    "scene_from_dict": ("energymin.scene", "scene_from_dict"),
    "scene_to_dict": ("energymin.scene", "scene_to_dict"),
    "with_changes": ("energymin.scene", "with_changes"),
    "describe": ("energymin.scene", "describe"),
    "SceneError": ("energymin.scene", "SceneError"),
    # equilibria
    "solve": ("energymin.solvers.equilibrium", "solve"),
    "solve_bvp": ("energymin.verify.bvp", "solve_scene"),
    "check_gradient": ("energymin.solvers.minimizer", "check_gradient"),
    "check_hessian": ("energymin.solvers.hessian", "check_hessian"),
    # kinetics and sweeps
    "simulate": ("energymin.app.scripting", "simulate"),
    "sweep": ("energymin.app.scripting", "sweep"),
    "load_sweep": ("energymin.app.sweep", "load_sweep"),
    # output folders, as the command line writes and reads them
    "run_scene": ("energymin.app.run", "run_scene"),
    "run_kinetics": ("energymin.app.simulate", "run_kinetics"),
    "read_run": ("energymin.output.runs", "read_run"),
    "read_shapes": ("energymin.output.runs", "read_shapes"),
    "read_series": ("energymin.output.series", "read_series"),
    # comparing profiles
    "compare": ("energymin.verify.compare", "compare_runs"),
    "read_profile": ("energymin.verify.profile_files", "read_profile"),
    # results (each with to_dict() and to_frame())
    "Equilibrium": ("energymin.solvers.equilibrium", "Equilibrium"),
    "Run": ("energymin.app.simulate", "Run"),
    "BvpResult": ("energymin.verify.bvp", "BvpResult"),
    # figures of any result (an Equilibrium, a kinetics Run or a run folder)
    "plot_profile": ("energymin.output.plot", "plot_profile"),
    "plot_curvature": ("energymin.output.plot", "plot_curvature"),
    "profile_figure": ("energymin.output.plot", "profile_figure"),
    "timecourse_figure": ("energymin.output.plot", "timecourse_figure"),
    # closed forms of the model (a module)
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
