"""The equilibrium on one node distribution, and the linker steady state.

A scene with ``[linkers]`` and no kinetics is solved to its steady state:
the shape is minimised at a given bound fraction phi(a)
(:func:`energymin.solvers.mechanics.solve_shape`), phi is set to phi_eq(z)
of that shape on the material coordinate, and so on until phi stops
changing: a fixed-point iteration with Anderson acceleration
(:class:`energymin.solvers.fixedpoint.Anderson`), whose count is reported.
Without linkers, or with phi given (the kinetics, ``linkers.phi``), one
shape solve is the whole of it.  :func:`solve_on_grid` does either.
"""

from dataclasses import dataclass

import numpy

from energymin.physics import closed_forms
from energymin.physics import model
from energymin.physics.fields import MaterialField
from energymin.physics.units import KBT
from energymin.solvers.fixedpoint import Anderson
from energymin.solvers.mechanics import MAX_OUTER, Tally, solve_shape

__all__ = ["GridSolution", "solve_on_grid", "phi_steady", "PHI_TOL", "COARSE_PHI_TOL", "LINKER_STALL"]

#: Fixed-point tolerance on phi (max change at the nodes between iterations).
PHI_TOL = 1e-5
#: The same on the coarse stages, which only prepare a starting point.
COARSE_PHI_TOL = 1e-4
#: The linker fixed point stops when its change has not halved for this many
#: iterations (a converging one halves every 1 to 3; measured on a 30 pN
#: force held by soft-binding linkers it wandered between 0.005 and 0.3 for
#: 60 iterations of 1 to 3 s each).
LINKER_STALL = 15


@dataclass(frozen=True)
class GridSolution:
    """The equilibrium on one node distribution (:func:`solve_on_grid`).

    Attributes
    ----------
    problem : Problem
        The last problem minimised (its terms hold the last phi and
        pole multiplier).
    minimum : Minimum
        Its minimum: the segment angles and the minimiser's verdict.
    multiplier : float
        Holding force of pole-height control after the last update, pN
        (0 without ``[pole]``).
    phi : field or None
        The bound fraction the last shape was solved at (None without
        linkers).
    loops_met : bool
        Every loop around the minimiser met its tolerance: the pole height,
        the edge area, a region pressure's ring and, for the steady state,
        the change of phi (then also the minimiser's own).  Not the
        minimiser's verdict alone (``minimum.converged``).
    """

    problem: object
    minimum: object
    multiplier: float
    phi: object
    loops_met: bool


def phi_steady(scene, profile):
    """phi_eq(z) of the scene's linkers at the profile's nodes, (n+1,)."""
    lk = scene.linkers
    return closed_forms.phi_eq(profile.z, lk.stiffness, lk.bond_length, lk.zeta, KBT, lk.bell)


def solve_on_grid(scene, dt, x, *, tally=None, phi=None, phi_start=None, coat=None, multiplier=0.0,
                  phi_tol=PHI_TOL):
    """Equilibrium on one node distribution, warm-started from ``x``.

    With linkers and no ``phi`` given (and no fixed phi in the scene), the
    linker steady state is found by fixed-point iteration.

    Parameters
    ----------
    scene : Scene
    dt : (n,) float
        Node distribution.
    x : (n,) float
        Starting segment angles.
    tally : Tally, optional
        What the solve has spent so far (updated in place); default a fresh one.
    phi : field or None
        A given bound fraction (held fixed), e.g. from the kinetics.
    phi_start : field or None
        Where the linker fixed point starts (e.g. the previous stage's
        steady state); default: phi_eq at z = 0.
    coat : coat field or None
        Spontaneous curvature to use instead of the scene's (e.g. C following
        [PS] in the kinetics).
    multiplier : float
        Starting holding force for pole-height control, pN.
    phi_tol : float
        Tolerance of the linker fixed point.

    Returns
    -------
    GridSolution
    """
    tally = tally if tally is not None else Tally()
    steady = scene.linkers is not None and phi is None and scene.linkers.phi is None
    if scene.linkers is not None and phi is None:
        phi = phi_start if phi_start is not None else model.initial_phi(scene)
    if not steady:
        prob, m, multiplier, shape_met = solve_shape(scene, dt, x, phi, multiplier, tally, coat)
        return GridSolution(prob, m, multiplier, phi, shape_met)
    loops_met = False
    tally.linker_iterations = 0
    tally.linker_stall = None
    best, best_k = numpy.inf, 0
    mixer = Anderson(memory=5)
    for k in range(MAX_OUTER):
        prob, m, multiplier, shape_met = solve_shape(scene, dt, x, phi, multiplier, tally, coat)
        x = m.x
        if tally.edge is not None and tally.edge.exhausted:
            break
        p = prob.profile(x)
        old = phi.at(p.a_node)
        target = phi_steady(scene, p)
        change = float(numpy.max(numpy.abs(target - old)))
        tally.linker_iterations = k + 1
        if change <= phi_tol:
            loops_met = shape_met and m.converged
            break
        if tally.spent(scene.solver.maxiter):
            break
        if change < 0.5 * best:
            best, best_k = change, k
        elif k - best_k >= LINKER_STALL:
            tally.linker_stall = (k + 1, change, best)
            break
        phi = MaterialField(p.a_node, mixer.update(old, target))
    return GridSolution(prob, m, multiplier, phi, loops_met)

