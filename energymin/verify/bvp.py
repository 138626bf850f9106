"""The axisymmetric shape equations as a boundary-value problem.

An independent check of the energy minimiser: the Euler-Lagrange equations
of energymin's own continuous functional (docs/model.md),

    E = int kappa (H - C(a))^2 dA + lambda0 (A - pi r_edge^2) - p V - F z_pole
        + int (1/2) rho k_lin phi(a) z^2 dA,

on a patch of fixed area A, C and phi carried by the area coordinate a, are
solved with :func:`scipy.integrate.solve_bvp`, starting from the
energy-minimised shape (:func:`energymin.solvers.equilibrium.solve`).

Formulation (derived in docs/cross-validation.md).  Arclength s from the pole,
total length S free.  States r, z, psi, a (a' = 2 pi r, a(S) = A is the area
constraint) and their costates g_r, g_z, g_psi, g_a of the Lagrangian

    Lg = 2 pi r [kappa (H - C(a))^2 + (1/2) k phi(a) z^2] + p pi r^2 sin psi,
    H  = -(psi' + sin psi / r) / 2,    k = rho k_lin,

with r' = cos psi, z' = sin psi, psi' = u.  Stationarity in u gives
g_psi = -2 pi r m, m = kappa (H - C) (the bending moment), so
H = C + m / kappa and u = -2 H - sin(psi)/r.  The costate equations are

    g_r'   = 2 pi [m^2/kappa + k phi z^2/2] + 2 pi m sin(psi)/r
             + 2 pi p r sin(psi) - 2 pi g_a
    g_z'   = 2 pi r k phi z                         (vertical force balance)
    g_psi' = -2 pi m cos(psi) + pi p r^2 cos(psi) + g_r sin(psi) - g_z cos(psi)
    g_a'   = 2 pi r [-2 m C'(a) + k phi'(a) z^2 / 2]  (tangential balance)

lambda = -g_a is the membrane tension of the shape equation (lambda' =
2 kappa (H - C) dC/ds - (k/2) z^2 dphi/ds) and -g_z the vertical force carried
across a parallel.  The system is autonomous and S is free, so the
Hamiltonian Ham = g_r cos psi + g_z sin psi + g_psi u + 2 pi r g_a - Lg is
zero along the solution.

Boundary conditions.  Edge (s = S): z = 0, psi = 0, a = A, and the edge
condition (``membrane.edge``).  ``edge="paper"`` (the seed's, energymin's
default): lambda(S) = lambda0, i.e. g_a(S) = -lambda0, the natural
condition of the same functional on a patch clamped at its edge radius
with the area free.  ``edge="frame"``: the natural condition of the free
edge radius, g_r = 2 pi lambda0 r; with Ham = 0 this is lambda(S) =
lambda0 + kappa c1(S)^2 / 4 (c1 = psi' the meridional curvature), the
paper's condition only where the edge is flat.  Pole: the equations are
singular at r = 0, so they are solved on [eps, S] and the conditions at eps
come from the series of the regular (or, with a point force, logarithmic)
solution: r = eps, a = pi eps^2, g_z = -F + pi eps^2 k phi z,
psi = -eps (C + m/kappa) - F eps / (4 pi kappa) with m = -g_psi/(2 pi eps)
(H = C + m/kappa - (F/(2 pi kappa)) ln(s/eps) near the pole), and Ham = 0.
Pole-height control adds z(0) = h and makes F an unknown parameter.

Everything is solved in scaled units (length ``ell``, energy ``kappa``).
:mod:`energymin.verify.bvp_run` is the ``energymin bvp`` command's run: the
energymin guess, this solve and the output folder.
"""

import time
from dataclasses import dataclass, field, replace

import numpy
from scipy.integrate import solve_bvp
from scipy.interpolate import CubicHermiteSpline

from energymin.physics.fields import MaterialField
from energymin.physics.model import pressure_region
from energymin.physics.profile import angles_from_points
from energymin.solvers.edge import EDGE_CONDITIONS  # "paper", "frame": the values of membrane.edge
from energymin.solvers.equilibrium import neck_radius, solve
from energymin.scene import scene_to_dict
from energymin.solvers import records

__all__ = ["BvpError", "BvpResult", "solve_scene", "energy_quadrature", "initial_guess", "check_static",
           "edge_condition", "with_edge", "EDGE_CONDITIONS", "EDGE_ALIASES", "POLE_OFFSET"]

TWO_PI = 2.0 * numpy.pi
#: Old spellings still accepted: "energymin" is "frame" (deprecated).
EDGE_ALIASES = {"energymin": "frame"}
#: Pole offset eps as a fraction of the length unit ell.
POLE_OFFSET = 1e-3
# Gauss-Legendre rule (4 points on [0, 1]) for the energy quadrature.
_GL_X, _GL_W = numpy.polynomial.legendre.leggauss(4)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


class BvpError(ValueError):
    """A scene the boundary-value solver cannot take (exit code 2)."""


def check_static(scene):
    """Raise :class:`BvpError` unless ``scene`` is a static scene the BVP models."""
    kinetic = [t for t in ("time", "lipids", "noise") if getattr(scene, t, None) is not None]
    if kinetic:
        raise BvpError(
            f"{scene.source}: [{'], ['.join(kinetic)}]: energymin bvp solves static scenes only "
            "(no [time], [lipids] or [noise] tables); use `energymin run` for kinetics"
        )
    if scene.curvature is not None and scene.curvature.value is None:
        raise BvpError(f"{scene.source}: curvature.value: a number is required (static scenes only)")


class _Model:
    """The scene in scaled units: lengths in ell, energies in kappa.

    Parameters
    ----------
    scene : Scene
    ell : float
        Length unit, nm.
    phi_a, phi_v : (m,) float or None
        Bound-linker fraction tabulated on the (dimensional) area coordinate.
    edge : str
        One of :data:`EDGE_CONDITIONS`.
    """

    def __init__(self, scene, ell, phi_a=None, phi_v=None, edge="frame"):
        m = scene.membrane
        self.scene = scene
        self.ell = float(ell)
        self.kappa = float(m.kappa)
        L2 = self.ell**2
        self.lam0 = m.tension * L2 / self.kappa
        self.area = m.area / L2
        self.p = 0.0 if scene.pressure is None else scene.pressure.value * self.ell**3 / self.kappa
        # Pressure on the inner area a < pressure.area only: the normal load p sigma(a) (docs/model.md).
        self.p_area = self.p_width = None
        step = pressure_region(scene)
        if step is not None and step.width is not None:  # (pressure.area >= membrane.area: sigma = 1)
            self.p_area, self.p_width = step.area / L2, step.width / L2
        self.force = 0.0 if scene.force is None else scene.force.value * self.ell / self.kappa
        self.pole = None if scene.pole is None else scene.pole.height / self.ell
        c = scene.curvature
        if c is None:
            self.c0 = 0.0
            self.c_area = 1.0
            self.c_width = 1.0
        else:
            self.c0 = c.value * self.ell
            self.c_area = c.area / L2
            self.c_width = c.edge_width / L2
        self.k = 0.0
        self._phi = None
        if scene.linkers is not None:
            lk = scene.linkers
            self.k = lk.density * lk.stiffness * self.ell**4 / self.kappa
            a = numpy.asarray(phi_a, float) / L2
            v = numpy.asarray(phi_v, float)
            # energymin's interpolant (monotone PCHIP slopes), with its derivative.
            slopes = MaterialField(a, v).slopes
            self._phi = CubicHermiteSpline(a, v, slopes)
            self._dphi = self._phi.derivative()
            self._phi_lo, self._phi_hi = a[0], a[-1]
        self.edge = edge_condition(edge)
        self.eps = POLE_OFFSET

    # Fields on the scaled area coordinate ----------------------------------
    def coat(self, a):
        """C and dC/da at scaled area coordinates a ((m,)) -> two (m,) arrays."""
        if self.c0 == 0.0:
            z = numpy.zeros_like(a)
            return z, z
        u = 2.0 * (a - self.c_area) / self.c_width
        sig = numpy.exp(-numpy.logaddexp(0.0, u))
        return self.c0 * sig, -2.0 * self.c0 * sig * (1.0 - sig) / self.c_width

    def p_step(self, a):
        """The pressure region's sigma and its first two a-derivatives at scaled a ((m,)) -> three (m,).

        sigma = 1 (derivatives 0) when the pressure acts on the whole patch.
        """
        if self.p_area is None:
            one = numpy.ones_like(a)
            return one, 0.0 * one, 0.0 * one
        w = self.p_width
        sig = numpy.exp(-numpy.logaddexp(0.0, 2.0 * (a - self.p_area) / w))
        d1 = -2.0 * sig * (1.0 - sig) / w
        d2 = -2.0 * d1 * (1.0 - 2.0 * sig) / w
        return sig, d1, d2

    def phi(self, a):
        """phi and dphi/da at scaled area coordinates a ((m,)) -> two (m,) arrays."""
        if self._phi is None:
            z = numpy.zeros_like(a)
            return z, z
        ac = numpy.clip(a, self._phi_lo, self._phi_hi)
        inside = (a >= self._phi_lo) & (a <= self._phi_hi)
        return self._phi(ac), numpy.where(inside, self._dphi(ac), 0.0)

    # The shape equations --------------------------------------------------
    def parts(self, y):
        """Moment m, mean curvature H, psi' and the fields from states y ((8, m))."""
        r, z, psi, a, gr, gz, gp, ga = y
        C, Ca = self.coat(a)
        phi, phia = self.phi(a)
        m = -gp / (TWO_PI * r)
        H = C + m
        u = -2.0 * H - numpy.sin(psi) / r
        return m, H, u, C, Ca, phi, phia

    def pressure_parts(self, y):
        """The pressure's Lagrangian density and its derivatives in r, z, psi, a: five (m,).

        Whole patch: p pi r^2 sin psi (-p V).  On a region, the slab closure
        p sigma(a) pi r^2 sin psi plus the ring term 2 pi r pi p sigma'(a) R z
        whose R(a) is frozen in the variation and equal to r^2 on the
        solution (dR/da = cos psi / pi): its Euler-Lagrange equations are
        those of the normal load p sigma(a) (docs/model.md).
        """
        r, z, psi, a = y[0], y[1], y[2], y[3]
        p = self.p
        sp, cp = numpy.sin(psi), numpy.cos(psi)
        sig, d1, d2 = self.p_step(a)
        R = r * r
        lag = p * sig * numpy.pi * R * sp + TWO_PI * numpy.pi * p * d1 * R * r * z
        d_r = TWO_PI * p * sig * r * sp + TWO_PI * numpy.pi * p * d1 * R * z
        d_z = TWO_PI * numpy.pi * p * d1 * R * r
        d_psi = p * sig * numpy.pi * R * cp
        d_a = p * d1 * numpy.pi * R * sp + TWO_PI * numpy.pi * p * r * z * (d2 * R + d1 * cp / numpy.pi)
        return lag, d_r, d_z, d_psi, d_a

    def rhs(self, y):
        """d y / d s for states y ((8, m)) -> (8, m)."""
        r, z, psi, a, gr, gz, gp, ga = y
        m, H, u, C, Ca, phi, phia = self.parts(y)
        sp, cp = numpy.sin(psi), numpy.cos(psi)
        k = self.k
        _, p_r, p_z, p_psi, p_a = self.pressure_parts(y)
        return numpy.vstack(
            [
                cp,
                sp,
                u,
                TWO_PI * r,
                TWO_PI * (m * m + 0.5 * k * phi * z * z) + TWO_PI * m * sp / r + p_r - TWO_PI * ga,
                TWO_PI * r * k * phi * z + p_z,
                -TWO_PI * m * cp + p_psi + gr * sp - gz * cp,
                TWO_PI * r * (-2.0 * m * Ca + 0.5 * k * phia * z * z) + p_a,
            ]
        )

    def hamiltonian(self, y):
        """The first integral Ham (zero on a solution), (m,), in kappa/ell."""
        r, z, psi, a, gr, gz, gp, ga = y
        m, H, u, C, Ca, phi, phia = self.parts(y)
        lag = TWO_PI * r * (m * m + 0.5 * self.k * phi * z * z) + self.pressure_parts(y)[0]
        return gr * numpy.cos(psi) + gz * numpy.sin(psi) + gp * u + TWO_PI * r * ga - lag

    def unpack(self, p):
        """Length S - eps and the pole force F (scaled) from the parameters."""
        return p[0], (p[1] if self.pole is not None else self.force)

    def fun(self, t, y, p):
        """solve_bvp's right-hand side on t in [0, 1], s = eps + t (S - eps)."""
        length, _ = self.unpack(p)
        return length * self.rhs(y)

    def pole_height(self, ya, p):
        """z at s = 0 from the state at s = eps (the series), scaled."""
        _, F = self.unpack(p)
        eps = self.eps
        return ya[1] - 0.5 * eps * ya[2] + F * eps**2 / (8.0 * numpy.pi)

    def bc(self, ya, yb, p):
        """Boundary residuals: 5 at the pole offset, 4 at the edge (+1 with pole control)."""
        _, F = self.unpack(p)
        eps = self.eps
        C0, _ = self.coat(numpy.array([ya[3]]))
        phi0, _ = self.phi(numpy.array([ya[3]]))
        res = [
            ya[0] - eps,
            ya[3] - numpy.pi * eps**2,
            ya[2] + eps * C0[0] - ya[6] / TWO_PI + F * eps / (2.0 * TWO_PI),
            ya[5] + F - numpy.pi * eps**2 * self.k * phi0[0] * ya[1],
            self.hamiltonian(ya[:, None])[0],
            yb[1],
            yb[2],
            yb[3] - self.area,
            yb[4] - TWO_PI * self.lam0 * yb[0] if self.edge == "frame" else yb[7] + self.lam0,
        ]
        if self.pole is not None:
            res.append(self.pole_height(ya, p) - self.pole)
        return numpy.array(res)


def edge_condition(edge):
    """The edge condition called ``edge`` ("energymin" is the old name of "frame")."""
    edge = EDGE_ALIASES.get(edge, edge)
    if edge not in EDGE_CONDITIONS:
        raise BvpError(f"edge condition {edge!r}: one of {', '.join(EDGE_CONDITIONS)}")
    return edge


def with_edge(scene, edge):
    """The scene with ``membrane.edge = edge`` (the same scene when it has that edge already)."""
    if scene.membrane.edge == edge:
        return scene
    return replace(scene, membrane=replace(scene.membrane, edge=edge))


def _length_unit(scene):
    """A length on which the shape bends, nm: the tether radius or the coat radius."""
    m = scene.membrane
    ell = numpy.sqrt(m.kappa / (4.0 * m.tension))
    if scene.curvature is not None:
        ell = min(ell, numpy.sqrt(scene.curvature.area / numpy.pi))
    return float(ell)


def _cumtrapz(y, x):
    return numpy.concatenate([[0.0], numpy.cumsum(0.5 * (y[1:] + y[:-1]) * numpy.diff(x))])


def initial_guess(model, eq, refine=4):
    """solve_bvp's starting mesh, states and parameters from an energymin solution.

    Parameters
    ----------
    model : _Model
    eq : Equilibrium
    refine : int
        Mesh points per energymin segment (the nodes and ``refine - 1``
        interpolated points between them), plus a geometric series of points
        from eps to the first node.

    Returns
    -------
    t : (m,) float
        Mesh on [0, 1].
    y : (8, m) float
        States (scaled).
    p : (1,) or (2,) float
        S - eps, and the pole force under pole-height control (scaled).
    """
    ell = model.ell
    pr = eq.profile
    s = numpy.asarray(pr.s) / ell
    r = numpy.asarray(pr.r) / ell
    z = numpy.asarray(pr.z) / ell
    psi = numpy.asarray(pr.psi_node)
    a = numpy.asarray(pr.a_node) / ell**2
    H = numpy.asarray(pr.H) * ell
    c1_edge = float(pr.c1[-1]) * ell
    eps = model.eps
    S = s[-1]
    # Mesh: a geometric series from eps to the first node, then each segment split.
    # (energymin nodes closer to the pole than 2 eps are left out).
    keep = numpy.flatnonzero(s > 2.0 * eps)
    s_in = s[keep]
    first = numpy.geomspace(eps, s_in[0], 12)[:-1]
    frac = numpy.arange(refine) / refine
    rest = (s_in[:-1, None] + numpy.diff(s_in)[:, None] * frac[None, :]).ravel()
    sm = numpy.concatenate([first, rest, [S]])
    # Interpolate the nodal data; near the pole r = s and a = pi s^2.
    near = sm < s[1]
    ri = numpy.interp(sm, s, r)
    ri[near] = sm[near]
    zi = numpy.interp(sm, s, z)
    psii = numpy.interp(sm, s, psi)
    ai = numpy.interp(sm, s, a)
    ai[near] = numpy.pi * sm[near] ** 2
    Hi = numpy.interp(sm, s, H)
    C, Ca = model.coat(ai)
    phi, phia = model.phi(ai)
    F = model.force
    if model.pole is not None:
        F = eq.pole_force * ell / model.kappa
    mi = Hi - C
    gp = -TWO_PI * ri * mi
    _, p_r, p_z, _, p_a = model.pressure_parts(numpy.vstack([ri, zi, psii, ai]))
    gz = -F + _cumtrapz(TWO_PI * ri * model.k * phi * zi + p_z, sm)
    # Tension: lambda(S) from the edge condition, integrated back with lambda'.
    lam_edge = model.lam0 + (0.25 * c1_edge**2 if model.edge == "frame" else 0.0)
    dlam = TWO_PI * ri * (2.0 * mi * Ca - 0.5 * model.k * phia * zi**2) - p_a
    lam = lam_edge - (_cumtrapz(dlam, sm)[-1] - _cumtrapz(dlam, sm))
    ga = -lam
    dgr = (
        TWO_PI * (mi**2 + 0.5 * model.k * phi * zi**2)
        + TWO_PI * mi * numpy.sin(psii) / ri
        + p_r
        - TWO_PI * ga
    )
    gr = _cumtrapz(dgr, sm)
    y = numpy.vstack([ri, zi, psii, ai, gr, gz, gp, ga])
    t = (sm - eps) / (S - eps)
    params = [S - eps] + ([F] if model.pole is not None else [])
    return t, y, numpy.array(params)


@dataclass
class BvpResult:
    """A solution of the shape equations and how it was found.

    Attributes
    ----------
    scene : Scene
    model : _Model
        The scaled problem.
    sol : object
        scipy's solve_bvp result (scaled units; t in [0, 1]).
    converged : bool
        ``sol.status == 0``.
    message : str
    s, r, z, psi, H, C : (m+1,) float
        Profile at the final mesh, pole row (s = 0) first, dimensional (nm, rad, 1/nm).
    phi : (m+1,) float or None
        Bound-linker fraction there (None without linkers).
    pole_height : float
        z at s = 0, nm.
    pole_force : float or None
        Force holding a prescribed pole height, pN (positive pulls toward +z).
    energy : dict
        Energy per modelled term and "total" by quadrature, pN nm.
    residual : float
        Largest relative collocation residual (``max(sol.rms_residuals)``).
    hamiltonian : float
        max |Ham| on the mesh relative to kappa/ell (zero on an exact solution).
    edge_tension : float
        lambda(S) = -g_a(S), pN/nm.
    wall_time_s, guess_wall_time_s : float
        BVP solve and energymin guess, s.
    guess : Equilibrium
        The energymin solution used as the initial guess.
    """

    scene: object
    model: object
    sol: object
    converged: bool
    message: str
    s: numpy.ndarray
    r: numpy.ndarray
    z: numpy.ndarray
    psi: numpy.ndarray
    H: numpy.ndarray
    C: numpy.ndarray
    phi: object
    pole_height: float
    pole_force: object
    energy: dict
    residual: float
    hamiltonian: float
    edge_tension: float
    wall_time_s: float
    guess_wall_time_s: float
    guess: object = field(repr=False, default=None)

    @property
    def mesh_nodes(self):
        """Nodes of the final collocation mesh."""
        return int(self.sol.x.size)

    @property
    def iterations(self):
        """Newton iterations of solve_bvp (its niter)."""
        return int(self.sol.niter)

    def dense(self, n=20001):
        """The profile sampled densely (the mesh and ``n`` uniform points), dimensional.

        Returns
        -------
        s, r, z, psi : (k,) float
            From s = eps to the edge, nm / rad.
        """
        m = self.model
        t = numpy.union1d(numpy.linspace(0.0, 1.0, n), self.sol.x)
        y = self.sol.sol(t)
        length, _ = m.unpack(self.sol.p)
        return (m.eps + t * length) * m.ell, y[0] * m.ell, y[1] * m.ell, y[2]

    @property
    def z_max(self):
        """Largest height, nm."""
        return float(max(numpy.max(self.dense()[2]), self.pole_height))

    @property
    def overhang(self):
        """True where the tangent passes the vertical (cos psi < 0 somewhere)."""
        return bool(numpy.any(numpy.cos(self.dense()[3]) < 0.0))

    @property
    def neck_radius(self):
        """Narrowest radius beyond the overhang (dense resampling), nm, or None."""
        _, r, z, _ = self.dense()
        keep = numpy.concatenate([[True], numpy.hypot(numpy.diff(r), numpy.diff(z)) > 0])
        psi_seg, _ = angles_from_points(r[keep], z[keep])
        return neck_radius(r[keep], psi_seg)

    def to_dict(self):
        """The numbers of this solution as plain Python values (:mod:`energymin.solvers.records`).

        Returns
        -------
        dict
            "converged", "message", "nodes" (profile rows), "mesh_nodes",
            "iterations", "wall_time_s", "guess_wall_time_s" (s), "energy"
            (pN nm per term and "total"), "area" (nm^2), "volume" (nm^3),
            "pole_height", "z_max", "edge_radius" (nm), "pole_force" (pN or
            None), "phi_pole", "overhang", "neck_radius" (nm or None),
            "residual", "hamiltonian", "edge_tension" (pN/nm),
            "edge_condition", "scene" (as :func:`energymin.scene.scene_to_dict`
            writes it); and "profile": the columns s, r, z (nm), psi (rad),
            H, C (1/nm), phi (None without linkers), lists from the pole to
            the edge, as the bvp command's profile.csv.
        """
        return records.plain({
            "converged": self.converged,
            "message": self.message,
            "nodes": self.r.size,
            "mesh_nodes": self.mesh_nodes,
            "iterations": self.iterations,
            "wall_time_s": self.wall_time_s,
            "guess_wall_time_s": self.guess_wall_time_s,
            "energy": {k: v for k, v in self.energy.items() if not k.startswith("_")},
            "area": self.energy["_area"],
            "volume": self.energy["_volume"],
            "pole_height": self.pole_height,
            "z_max": self.z_max,
            "edge_radius": self.r[-1],
            "pole_force": self.pole_force,
            "phi_pole": None if self.phi is None else self.phi[0],
            "overhang": self.overhang,
            "neck_radius": self.neck_radius,
            "residual": self.residual,
            "hamiltonian": self.hamiltonian,
            "edge_tension": self.edge_tension,
            "edge_condition": self.model.edge,
            "scene": scene_to_dict(self.scene),
            "profile": {**self._profile_columns(), "phi": self.phi},
        })

    def to_frame(self):
        """The profile as a pandas DataFrame: one row per mesh node plus the pole, pole first.

        Columns s, r, z (nm), psi (rad), H, C (1/nm), phi (NaN without
        linkers), as in the bvp command's profile.csv.  Needs the pandas
        extra (``pip install 'energymin[pandas]'``; ImportError naming it otherwise).
        """
        return records.data_frame(self._profile_columns())

    def _profile_columns(self):
        """The columns of profile.csv, name -> (m+1,) float, pole first (phi NaN without linkers)."""
        phi = self.phi if self.phi is not None else numpy.full(self.r.shape, numpy.nan)
        return {"s": self.s, "r": self.r, "z": self.z, "psi": self.psi, "H": self.H, "C": self.C, "phi": phi}


def energy_quadrature(model, sol):
    """Energy of a solution by Gauss-Legendre quadrature on its mesh, pN nm.

    Four Gauss points per mesh interval on solve_bvp's C1 interpolant, plus
    the disc s < eps from the pole series.

    Parameters
    ----------
    model : _Model
    sol : solve_bvp result

    Returns
    -------
    dict
        "bending", "tension", plus "pressure", "force", "linkers" where
        modelled, and "total", pN nm; also the area (nm^2) and volume (nm^3)
        under the keys "_area", "_volume".
    """
    x = sol.x
    h = numpy.diff(x)
    tq = (x[:-1, None] + h[:, None] * _GL_X[None, :]).ravel()
    wq = (h[:, None] * _GL_W[None, :]).ravel()
    y = sol.sol(tq)
    length, F = model.unpack(sol.p)
    w = wq * length  # ds weights, scaled
    r, z, psi = y[0], y[1], y[2]
    m, H, u, C, Ca, phi, phia = model.parts(y)
    ell, kappa, eps = model.ell, model.kappa, model.eps
    ya = sol.sol(numpy.array([0.0]))[:, 0]
    mu = -ya[6] / (TWO_PI * eps)
    b = F / TWO_PI
    disc_bending = TWO_PI * eps**2 * (0.5 * mu**2 + 0.5 * mu * b + 0.25 * b**2)
    bending = kappa * (numpy.sum(w * TWO_PI * r * m * m) + disc_bending)
    excess = numpy.sum(w * TWO_PI * r * 2.0 * numpy.sin(0.5 * psi) ** 2) * ell**2
    volume = -numpy.sum(w * numpy.pi * r * r * numpy.sin(psi)) * ell**3
    area = (numpy.sum(w * TWO_PI * r) + numpy.pi * eps**2) * ell**2
    sc = model.scene
    e = {"bending": float(bending), "tension": float(sc.membrane.tension * excess)}
    if sc.pressure is not None:
        if sc.pressure.area is None:
            e["pressure"] = float(-sc.pressure.value * volume)
        else:  # -p V_region, V_region = int sigma(a) 2 pi r z dr (docs/model.md)
            sig = model.p_step(y[3])[0]
            disc = model.p_step(numpy.array([ya[3]]))[0][0] * numpy.pi * eps**2 * ya[1]  # s < eps
            v_region = (numpy.sum(w * sig * TWO_PI * r * z * numpy.cos(psi)) + disc) * ell**3
            e["pressure"] = float(-sc.pressure.value * v_region)
    z0 = model.pole_height(ya, sol.p) * ell
    if sc.force is not None:
        e["force"] = float(-sc.force.value * z0)
    if sc.linkers is not None:
        disc = numpy.pi * eps**2 * 0.5 * model.k * phi[0] * ya[1] ** 2
        e["linkers"] = float(kappa * (numpy.sum(w * TWO_PI * r * 0.5 * model.k * phi * z * z) + disc))
    e["total"] = float(sum(e.values()))
    e["_area"] = float(area)
    e["_volume"] = float(volume)
    return e


def solve_scene(scene, tol=1e-6, max_nodes=100000, eq=None, edge=None, pole_offset=POLE_OFFSET,
                verbose=0):
    """Solve the shape equations of a static scene, from the energymin shape.

    Parameters
    ----------
    scene : Scene
        A static scene (no [time], [lipids], [noise]); ``mesh.nodes`` sets
        the resolution of the energymin guess.
    tol : float
        solve_bvp's relative residual tolerance (also its boundary tolerance).
    max_nodes : int
        Largest collocation mesh solve_bvp may build.
    eq : Equilibrium, optional
        An energymin solution to start from (solved here if None, with the
        same edge condition).  With linkers its phi(a) is the bound
        fraction the BVP uses.
    edge : str or None
        "paper" (lambda(S) = lambda0) or "frame" (natural condition of the
        fixed-area patch with a free edge radius); None: the scene's
        ``membrane.edge``.  "energymin" is accepted for "frame".
    pole_offset : float
        eps / ell, where the pole series hands over to the collocation.
    verbose : int
        Passed to solve_bvp.

    Returns
    -------
    BvpResult
    """
    check_static(scene)
    edge = edge_condition(scene.membrane.edge if edge is None else edge)
    if eq is None:
        t0 = time.perf_counter()
        eq = solve(with_edge(scene, edge))
        guess_time = time.perf_counter() - t0
    else:
        guess_time = eq.wall_time_s
    phi_a = phi_v = None
    if scene.linkers is not None:
        phi_a, phi_v = eq.profile.a_node, eq.phi
    model = _Model(scene, _length_unit(scene), phi_a, phi_v, edge)
    model.eps = float(pole_offset)
    t, y, p = initial_guess(model, eq)
    t1 = time.perf_counter()
    with numpy.errstate(all="ignore"):
        sol = solve_bvp(model.fun, model.bc, t, y, p, tol=tol, max_nodes=max_nodes, verbose=verbose)
    wall = time.perf_counter() - t1
    return _result(scene, model, sol, eq, wall, guess_time)


def _result(scene, model, sol, eq, wall, guess_time):
    ell, kappa = model.ell, model.kappa
    length, F = model.unpack(sol.p)
    y = sol.y
    m, H, u, C, Ca, phi, phia = model.parts(y)
    ya = y[:, 0]
    z0 = float(model.pole_height(ya, sol.p) * ell)
    s = numpy.concatenate([[0.0], (model.eps + sol.x * length) * ell])
    r = numpy.concatenate([[0.0], y[0] * ell])
    z = numpy.concatenate([[z0], y[1] * ell])
    psi = numpy.concatenate([[0.0], y[2]])
    Hd = numpy.concatenate([[H[0]], H]) / ell
    Cd = numpy.concatenate([[C[0]], C]) / ell
    phid = numpy.concatenate([[phi[0]], phi]) if scene.linkers is not None else None
    energy = energy_quadrature(model, sol)
    with numpy.errstate(all="ignore"):
        ham = float(numpy.max(numpy.abs(model.hamiltonian(y))))
    residual = float(numpy.max(sol.rms_residuals)) if sol.rms_residuals is not None else float("nan")
    return BvpResult(
        scene=scene,
        model=model,
        sol=sol,
        converged=bool(sol.status == 0) and bool(numpy.all(numpy.isfinite(y))),
        message=str(sol.message),
        s=s, r=r, z=z, psi=psi, H=Hd, C=Cd, phi=phid,
        pole_height=z0,
        pole_force=float(F * kappa / ell) if scene.pole is not None else None,
        energy=energy,
        residual=residual,
        hamiltonian=ham,
        edge_tension=float(-y[7, -1] * kappa / ell**2),
        wall_time_s=wall,
        guess_wall_time_s=float(guess_time),
        guess=eq,
    )
