"""energymin's discrete energy of a given polyline profile, term by term.

:func:`discrete_energy` evaluates a profile that energymin did not solve (a
file from another code, a BVP solution, a written run) with the terms of one
scene, on the profile's own segment angles and lengths: an independent path
from node coordinates to energy (docs/compare.md says exactly how).
"""

from __future__ import annotations

from typing import Mapping

import numpy

from energymin.physics import closed_forms
from energymin.physics import model
from energymin.physics.fields import CoatStep, MaterialField, ScaledCoat, UniformField
from energymin.physics.profile import angles_from_points, build_profile
from energymin.physics.units import KBT
from energymin.scene import Scene, load_scene, scene_from_dict

__all__ = ["discrete_energy", "energy_and_profile", "evaluation_nodes", "as_scene"]


def as_scene(scene):
    """A :class:`~energymin.scene.Scene` from a Scene, a scene dict or a scene file's path.

    None stays None (no scene: no energies).
    """
    if scene is None or isinstance(scene, Scene):
        return scene
    if isinstance(scene, Mapping):
        return scene_from_dict(scene)
    return load_scene(scene)


def evaluation_nodes(r, z):
    """The nodes energymin evaluates: pole on the axis, no repeated nodes.

    Parameters
    ----------
    r, z : (n,) float
        Nodes from the pole to the edge, nm.

    Returns
    -------
    idx : (m,) int
        Indices of the input nodes used, -1 for an added pole node.
    r, z : (m,) float
        The nodes evaluated, nm.
    notes : list of str
        What was changed (repeated nodes dropped, a pole node added).
    """
    r = numpy.asarray(r, float)
    z = numpy.asarray(z, float)
    notes = []
    idx = numpy.arange(r.size)
    seg = numpy.hypot(numpy.diff(r), numpy.diff(z))
    if numpy.any(seg <= 0):
        keep = numpy.concatenate([[True], seg > 0])
        notes.append(f"{int((~keep).sum())} repeated node(s) dropped")
        idx, r, z = idx[keep], r[keep], z[keep]
    if r[0] > 0:
        notes.append(f"pole node (0, z[0]) added: the profile starts at r = {r[0]:.3g} nm")
        idx = numpy.concatenate([[-1], idx])
        r = numpy.concatenate([[0.0], r])
        z = numpy.concatenate([[z[0]], z])
    return idx, r, z, notes


def _phi_field(scene, prof, phi_nodes):
    """The linker field on the area coordinate of ``prof``, and how it was chosen."""
    lk = scene.linkers
    if phi_nodes is not None:
        if hasattr(phi_nodes, "at"):
            return phi_nodes, "phi: given field"
        return _nodal_field(prof, phi_nodes), "phi: the profile's phi column on the area coordinate"
    if lk.phi is not None and scene.time is None:
        return UniformField(lk.phi), "phi: the scene's fixed phi"
    values = closed_forms.phi_eq(numpy.asarray(prof.z, float), lk.stiffness, lk.bond_length, lk.zeta, KBT, lk.bell)
    return _nodal_field(prof, values), "phi: the scene's steady state phi_eq(z) at the nodes"


def _nodal_field(prof, values):
    """A field on the area coordinate equal to ``values`` ((n,)) at the nodes.

    Nodes that share an area coordinate (a segment along the axis) keep the
    first value.
    """
    a = numpy.asarray(prof.a_node, float)
    first = numpy.concatenate([[True], numpy.diff(a) > 0])
    return MaterialField(a[first], numpy.asarray(values, float)[first])


def _coat(scene, prof, C_nodes):
    """The spontaneous-curvature field for ``scene``, and a note."""
    coat = model.coat_of(scene)
    if coat is not None or scene.curvature is None:
        return coat, None
    # Kinetics: C = g(a) sigma(a) on the coat, g = gamma [PS] from the run.
    if C_nodes is None:
        return None, "C: the scene's C follows the PS kinetics and the profile has no C column: C = 0"
    c = scene.curvature
    step = CoatStep(1.0, c.area, c.edge_width)
    sigma = numpy.asarray(step.at(prof.a_node), float)
    with numpy.errstate(divide="ignore", invalid="ignore"):
        g = numpy.where(sigma > 1e-300, numpy.asarray(C_nodes, float) / sigma, 0.0)
    g = numpy.nan_to_num(g)
    return ScaledCoat(step, _nodal_field(prof, g)), "C: the profile's C column (g = C / coat step)"


def energy_and_profile(scene, r, z, phi=None, C=None):
    """:func:`discrete_energy`, with the profile it was evaluated on and notes.

    Parameters
    ----------
    scene : Scene or None
        None: no terms (the energies are empty, the profile still built).
    r, z, phi, C
        As in :func:`discrete_energy`.

    Returns
    -------
    parts : dict
        Energy per term and "total", pN nm ({"total": 0.0} without a scene).
    profile : Profile
        The profile built from the evaluated nodes (:func:`evaluation_nodes`).
    notes : list of str
        What was done to the nodes and how phi and C were chosen.
    """
    idx, rr, zz, notes = evaluation_nodes(r, z)
    psi, lengths = angles_from_points(rr, zz)
    prof = build_profile(psi, lengths)
    if abs(zz[-1]) > 1e-9 * max(float(numpy.max(numpy.abs(zz))), float(rr[-1]), 1e-300):
        notes.append(f"edge at z = {zz[-1]:.4g} nm, not on the cortex plane: heights taken relative to the edge")

    def on_nodes(v):
        if v is None or hasattr(v, "at"):
            return v
        v = numpy.asarray(v, float)
        if v.shape != numpy.asarray(r).shape:
            raise ValueError(f"field has shape {v.shape}, the profile has {numpy.asarray(r).shape}")
        v = v[numpy.maximum(idx, 0)]
        return None if numpy.any(numpy.isnan(v)) else v

    terms = {}
    term_notes = []
    if scene is not None:
        coat, note = _coat(scene, prof, on_nodes(C))
        if note:
            term_notes.append(note)
        phi_field = None
        if scene.linkers is not None:
            phi_field, note = _phi_field(scene, prof, on_nodes(phi))
            term_notes.append(note)
        terms = model.build_terms(scene, phi=phi_field, coat=coat)
        terms.pop("pole", None)  # pole-height control: a constraint, not physical energy
    parts = {name: float(fn(prof)) for name, fn in terms.items()}
    parts["total"] = float(sum(parts.values()))
    return parts, prof, notes + term_notes


def discrete_energy(scene, r, z, phi=None, C=None):
    """energymin's discrete energy of a polyline profile, term by term.

    The polyline is evaluated as it is: its segment angles and lengths
    (:func:`~energymin.physics.profile.angles_from_points`) make the
    :class:`~energymin.physics.profile.Profile` (:func:`~energymin.physics.profile.build_profile`,
    edge on z = 0), and each physical term of the scene
    (:func:`energymin.physics.model.build_terms`: bending, tension, pressure,
    force, linkers; never the pole-height constraint) is evaluated on it.
    The segment lengths are the polyline's own, not rescaled to the scene's
    area, so a profile whose patch area differs from ``membrane.area`` is
    evaluated faithfully (report the area next to it).  A pole node
    (0, z[0]) is added when the profile does not start on the axis, and
    repeated nodes are dropped.

    Parameters
    ----------
    scene : Scene, scene dict, or path to a scene file
    r, z : (n,) float
        Nodes from the pole to the edge, nm.
    phi : (n,) float, field with ``at(a)``, or None
        Bound-linker fraction at the nodes (interpolated on the area
        coordinate).  None: the scene's fixed phi, else its steady state
        phi_eq(z) at the nodes.  Unused without linkers.
    C : (n,) float or None
        Spontaneous curvature at the nodes, 1/nm, used only when the scene's
        C follows the PS kinetics (``curvature.value`` unset); otherwise the
        scene's coat step is used.

    Returns
    -------
    dict
        Energy of each term ("bending", "tension", and "pressure", "force",
        "linkers" when the scene has them) and "total", pN nm.
    """
    scene = as_scene(scene)
    if scene is None:
        raise ValueError("discrete_energy needs a scene")
    parts, _, _ = energy_and_profile(scene, r, z, phi, C)
    return parts
