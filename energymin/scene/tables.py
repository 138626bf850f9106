"""The validated scene: one frozen dataclass per TOML table, and :class:`Scene`.

Each dataclass is one table of the scene file (docs/scenes.md) and each
field one key, in the units of :mod:`energymin.physics.units` (nm, pN,
pN nm, s, pN/nm^2, pN/nm). **The field defaults are the scene file's
defaults**: the schema (:mod:`energymin.scene.schema`) reads them through
:meth:`~energymin.scene.spec.TableSpec.default` and states none itself, so a
``Membrane(kappa=370.0)`` built by hand and a file that gives only
``kappa`` hold the same values. A field without a default is a required key,
or one whose default is derived from other keys (``Curvature.edge_width``).
"""

from dataclasses import dataclass, field
from typing import Optional

from energymin.kinetics.lipids import PRESETS as _PS_PRESETS

__all__ = [
    "Membrane",
    "Mesh",
    "Force",
    "Pole",
    "Pressure",
    "Curvature",
    "Linkers",
    "Solver",
    "Time",
    "Lipids",
    "Noise",
    "Scene",
]


@dataclass(frozen=True)
class Membrane:
    """The membrane patch.

    Parameters
    ----------
    kappa : float
        Bending modulus, pN nm, in the convention W = kappa (H - C)^2 (no
        factor 1/2; twice the "standard" Helfrich modulus). The file may
        give it as ``kappa`` (pN nm) or ``kappa_kBT`` (units of k_BT =
        4.14 pN nm), exactly one of the two.
    tension : float
        Reservoir tension lambda0 at the patch edge, pN/nm.
    area : float
        Total membrane area of the patch, nm^2 (flat radius sqrt(area/pi)).
    edge : str
        Edge condition: ``"paper"`` (lambda(S) = lambda0, the seed's
        boundary-value condition) or ``"frame"`` (the edge radius is free
        and balances a frame tension lambda0: lambda(S) = lambda0 +
        kappa c1(S)^2 / 4).  docs/model.md.
    """

    kappa: float
    tension: float = 0.001
    area: float = 4.0e7
    edge: str = "paper"


@dataclass(frozen=True)
class Mesh:
    """Profile discretisation.

    Parameters
    ----------
    nodes : int
        Number of profile nodes from the pole to the edge, 20 to 5000.
    distribution : str
        Node placement: ``"adaptive"`` (refined where the shape bends) or
        ``"uniform"`` (uniform in arclength).
    """

    nodes: int = 200
    distribution: str = "adaptive"


@dataclass(frozen=True)
class Force:
    """Point force at the pole.

    Parameters
    ----------
    value : float
        Force, pN; positive pulls outward (toward +z). E = -F z_pole.
    """

    value: float


@dataclass(frozen=True)
class Pole:
    """Pole-height control: prescribe z_pole and report the holding force.

    Parameters
    ----------
    height : float
        Prescribed pole height z_pole, nm; nonzero (positive is outward).
    """

    height: float


@dataclass(frozen=True)
class Pressure:
    """Pressure difference across the membrane.

    Parameters
    ----------
    value : float
        Pressure p, pN/nm^2; positive pushes outward. On the whole patch
        E = -p V.
    area : float or None
        ``None`` (default): the pressure acts on the whole patch.  A number
        (nm^2): it acts on the inner membrane area only, a(s) < area in the
        material (area) coordinate, as the lab's solve_bvp code applies it
        on the coat: a normal load p sigma(a) with a smooth step sigma at
        the region's edge.  That load is not conservative (docs/model.md,
        "Pressure on part of the membrane"); area >= membrane.area is the
        whole patch.
    edge_width : float or None
        Width of the step at the region's edge in the area coordinate, nm^2
        (default area/20, the coat's default rule); only with ``area``.
    """

    value: float
    area: Optional[float] = None
    edge_width: Optional[float] = None


@dataclass(frozen=True)
class Curvature:
    """Spontaneous-curvature coat around the pole.

    Parameters
    ----------
    value : float or None
        Spontaneous curvature C on the coat, 1/nm, |C| <= 1; positive
        favours outward buds. Required without ``[lipids]``; ``None`` (and
        not allowed in the file) with ``[lipids]``, where C = gamma [PS] on
        the coat evolves in time.
    area : float
        Coat area a_coat, nm^2, carried by the material area coordinate;
        0 < area < membrane.area.
    edge_width : float
        Width of the smooth step at the coat edge, in the area coordinate,
        nm^2; 0 < edge_width < area (default area/20).
    """

    value: Optional[float]
    area: float
    edge_width: float


@dataclass(frozen=True)
class Linkers:
    """Membrane-cortex linkers: linear springs to the plane z = 0.

    Parameters
    ----------
    stiffness : float
        Spring constant k_lin of one linker, pN/nm.
    density : float
        Areal density rho of linker sites, 1/nm^2.
    bond_length : float
        Bell's-law bond length delta, nm (k_off = k_off0 exp(k_lin z delta / k_BT)).
    k_on : float
        Binding rate, 1/s.
    zeta : float
        k_off0 / k_on, dimensionless.
    phi : float or None
        Bound fraction. ``None``: solve to the linker steady state
        phi = phi_eq(z) consistent with the shape. A number in [0, 1]: in a
        static scene hold phi fixed and uniform; in a kinetics scene (with
        ``[time]``) the uniform initial value, which then evolves by Bell's
        law.
    bell : str
        The height in Bell's exponent: ``"signed"`` (the seed's k_lin z
        delta / k_BT: below the cortex a linker binds longer) or
        ``"absolute"`` (k_lin |z| delta / k_BT: stretched or compressed, it
        lets go faster).
    """

    stiffness: float
    density: float = 4.0e-4
    bond_length: float = 0.5
    k_on: float = 0.1
    zeta: float = 0.01
    phi: Optional[float] = None
    bell: str = "signed"


@dataclass(frozen=True)
class Solver:
    """L-BFGS settings.

    Parameters
    ----------
    gtol : float
        Convergence threshold on the scaled gradient, in (0, 1e-2].
    maxiter : int
        Iteration budget of one solve, 1 to 10**7: all coarse-to-fine stages,
        pole-height and linker loops together (a kinetics step is one solve).
    history : int
        Number of L-BFGS correction pairs kept, 3 to 200.
    method : str
        ``"lbfgs"`` (default), ``"trust-krylov"`` (trust-region Newton with
        autograd Hessian-vector products; measured slower, docs/accuracy.md),
        ``"newton"`` (modified Newton with the batched finite-difference
        Hessian) or ``"lbfgs-newton"`` (L-BFGS to a scaled gradient of 1e-2,
        then Newton).
    precondition : str
        ``"gauss-newton"`` (default), ``"hessian"`` (the finite-difference
        Hessian, made positive definite) or ``"diagonal"``.
    stage_gtol : float or None
        Scaled-gradient tolerance of the coarse-to-fine stages before the
        last, in (0, 1e-2]; None (default) or a value below ``gtol``: ``gtol``.
        Their answer only places the nodes of the next stage and starts its
        minimisation; the ``--accuracy`` presets loosen it (docs/accuracy.md,
        "Coarse stages").
    """

    gtol: float = 1e-6
    maxiter: int = 20000
    history: int = 40
    method: str = "lbfgs"
    precondition: str = "gauss-newton"
    stage_gtol: Optional[float] = None


@dataclass(frozen=True)
class Time:
    """Time stepping of a kinetics scene.

    The file gives ``duration`` and exactly one of ``step`` or ``steps``;
    both are stored, normalised so that ``steps * step == duration``:
    ``steps = max(1, round(duration / step))``, ``step = duration / steps``.

    Parameters
    ----------
    duration : float
        Length of the run, s, > 0.
    step : float
        Time step, s, 0 < step <= duration.
    steps : int
        Number of steps, >= 1.
    save_every : int
        Save the shape every this many steps (default max(1, steps // 50)).
    checkpoint_every : int
        Write a checkpoint every this many steps.
    max_halvings : int
        How many times a step whose minimisation fails is halved before the
        run gives up, 0 to 12.
    regrid_every : int
        Redistribute the nodes every this many steps.
    pinch_radius : float
        A neck narrower than this ends the run as a pinch-off, nm, > 0.
    relative_gtol : float
        Each step's equilibrium stops once the scaled gradient is below
        ``relative_gtol`` times its value at the warm start (or
        ``solver.gtol``, whichever is smaller; never below 1e-9), so that the
        solve's error shrinks with the step; in (0, 1].
    coupling : str
        ``"split"``: first-order operator splitting, the kinetics see the
        shape at the start of the step (one solve per step). ``"heun"``: a
        second-order predictor-corrector, the kinetics see the mean of the
        shapes at the start and (predicted) end of the step (two solves).
    runaway_steps : int
        A point force above the tether barrier whose pole linkers have let
        go and whose pole keeps rising over this many steps ends the run as
        a runaway (no steady state; exit code 1); 0 switches the check off.
    """

    duration: float
    step: Optional[float] = None
    steps: Optional[int] = None
    save_every: Optional[int] = None
    checkpoint_every: int = 10
    max_halvings: int = 5
    regrid_every: int = 10
    pinch_radius: float = 3.0
    relative_gtol: float = 1e-2
    coupling: str = "split"
    runaway_steps: int = 5


@dataclass(frozen=True)
class Lipids:
    """PS kinetics on the coat; sets C = gamma [PS] there.

    d[PS]/dt = k_scr/(K_m + [PS]) e^(alpha H) [PS] - k_P4 [PS] e^(beta H),
    with H the local mean curvature (1/nm). [PS] is in an arbitrary
    concentration unit ("conc"); the presets use [PS](0) = ps0 = 1. See
    :mod:`energymin.kinetics.lipids` for the calibration of the presets.

    Parameters
    ----------
    preset : str
        ``"wt"``, ``"fast"`` (constitutively active scramblase), ``"slow"``
        (Scott-syndrome-like defect) or ``"custom"``. The rate keys default to
        the preset's values; with ``"custom"`` k_scr, K_m, k_P4, gamma and ps0
        are required.
    k_scr : float
        Scramblase rate, conc/s, > 0.
    K_m : float
        Scramblase saturation constant, conc, > 0.
    k_P4 : float
        Flippase rate, 1/s, > 0.
    gamma : float
        Spontaneous curvature per concentration, 1/(nm conc), > 0.
    ps0 : float
        Initial [PS] on the coat, conc, > 0.
    alpha, beta : float
        Curvature feedback of the scramblase and flippase, nm; 0 = off.
    """

    preset: str = "wt"
    k_scr: float = _PS_PRESETS["wt"]["k_scr"]
    K_m: float = _PS_PRESETS["wt"]["K_m"]
    k_P4: float = _PS_PRESETS["wt"]["k_P4"]
    gamma: float = _PS_PRESETS["wt"]["gamma"]
    ps0: float = _PS_PRESETS["wt"]["ps0"]
    alpha: float = 0.0
    beta: float = 0.0


@dataclass(frozen=True)
class Noise:
    """Seeded noise on the linker bound fraction phi.

    Parameters
    ----------
    initial : float
        Standard deviation of a Gaussian fluctuation added to the initial phi
        (per node), >= 0.
    amplitude : float
        Spatio-temporal noise: standard deviation per sqrt(second) added to
        phi at each step (amplitude sqrt(dt) per node), 1/sqrt(s), >= 0.
    seed : int
        Seed of ``numpy.random.default_rng``, >= 0.
    """

    initial: float = 0.0
    amplitude: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class Scene:
    """A validated scene.

    Parameters
    ----------
    name : str
        Scene name (top-level ``name``; default the file stem, or
        ``"scene"`` for dicts).
    membrane : Membrane
        Always present.
    mesh : Mesh
        Discretisation (defaults when ``[mesh]`` is absent).
    force, pole, pressure, curvature, linkers : optional
        Each ``None`` when its table is absent: that term is not modelled.
    solver : Solver
        Solver settings (defaults when ``[solver]`` is absent).
    time, lipids, noise : optional
        The kinetics tables; ``None`` when absent (``time is None``: a static
        scene).
    source : str
        Where the scene came from (file path or ``"<dict>"``). Not part of
        equality, so a scene equals its own round trip through a dict.
    """

    name: str
    membrane: Membrane
    mesh: Mesh = field(default_factory=Mesh)
    force: Optional[Force] = None
    pole: Optional[Pole] = None
    pressure: Optional[Pressure] = None
    curvature: Optional[Curvature] = None
    linkers: Optional[Linkers] = None
    solver: Solver = field(default_factory=Solver)
    time: Optional[Time] = None
    lipids: Optional[Lipids] = None
    noise: Optional[Noise] = None
    source: str = field(default="<dict>", compare=False)
