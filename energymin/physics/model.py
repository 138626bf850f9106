"""From a scene to the energy terms it asks for.

:func:`build_terms` is the one place that maps scene tables to energy
terms.  A table that is absent is a term that is never built, so a scene
without linkers never evaluates a linker energy.
"""

import numpy

from energymin.physics import closed_forms
from energymin.physics.fields import CoatStep, UniformField
from energymin.physics.terms import bending, force, linkers, pressure, tension

__all__ = ["coat_of", "pressure_region", "build_terms", "core_length", "initial_phi"]


def coat_of(scene):
    """The spontaneous-curvature field of the scene, or None."""
    c = scene.curvature
    if c is None or c.value is None:
        return None  # no coat, or C set by the lipid kinetics
    return CoatStep(c.value, c.area, c.edge_width)


def pressure_region(scene):
    """The unit step sigma(a) of ``[pressure] area``, or None (no pressure, or the whole patch)."""
    pr = scene.pressure
    if pr is None:
        return None
    return pressure.region(pr.area, pr.edge_width, scene.membrane.area)


def initial_phi(scene):
    """The starting bound-fraction field: the scene's fixed phi, or the
    steady state at z = 0, 1 / (1 + zeta)."""
    lk = scene.linkers
    if lk.phi is not None:
        return UniformField(lk.phi)
    return UniformField(1.0 / (1.0 + lk.zeta))


def build_terms(scene, phi=None, pole_multiplier=0.0, pole_penalty_weight=0.0, coat=None, ring=None):
    """The energy terms of a scene, each a function of the profile.

    Parameters
    ----------
    scene : Scene
    phi : field or None
        Bound-linker fraction on the area coordinate (scenes with linkers).
    pole_multiplier, pole_penalty_weight : float
        Augmented-Lagrangian state of pole-height control: the multiplier
        (pN) and the weight of the quadratic penalty (pN/nm).
    coat : coat field or None
        Spontaneous curvature to use instead of the scene's.
    ring : field or None
        Frozen r^2 on the area coordinate for pressure on a region
        (``pressure.area``; :mod:`energymin.physics.terms.pressure`); None: the
        profile's own r^2 (evaluation, not minimisation).

    Returns
    -------
    dict of str -> callable
        Keys among "bending", "tension", "pressure", "force", "pole",
        "linkers", in that order.
    """
    m = scene.membrane
    terms = {
        "bending": bending.term(m.kappa, coat if coat is not None else coat_of(scene)),
        "tension": tension.term(m.tension),
    }
    if scene.pressure is not None:
        terms["pressure"] = pressure.term(scene.pressure.value, pressure_region(scene), ring)
    if scene.force is not None:
        terms["force"] = force.term(scene.force.value)
    if scene.pole is not None:
        terms["pole"] = force.pole_constraint_term(scene.pole.height, pole_multiplier, pole_penalty_weight)
    if scene.linkers is not None:
        lk = scene.linkers
        terms["linkers"] = linkers.term(lk.stiffness, lk.density, phi if phi is not None else initial_phi(scene))
    return terms


def core_length(scene):
    """Arclength from the pole over which the shape is expected to bend, nm.

    Used to grade the first node distribution; the solved profile then
    sets the distribution (:func:`energymin.solvers.grid.adapted`).
    """
    m = scene.membrane
    xi = closed_forms.bending_tension_length(m.kappa, m.tension)
    core = 3.0 * xi
    if scene.curvature is not None:
        core = max(core, 3.0 * numpy.sqrt(scene.curvature.area / numpy.pi))
    if scene.pole is not None:
        core = max(core, 1.2 * abs(scene.pole.height) + xi)
    return core
