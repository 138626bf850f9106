"""The reference problems of the bench and the accuracy tables.

Each problem is a function returning a :class:`~energymin.scene.Scene` at a
given node count, plus the quantities measured on its equilibrium and what
they are compared with (a :class:`BenchProblem` in :data:`PROBLEMS`):

* :func:`tether` - a tether held at a pole height of 3000 nm
  (examples/tether/tether.toml). Tube radius (:func:`tube_radius`) against
  R0 = sqrt(kappa/(4 lambda)) and the holding force against
  f0 = 2 pi sqrt(kappa lambda).
* :func:`small_force` - the same membrane under a point force of 0.05 pN
  (F/f0 = 0.004, the linear regime). Pole height against the clamped-disc
  closed form :func:`energymin.physics.closed_forms.point_force_height_disc` at the
  solved edge radius.
* :func:`confined_force` - the small force on a membrane held by linkers
  that do not unbind; pole height against the confined closed form.
* :func:`bleb` - a pressure bleb with linkers at their steady state
  (examples/bleb/bleb.toml), and :func:`bud`, the coat bud of
  examples/bud/bud.toml. No closed form: pole height and total energy
  against a fine reference (:func:`energymin.verify.bench.reference_values`).
* :func:`sphere`, :func:`cylinder` - discretisation problems: the discrete
  bending energy of an exact shape (no minimisation) against its closed form.
"""

from dataclasses import dataclass, field

import numpy

from energymin.physics import closed_forms
from energymin.physics.profile import angles_from_points, build_profile
from energymin.scene import scene_from_dict

__all__ = [
    "tether",
    "bleb",
    "small_force",
    "confined_force",
    "bud",
    "sphere",
    "cylinder",
    "Evaluated",
    "tube_radius",
    "BenchProblem",
    "PROBLEMS",
    "DEFAULT_PROBLEMS",
    "as_problem",
    "SMALL_FORCE",
]

#: The tether membrane (examples/tether/tether.toml): about 90 kBT at 0.01 pN/nm.
TETHER_KAPPA = 370.26
TETHER_TENSION = 0.01
TETHER_AREA = 4.0e7
TETHER_HEIGHT = 3000.0
#: The small point force, pN (F/f0 = 0.004).
SMALL_FORCE = 0.05


def tether(nodes=200):
    """The tether of examples/tether/tether.toml at ``nodes`` nodes.

    kappa 370.26 pN nm, tension 0.01 pN/nm, area 4e7 nm^2, pole held at
    3000 nm. Closed forms: R0 = 96.21 nm, f0 = 12.09 pN.
    """
    return scene_from_dict(
        {
            "name": "tether",
            "membrane": {"kappa": TETHER_KAPPA, "tension": TETHER_TENSION, "area": TETHER_AREA},
            "mesh": {"nodes": int(nodes)},
            "pole": {"height": TETHER_HEIGHT},
        },
        source="energymin.verify.reference_problems.tether",
    )


def bleb(nodes=200):
    """The pressure bleb of examples/bleb/bleb.toml at ``nodes`` nodes.

    kappa 90 kBT, tension 0.001 pN/nm, area 4e6 nm^2, pressure 5e-5 pN/nm^2,
    linkers (k_lin 0.1 pN/nm, rho 1e-6 /nm^2, delta 0.5 nm, zeta 0.01) at
    their steady state; the frame edge condition, as in the example (under
    the seed's lambda(S) = lambda0 this layer does not hold the bleb).
    """
    return scene_from_dict(
        {
            "name": "bleb",
            "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e6, "edge": "frame"},
            "mesh": {"nodes": int(nodes)},
            "pressure": {"value": 5.0e-5},
            "linkers": {"stiffness": 0.1, "density": 1.0e-6, "bond_length": 0.5, "zeta": 0.01},
        },
        source="energymin.verify.reference_problems.bleb",
    )


def small_force(nodes=200):
    """A point force of 0.05 pN on the tether membrane, no linkers.

    kappa 370.26 pN nm, tension 0.01 pN/nm, area 4e7 nm^2 (flat radius
    3568 nm, 26 bending-tension lengths). F/f0 = 0.004: linear response.
    """
    return scene_from_dict(
        {
            "name": "small_force",
            "membrane": {"kappa": TETHER_KAPPA, "tension": TETHER_TENSION, "area": TETHER_AREA},
            "mesh": {"nodes": int(nodes)},
            "force": {"value": SMALL_FORCE},
        },
        source="energymin.verify.reference_problems.small_force",
    )


#: The linker confinement of :func:`confined_force`: k = rho phi k_lin with
#: bond length 0, so phi = 1/(1 + zeta) everywhere (the scene defaults rho
#: 4e-4 /nm^2, zeta 0.01; k_lin 0.1 pN/nm).
CONFINED_LINKERS = {"stiffness": 0.1, "bond_length": 0.0}


def confined_force(nodes=200):
    """The small force of :func:`small_force` on a membrane held by linkers.

    Bond length 0: the linkers do not unbind, phi = 1/(1 + zeta) uniformly,
    a uniform confinement k = rho phi k_lin = 3.96e-5 pN/nm^3 (confinement
    length (kappa/2k)^(1/4) = 55 nm). Closed form on an infinite membrane:
    :func:`energymin.physics.closed_forms.point_force_height_confined`.
    """
    return scene_from_dict(
        {
            "name": "confined_force",
            "membrane": {"kappa": TETHER_KAPPA, "tension": TETHER_TENSION, "area": TETHER_AREA},
            "mesh": {"nodes": int(nodes)},
            "force": {"value": SMALL_FORCE},
            "linkers": dict(CONFINED_LINKERS),
        },
        source="energymin.verify.reference_problems.confined_force",
    )


def bud(nodes=200):
    """The coat bud of examples/bud/bud.toml at ``nodes`` nodes.

    kappa 90 kBT, tension 0.001 pN/nm, area 4e7 nm^2, C = 0.013 1/nm on a
    coat of 50265 nm^2: a bud with an overhang and an open neck.
    """
    return scene_from_dict(
        {
            "name": "bud",
            "membrane": {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7},
            "mesh": {"nodes": int(nodes)},
            "curvature": {"value": 0.013, "area": 50265.0},
        },
        source="energymin.verify.reference_problems.bud",
    )


#: Radius of the sphere and cylinder of the discretisation problems, nm.
SHAPE_RADIUS = 100.0


class Evaluated:
    """What a discretisation-only problem returns in place of an Equilibrium.

    Attributes
    ----------
    energy : float
        The discrete energy of the exact shape, pN nm.
    converged : bool
        Always True (nothing is solved).
    iterations, evaluations : int
        0 and 1.
    """

    def __init__(self, energy):
        self.energy = float(energy)
        self.converged = True
        self.iterations = 0
        self.evaluations = 1
        self.scaled_gradient = 0.0
        self.message = "energy of the exact shape (no minimisation)"
        self.stages = []


def sphere(nodes=200):
    """A closed sphere of radius 100 nm sampled at ``nodes`` nodes uniform in
    the polar angle; its discrete bending energy against 4 pi kappa.

    Returns a callable that evaluates it (a discretisation problem: no
    minimisation).
    """

    def evaluate():
        t = numpy.linspace(0.0, numpy.pi, int(nodes))
        r, z = SHAPE_RADIUS * numpy.sin(t), SHAPE_RADIUS * numpy.cos(t)
        r[0] = r[-1] = 0.0
        psi, lengths = angles_from_points(r, z)
        p = build_profile(psi, lengths, closed=True, psi_end=-numpy.pi)
        return Evaluated(TETHER_KAPPA * numpy.sum(p.H**2 * p.cell_area))

    return evaluate


def cylinder(nodes=200):
    """A tube of radius 100 nm and length 1000 nm capped by a hemisphere,
    ``nodes`` nodes split evenly; the discrete bending energy of the tube
    nodes against kappa pi L / (2 R). Exact to rounding by construction
    (c1 = 0, c2 = 1/R on the tube): a check, not a convergence study.
    """

    def evaluate():
        n_cap = max(2, int(nodes) // 2)
        n_tube = max(2, int(nodes) - n_cap - 1)
        t = numpy.linspace(0.0, numpy.pi / 2, n_cap + 1)
        r_cap, z_cap = SHAPE_RADIUS * numpy.sin(t), SHAPE_RADIUS * numpy.cos(t)
        r_cap[-1] = SHAPE_RADIUS
        z_tube = -numpy.linspace(0.0, 1000.0, n_tube + 1)[1:]
        r = numpy.concatenate([r_cap, numpy.full(n_tube, SHAPE_RADIUS)])
        z = numpy.concatenate([z_cap, z_tube])
        psi, lengths = angles_from_points(r, z)
        p = build_profile(psi, lengths, psi_end=-numpy.pi / 2)
        tube = numpy.arange(n_cap + 1, p.r.size - 1)
        ev = Evaluated(TETHER_KAPPA * numpy.sum(p.H[tube] ** 2 * p.cell_area[tube]))
        ev.tube_length = float(numpy.sum(p.cell_length[tube]))
        return ev

    return evaluate


def tube_radius(eq):
    """Median radius of the straight part of a tether, nm.

    The straight part is where the node tangent is within 0.01 rad of
    vertical (|psi + pi/2| < 0.01); it excludes the bulge below the cap and
    the neck above the base, both of which decay over a few tube radii.
    examples/tether/tether.py uses it too. NaN when no node is that straight.
    """
    p = eq.profile
    straight = numpy.abs(numpy.asarray(p.psi_node) + 0.5 * numpy.pi) < 0.01
    if not numpy.any(straight):
        return float("nan")
    return float(numpy.median(numpy.asarray(p.r)[straight]))


def _tether_measure(eq):
    return {"tube_radius": tube_radius(eq), "pole_force": float(eq.pole_force)}


def _tether_exact(scene, eq):
    m = scene.membrane
    return {
        "tube_radius": float(closed_forms.tether_radius(m.kappa, m.tension)),
        "pole_force": float(closed_forms.tether_force(m.kappa, m.tension)),
    }


def _small_force_measure(eq):
    return {"pole_height": eq.pole_height}


def _small_force_exact(scene, eq):
    m = scene.membrane
    r_edge = float(eq.profile.r[-1])
    return {"pole_height": closed_forms.point_force_height_disc(scene.force.value, m.kappa, m.tension, r_edge)}


def _confined_exact(scene, eq):
    m, lk = scene.membrane, scene.linkers
    k = lk.density * lk.stiffness / (1.0 + lk.zeta)
    return {"pole_height": float(closed_forms.point_force_height_confined(scene.force.value, m.kappa, m.tension, k))}


def _energy_measure(ev):
    return {"energy": ev.energy}


def _sphere_exact(scene, ev):
    return {"energy": float(closed_forms.sphere_bending_energy(TETHER_KAPPA))}


def _cylinder_exact(scene, ev):
    return {"energy": float(closed_forms.cylinder_bending_energy(TETHER_KAPPA, SHAPE_RADIUS, ev.tube_length))}


def _bleb_measure(eq):
    return {"pole_height": eq.pole_height, "energy": float(eq.energy["total"])}


@dataclass(frozen=True)
class BenchProblem:
    """A reference problem: its scene, what is measured and against what.

    Attributes
    ----------
    name : str
    scene : callable
        ``scene(nodes) -> Scene``.
    measure : callable
        ``measure(eq) -> dict`` of the measured quantities.
    exact : callable or None
        ``exact(scene, eq) -> dict`` of closed-form values with the same
        keys; None: the reference is a fine solution (:func:`reference_values`).
    labels : dict
        Quantity -> "label (unit)" for the table.
    reference_kind : str
        How the reference is obtained, for the table (closed-form problems).
    solves : bool
        False for a discretisation problem: ``scene(nodes)`` then returns a
        callable that evaluates the discrete energy of an exact shape
        (an :class:`Evaluated`), and solver settings do not apply.
    """

    name: str
    scene: object
    measure: object
    exact: object = None
    labels: dict = field(default_factory=dict)
    reference_kind: str = ""
    solves: bool = True


PROBLEMS = {
    "tether": BenchProblem(
        "tether",
        tether,
        _tether_measure,
        _tether_exact,
        {"tube_radius": "tube radius (nm)", "pole_force": "pole force (pN)"},
        "closed form: R0 = sqrt(kappa/(4 lambda)), f0 = 2 pi sqrt(kappa lambda)",
    ),
    "bleb": BenchProblem(
        "bleb",
        bleb,
        _bleb_measure,
        None,
        {"pole_height": "pole height (nm)", "energy": "total energy (pN nm)"},
    ),
    "small_force": BenchProblem(
        "small_force",
        small_force,
        _small_force_measure,
        _small_force_exact,
        {"pole_height": "pole height (nm)"},
        "closed form: linear clamped disc (closed_forms.point_force_height_disc) at the solved edge radius",
    ),
    "confined_force": BenchProblem(
        "confined_force",
        confined_force,
        _small_force_measure,
        _confined_exact,
        {"pole_height": "pole height (nm)"},
        "closed form: linear response of an infinite confined membrane (closed_forms.point_force_height_confined)",
    ),
    "bud": BenchProblem(
        "bud",
        bud,
        _bleb_measure,
        None,
        {"pole_height": "pole height (nm)", "energy": "total energy (pN nm)"},
    ),
    "sphere": BenchProblem(
        "sphere",
        sphere,
        _energy_measure,
        _sphere_exact,
        {"energy": "bending energy (pN nm)"},
        "closed form: 4 pi kappa",
        solves=False,
    ),
    "cylinder": BenchProblem(
        "cylinder",
        cylinder,
        _energy_measure,
        _cylinder_exact,
        {"energy": "tube bending energy (pN nm)"},
        "closed form: kappa pi L / (2 R)",
        solves=False,
    ),
}

#: Problems run by default (all of them).
DEFAULT_PROBLEMS = tuple(PROBLEMS)


def as_problem(p):
    """The :class:`BenchProblem` called ``p`` in :data:`PROBLEMS` (a BenchProblem is returned as it is).

    Raises
    ------
    ValueError
        ``p`` names no problem (the message lists the known ones).
    """
    if isinstance(p, BenchProblem):
        return p
    try:
        return PROBLEMS[p]
    except KeyError:
        raise ValueError(f"unknown bench problem {p!r}; known: {', '.join(PROBLEMS)}") from None
