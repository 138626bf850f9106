"""What a scene models, in words: the text ``energymin check`` prints.

:func:`describe` lists every modelled energy term with its parameters
(defaults filled, with units) and the scales they set. The tether radius and
force, the bending-tension length and the unstretched linker fraction come
from :mod:`energymin.physics.closed_forms`, the PS time scales from
:mod:`energymin.kinetics.lipids`, so the summary states what the solver and
the tests use, not a second copy of it.
"""

import math

from energymin.kinetics import lipids as _lip
from energymin.physics.closed_forms import bending_tension_length, phi_eq, tether_force, tether_radius
from energymin.physics.units import KBT
from energymin.scene.tables import Scene

__all__ = ["describe"]


def _g(x, digits=4) -> str:
    """A number to ``digits`` significant figures (``%g``)."""
    return f"{x:.{digits}g}"


def describe(scene: Scene) -> str:
    """A human-readable, multi-line summary of what the scene models.

    Lists every modelled energy term with its parameters (defaults filled,
    with units), derived scales (kappa in kBT, flat patch radius, tether
    radius and force, bending-tension length, linker confinement), and the
    mesh and solver settings. Terms that are not modelled are not listed.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    str
    """
    m = scene.membrane
    kappa, lam = m.kappa, m.tension
    lines = [f'scene "{scene.name}" ({scene.source})', "energy terms modelled:"]

    def term(label, text):
        lines.append(f"  {label:<22}{text}")

    term(
        "bending",
        f"kappa = {_g(kappa)} pN nm ({_g(kappa / KBT)} kBT), W = kappa (H - C)^2; "
        "Gaussian term constant (Gauss-Bonnet), omitted",
    )
    term(
        "tension reservoir",
        f"lambda0 = {_g(lam)} pN/nm at the edge, E = lambda0 (A - pi r_edge^2); "
        f"patch area {_g(m.area)} nm^2",
    )
    if m.edge == "paper":
        term("edge condition", "paper: lambda(S) = lambda0 (the seed's BVP; edge radius found for membrane.area)")
    else:
        term("edge condition", "frame: the free edge balances a frame tension lambda0, "
             "lambda(S) = lambda0 + kappa c1(S)^2/4")
    f0 = tether_force(kappa, lam)
    if scene.pressure is not None:
        pr = scene.pressure
        if pr.area is None or pr.area >= m.area:
            where = "on the whole patch" + ("" if pr.area is None else
                                            f" (pressure.area {_g(pr.area)} >= membrane.area)")
            term("pressure", f"p = {_g(pr.value)} pN/nm^2 (outward positive) {where}, E = -p V")
        else:
            term(
                "pressure",
                f"p = {_g(pr.value)} pN/nm^2 (outward positive) on the inner area a < {_g(pr.area)} nm^2 only "
                f"(flat radius {_g(math.sqrt(pr.area / math.pi))} nm), step width {_g(pr.edge_width)} nm^2",
            )
            term(
                "",
                "a normal load p sigma(a), not conservative: solved as a fixed point of a frozen ring force "
                "at the region's edge (docs/model.md); reported energy -p V_region",
            )
    if scene.force is not None:
        F = scene.force.value
        term(
            "point force",
            f"F = {_g(F)} pN at the pole (outward positive), E = -F z_pole; F/f0 = {_g(F / f0, 3)}",
        )
    if scene.pole is not None:
        term(
            "pole-height control",
            f"z_pole = {_g(scene.pole.height)} nm prescribed; the holding force is reported",
        )
    if scene.curvature is not None:
        c = scene.curvature
        if c.value is None:
            inv = ""
            ctext = "C = gamma [PS] (PS kinetics, below)"
        else:
            inv = f"1/|C| = {_g(1 / abs(c.value))} nm; " if c.value != 0 else ""
            ctext = f"C = {_g(c.value)} 1/nm"
        term(
            "spontaneous curvature",
            f"{ctext} on a coat of area {_g(c.area)} nm^2, "
            f"edge width {_g(c.edge_width)} nm^2",
        )
        term(
            "",
            f"{inv}coat flat radius {_g(math.sqrt(c.area / math.pi))} nm, "
            f"closed-bud radius sqrt(a/4pi) = {_g(math.sqrt(c.area / (4 * math.pi)))} nm",
        )
    if scene.linkers is not None:
        lk = scene.linkers
        kinetic = scene.time is not None
        if lk.phi is None:
            mode = "steady state phi = phi_eq(z)"
            if kinetic:
                mode = "Bell kinetics from the unstretched steady state phi_eq(0) = 1/(1 + zeta)"
            phi0 = float(phi_eq(0.0, lk.stiffness, lk.bond_length, lk.zeta, KBT, lk.bell))
            phitext = f"phi_eq(0) = 1/(1+zeta) = {_g(phi0)}"
        else:
            if kinetic:
                mode = f"Bell kinetics from initial uniform phi = {_g(lk.phi)}"
            else:
                mode = f"fixed uniform phi = {_g(lk.phi)}"
            phi0 = lk.phi
            phitext = f"phi = {_g(phi0)}"
        term(
            "linkers",
            f"{mode}; k_lin = {_g(lk.stiffness)} pN/nm, rho = {_g(lk.density)} 1/nm^2, "
            f"delta = {_g(lk.bond_length)} nm, k_on = {_g(lk.k_on)} 1/s, zeta = {_g(lk.zeta)}",
        )
        term(
            "",
            "Bell's law k_off = k_off0 exp(k_lin z delta / kBT), z signed (below the cortex binds longer)"
            if lk.bell == "signed" else
            "Bell's law k_off = k_off0 exp(k_lin |z| delta / kBT) (stretched or compressed alike)",
        )
        k = lk.density * lk.stiffness * phi0
        extra = f"confinement rho k_lin phi = {_g(k)} pN/nm^3 ({phitext})"
        if k > 0:
            extra += f", length (kappa/(2k))^(1/4) = {_g((kappa / (2 * k)) ** 0.25)} nm"
        term("", extra)
        if lk.bond_length > 0:
            term(
                "",
                f"Bell force scale kBT/delta = {_g(KBT / lk.bond_length)} pN per linker "
                f"(height kBT/(k_lin delta) = {_g(KBT / (lk.stiffness * lk.bond_length))} nm)",
            )
        else:
            term("", "bond_length = 0: k_off does not depend on the force")
        if kinetic:
            term(
                "",
                f"k_off0 = zeta k_on = {_g(lk.zeta * lk.k_on)} 1/s; relaxation time "
                f"1/(k_on + k_off0) = {_g(1 / (lk.k_on * (1 + lk.zeta)))} s at z = 0",
            )
    if scene.lipids is not None:

        lp = scene.lipids
        rates = _lip.params(lp)
        label = "custom rates" if lp.preset == "custom" else f'preset "{lp.preset}"'
        term(
            "PS kinetics",
            f"{label}: k_scr = {_g(lp.k_scr)} conc/s, K_m = {_g(lp.K_m)} conc, "
            f"k_P4 = {_g(lp.k_P4)} 1/s, gamma = {_g(lp.gamma)} 1/(nm conc), ps0 = {_g(lp.ps0)} conc",
        )
        term(
            "",
            "d[PS]/dt = k_scr e^(alpha H) [PS]/(K_m + [PS]) - k_P4 e^(beta H) [PS], "
            "C = gamma [PS] on the coat",
        )
        cstar = rates.C_plateau
        text = f"C(0) = {_g(rates.C0)} 1/nm, plateau C* = {_g(cstar)} 1/nm (without feedback)"
        if cstar != rates.C0:
            t99 = _lip.saturation_time(rates, 0.99)
            text += f"; 99% of the way after {_g(t99)} s ({_g(t99 / 60, 3)} min)"
            if scene.time is not None:
                ps_end = float(_lip.step(rates.ps0, 0.0, scene.time.duration, rates))
                frac = (ps_end - rates.ps0) / (rates.plateau - rates.ps0)
                text += f", {_g(100 * frac, 3)}% at the end of the run"
        term("", text)
        if lp.alpha == 0 and lp.beta == 0:
            term("", "curvature feedback off (alpha = beta = 0)")
        else:
            term("", f"curvature feedback alpha = {_g(lp.alpha)} nm, beta = {_g(lp.beta)} nm")
    if scene.noise is not None:
        nz = scene.noise
        term(
            "noise on phi",
            f"initial std {_g(nz.initial)}, spatio-temporal {_g(nz.amplitude)}/sqrt(s) "
            f"(std amplitude sqrt(dt) per node and step), seed {nz.seed}",
        )
    if scene.time is not None:
        t = scene.time
        evolves = [n for n, o in (("phi", scene.linkers), ("[PS]", scene.lipids)) if o is not None]
        lines.append(
            f"time: {_g(t.duration)} s ({_g(t.duration / 60, 3)} min) in {t.steps} steps of "
            f"{_g(t.step)} s; " + ("evolving " + " and ".join(evolves) if evolves
                                    else "nothing evolves (no [linkers] or [lipids])")
        )
        lines.append(
            f"  save every {t.save_every} steps, checkpoint every {t.checkpoint_every}, "
            f"regrid every {t.regrid_every}; a failed step is halved up to {t.max_halvings} times; "
            f"a neck narrower than {_g(t.pinch_radius)} nm ends the run (pinch-off)"
        )
        coupling = ("first-order splitting, one solve per step" if t.coupling == "split"
                    else "second-order Heun predictor-corrector, two solves per step")
        lines.append(
            f"  coupling: {coupling}; each step's solve to min(gtol, {_g(t.relative_gtol)} x its starting "
            "scaled gradient)"
        )
        if scene.force is not None and scene.linkers is not None:
            lines.append(
                "  runaway check: " + (
                    "off" if t.runaway_steps == 0 else
                    f"a force above the tether barrier with phi_pole < 0.01 and a pole rising over "
                    f"{t.runaway_steps} steps ends the run (exit code 1)")
            )

    lines.append("derived scales:")
    derived = [
        ("patch flat radius sqrt(area/pi)", math.sqrt(m.area / math.pi), "nm"),
        ("tether radius sqrt(kappa/(4 lambda0))", tether_radius(kappa, lam), "nm"),
        ("tether force 2 pi sqrt(kappa lambda0)", f0, "pN"),
        ("bending-tension length sqrt(kappa/(2 lambda0))", bending_tension_length(kappa, lam), "nm"),
    ]
    width = max(len(label) for label, _, _ in derived)
    for label, val, unit in derived:
        lines.append(f"  {label:<{width}}  {_g(val)} {unit}")
    lines.append(f"mesh: {scene.mesh.nodes} nodes, {scene.mesh.distribution} distribution")
    s = scene.solver
    lines.append(f"solver: L-BFGS, gtol = {_g(s.gtol)}, maxiter = {s.maxiter}, history = {s.history}")
    return "\n".join(lines)
