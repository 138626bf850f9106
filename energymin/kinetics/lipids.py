"""PS exposure on the outer leaflet: the scramblase/flippase kinetics.

The concentration of phosphatidylserine on the outer leaflet, [PS] (written P
below), obeys at each node of the membrane

    dP/dt = k_scr e^(alpha H) P / (K_m + P) - k_P4 e^(beta H) P,

with H the local mean curvature (1/nm, positive for an outward bud) and the
spontaneous curvature it induces C = gamma P. The first term is the
scramblase (TMEM16F), saturating in P; the second the flippase (ATP11C /
"P4"-ATPase) that returns PS to the inner leaflet. alpha and beta (nm) couple
the two rates to the curvature; alpha = beta = 0 switches the feedback off.

Units. [PS] is in an arbitrary concentration unit ("conc"), chosen so that the
initial value is ps0 = 1; gamma (1/nm per conc) converts it to a curvature.
k_scr is in conc/s, K_m in conc, k_P4 in 1/s, alpha and beta in nm.

Exact step at fixed H
---------------------
With a = k_scr e^(alpha H), b = k_P4 e^(beta H), c = a - b K_m and the steady
state u = c/b, the right-hand side is P (c - b P) / (K_m + P) and the ODE
separates:

    (K_m/c) ln(P/P0) - (a/(b c)) ln|(c - b P)/(c - b P0)| = t.

P moves monotonically from P0 toward max(u, 0) and never crosses it.
:func:`step` solves that relation for P at t = dt by bisection in ln P on the
bracket between P0 and the steady state (or, for c <= 0, a lower bound from
the largest decay rate), to the last bit of ln P. The relation is evaluated
in the form

    b t = (K_m/u + 1) D - ln(P/P0),   D = ln|1 - u/P0| - ln|1 - u/P|,

with ln|1 - u/P| from ``log1p`` when |u/P| < 1/2 and K_m D/u replaced by its
series (1/P - 1/P0)(1 + u (1/P + 1/P0)/2) when u is negligible against P and
P0 (c -> 0: decay as -b P^2/(K_m + P)), so no branch divides by a vanishing
c. It is exact for any dt (no stability limit: the stiff-safe update).

Calibration of the presets
--------------------------
The seed fits the wild-type rates to an annexin V binding time course
(Suzuki et al. 2010, Fig. 2B), which is not available here. The presets are
calibrated instead to what the seed's own simulations used and to the time
scale of that figure:

* C(0) = gamma ps0 = 0.0026 1/nm with ps0 = 1 (so gamma = 0.0026 1/nm/conc);
* the plateau C* = gamma P* = 0.0125 1/nm, P* = k_scr/k_P4 - K_m, the same for
  all presets (the defect changes the speed, not the end point);
* K_m = 1 conc (the Michaelis constant equal to the initial [PS]);
* k_P4 fixed by the time t99 at which C has gone 99% of the way from C(0) to
  C*, without feedback: "wt" t99 = 915 s (15.25 min: saturated within 15-16
  min), "fast" (constitutively active scramblase) t99 = 300 s (5 min), "slow"
  (Scott-syndrome-like scramblase defect) t99 = 9000 s (2.5 h), so that at
  16 min C is only 32% of the way from C(0) to C* (half way at 27 min).

At fixed P*, K_m and P0 the saturation time is exactly proportional to
1/k_P4 (the ODE in units of 1/k_P4 has no other parameter), so the root find
in :func:`calibrate` is one-dimensional and well posed; the test suite
re-derives :data:`PRESETS` from it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Mapping

import numpy

__all__ = [
    "PRESETS",
    "PRESET_T99",
    "LipidRates",
    "params",
    "calibrate",
    "rate",
    "step",
    "steady_state",
    "saturation_time",
    "plateau",
]

#: Target 99%-saturation times (s) the presets are calibrated to.
PRESET_T99 = {"wt": 915.0, "fast": 300.0, "slow": 9000.0}

#: Preset rates (rounded to 4 significant digits from :func:`calibrate` with
#: the targets :data:`PRESET_T99`, plateau C* = 0.0125 1/nm, C(0) = 0.0026
#: 1/nm, K_m = 1). Units: k_scr conc/s, K_m conc, k_P4 1/s, gamma 1/(nm conc),
#: ps0 conc.
PRESETS = {
    "wt": {"k_scr": 0.03737, "K_m": 1.0, "k_P4": 0.006435, "gamma": 0.0026, "ps0": 1.0},
    "fast": {"k_scr": 0.114, "K_m": 1.0, "k_P4": 0.01963, "gamma": 0.0026, "ps0": 1.0},
    "slow": {"k_scr": 0.0038, "K_m": 1.0, "k_P4": 0.0006542, "gamma": 0.0026, "ps0": 1.0},
}

_EXP_CLIP = 700.0


@dataclass(frozen=True)
class LipidRates:
    """Rates of the PS kinetics (see the module docstring for units).

    Parameters
    ----------
    k_scr : float
        Scramblase rate, conc/s.
    K_m : float
        Scramblase saturation constant, conc.
    k_P4 : float
        Flippase rate, 1/s.
    gamma : float
        Curvature per concentration, C = gamma [PS], 1/(nm conc).
    ps0 : float
        Initial [PS], conc.
    alpha, beta : float
        Curvature feedback of the scramblase and flippase rates, nm
        (e^(alpha H), e^(beta H)); 0 switches it off.
    """

    k_scr: float
    K_m: float
    k_P4: float
    gamma: float
    ps0: float
    alpha: float = 0.0
    beta: float = 0.0

    @property
    def C0(self) -> float:
        """Initial spontaneous curvature gamma ps0, 1/nm."""
        return self.gamma * self.ps0

    @property
    def plateau(self) -> float:
        """Steady [PS] without feedback, max(k_scr/k_P4 - K_m, 0), conc."""
        return max(self.k_scr / self.k_P4 - self.K_m, 0.0)

    @property
    def C_plateau(self) -> float:
        """Steady spontaneous curvature without feedback, gamma [PS]*, 1/nm."""
        return self.gamma * self.plateau


_RATE_KEYS = ("k_scr", "K_m", "k_P4", "gamma", "ps0")


def params(lipids) -> LipidRates:
    """The rates of a ``[lipids]`` table, a dict, or a :class:`LipidRates`.

    Parameters
    ----------
    lipids : energymin.scene.Lipids, Mapping or LipidRates
        A scene's ``lipids`` table (all keys filled), or a dict with the keys
        ``k_scr, K_m, k_P4, gamma, ps0`` and optionally ``alpha, beta``
        (default 0) and ``preset`` (``"wt"``, ``"fast"``, ``"slow"``: missing
        rate keys are taken from :data:`PRESETS`; ``"custom"`` or absent:
        all five are required).

    Returns
    -------
    LipidRates
    """
    if isinstance(lipids, LipidRates):
        return lipids
    if dataclasses.is_dataclass(lipids) and not isinstance(lipids, type):
        d = dataclasses.asdict(lipids)
    elif isinstance(lipids, Mapping):
        d = dict(lipids)
    else:
        raise TypeError(f"expected a Lipids table, a dict or LipidRates, got {type(lipids).__name__}")
    preset = d.get("preset")
    base = dict(PRESETS[preset]) if preset in PRESETS else {}
    if preset is not None and preset != "custom" and preset not in PRESETS:
        raise ValueError(f"unknown PS preset {preset!r}; one of {', '.join(PRESETS)} or 'custom'")
    for key in _RATE_KEYS:
        if d.get(key) is not None:
            base[key] = d[key]
    missing = [k for k in _RATE_KEYS if k not in base]
    if missing:
        raise ValueError("PS rates missing: " + ", ".join(missing))
    alpha = d.get("alpha")
    beta = d.get("beta")
    return LipidRates(
        **{k: float(base[k]) for k in _RATE_KEYS},
        alpha=0.0 if alpha is None else float(alpha),
        beta=0.0 if beta is None else float(beta),
    )


def _ab(H, rates: LipidRates):
    """Scramblase and flippase rates at mean curvature H (arrays)."""
    H = numpy.asarray(H, dtype=float)
    a = rates.k_scr * numpy.exp(numpy.clip(rates.alpha * H, -_EXP_CLIP, _EXP_CLIP))
    b = rates.k_P4 * numpy.exp(numpy.clip(rates.beta * H, -_EXP_CLIP, _EXP_CLIP))
    return a, b


def rate(ps, H, rates) -> numpy.ndarray:
    """d[PS]/dt at [PS] = ps and mean curvature H (vectorised).

    Parameters
    ----------
    ps : array_like
        [PS], conc, >= 0.
    H : array_like
        Local mean curvature, 1/nm (broadcast against ps).
    rates : LipidRates or anything :func:`params` accepts

    Returns
    -------
    ndarray
        conc/s.
    """
    rates = params(rates)
    ps = numpy.asarray(ps, dtype=float)
    a, b = _ab(H, rates)
    return a * ps / (rates.K_m + ps) - b * ps


def steady_state(H, rates) -> numpy.ndarray:
    """Steady [PS] at fixed mean curvature H: max((a - b K_m)/b, 0), conc.

    With a = k_scr e^(alpha H) and b = k_P4 e^(beta H); P = 0 is the other
    fixed point (unstable when the first is positive).
    """
    rates = params(rates)
    a, b = _ab(H, rates)
    return numpy.maximum((a - b * rates.K_m) / b, 0.0)


def plateau(rates) -> float:
    """Steady [PS] without feedback (H = 0), conc."""
    return float(steady_state(0.0, rates))


# ---------------------------------------------------------------------------
# The separated solution


def _lg(x, u, lnu, sgn):
    """ln|1 - u/P| at P = e^x, accurate for small and large u/P."""
    with numpy.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        t = lnu - x
        r = sgn * numpy.exp(numpy.minimum(t, _EXP_CLIP))
        small = numpy.abs(r) < 0.5
        direct = numpy.log1p(-numpy.where(small, r, 0.0))
        P = numpy.exp(x)
        far = numpy.where(
            t > _EXP_CLIP,
            # |u/P| overflows: |1 - u/P| = |u|/P (P -> 0 decay with u < 0)
            t,
            numpy.log(numpy.abs(P - u)) - x,
        )
        return numpy.where(small, direct, far), r


def _elapsed(x, x0, u, b, K_m, lnu, sgn, lg0, r0):
    """Time to go from P0 = e^x0 to P = e^x at fixed rates (arrays), s."""
    lg, r = _lg(x, u, lnu, sgn)
    D = lg0 - lg
    with numpy.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        tiny = (numpy.abs(r) < 1e-8) & (numpy.abs(r0) < 1e-8)
        safe_u = numpy.where(tiny, 1.0, u)
        series = (numpy.exp(-x) - numpy.exp(-x0)) * (1.0 + 0.5 * (r + r0))
        term = numpy.where(tiny, K_m * series, K_m * D / safe_u)
        return (term + D - (x - x0)) / b


def _prepare(ps0, a, b, K_m):
    u = (a - b * K_m) / b
    with numpy.errstate(divide="ignore"):
        lnu = numpy.log(numpy.abs(u))
    sgn = numpy.sign(u)
    x0 = numpy.log(ps0)
    lg0, r0 = _lg(x0, u, lnu, sgn)
    return u, lnu, sgn, x0, lg0, r0


def step(ps, H, dt, rates, *, max_iter=200) -> numpy.ndarray:
    """Advance [PS] by dt at fixed local mean curvature H, exactly.

    Each entry solves its own separated ODE (module docstring) by bisection
    in ln P, to adjacent doubles in ln P (relative error ~1e-15 in P). Stable
    and exact for any dt >= 0: no explicit Euler.

    Parameters
    ----------
    ps : (n,) array_like
        [PS] at the start of the step, conc, >= 0 (0 stays 0: a fixed point).
    H : (n,) array_like
        Local mean curvature during the step, 1/nm (broadcast against ps).
    dt : float or array_like
        Time step, s, >= 0.
    rates : LipidRates or anything :func:`params` accepts
    max_iter : int
        Bisection cap (convergence takes about 50-70 halvings).

    Returns
    -------
    ndarray
        [PS] after the step, same shape as the broadcast inputs.
    """
    rates = params(rates)
    ps, H, dt = numpy.broadcast_arrays(
        numpy.asarray(ps, dtype=float), numpy.asarray(H, dtype=float), numpy.asarray(dt, dtype=float)
    )
    if not numpy.all(numpy.isfinite(ps)) or numpy.any(ps < 0):
        raise ValueError("[PS] must be finite and >= 0")
    if not numpy.all(numpy.isfinite(dt)) or numpy.any(dt < 0):
        raise ValueError("dt must be finite and >= 0")
    shape = ps.shape
    ps, H, dt = (numpy.ravel(v).copy() for v in (ps, H, dt))
    out = ps.copy()
    a, b = _ab(H, rates)
    K_m = rates.K_m
    u_all = (a - b * K_m) / b
    # Entries that do not move: dt = 0, P0 = 0 (fixed point), P0 at the plateau.
    act = (dt > 0) & (ps > 0) & (ps != u_all)
    if not numpy.any(act):
        return out.reshape(shape)
    P0, aa, bb, tt = ps[act], a[act], b[act], dt[act]
    u, lnu, sgn, x0, lg0, r0 = _prepare(P0, aa, bb, K_m)
    # Bracket in x = ln P. Growth (0 < P0 < u): [x0, ln u]. Relaxation from
    # above (u > 0, P0 > u): [ln u, x0]. Decay (u <= 0): d ln P/dt >=
    # (c - b P0)/K_m on (0, P0], so ln P >= x0 + (c - b P0) dt / K_m.
    c = bb * u
    grow = (u > 0) & (P0 < u)
    down = (u > 0) & (P0 > u)
    decay_lo = numpy.maximum(x0 + (c - bb * P0) * tt / K_m, -1000.0)
    with numpy.errstate(divide="ignore"):
        lo = numpy.where(grow, x0, numpy.where(down, lnu, decay_lo))
        hi = numpy.where(grow, lnu, x0)
    # elapsed(x) - dt is increasing in x on growth brackets, decreasing otherwise.
    increasing = grow
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        done = (mid <= lo) | (mid >= hi)
        if numpy.all(done):
            break
        g = _elapsed(mid, x0, u, bb, K_m, lnu, sgn, lg0, r0) - tt
        g = numpy.where(numpy.isnan(g), numpy.inf, g)
        above = numpy.where(increasing, g > 0, g < 0)  # root is below mid in x
        hi = numpy.where(~done & above, mid, hi)
        lo = numpy.where(~done & ~above, mid, lo)
    x = 0.5 * (lo + hi)
    with numpy.errstate(under="ignore"):
        P = numpy.exp(x)
    # Stay on the right side of the steady state despite rounding in exp.
    ss = numpy.maximum(u, 0.0)
    P = numpy.where(grow, numpy.clip(P, P0, ss), numpy.where(down, numpy.clip(P, ss, P0), numpy.clip(P, 0.0, P0)))
    out[act] = P
    return out.reshape(shape)


def saturation_time(rates, fraction=0.99) -> float:
    """Time for C to go from C(0) to C(0) + fraction (C* - C(0)), s.

    Without feedback (H = 0), from the closed form of the separated
    solution; C* = gamma max(k_scr/k_P4 - K_m, 0). 0 when ps0 is the plateau.

    Parameters
    ----------
    rates : LipidRates or anything :func:`params` accepts
    fraction : float
        In [0, 1).
    """
    rates = params(rates)
    if not 0.0 <= fraction < 1.0:
        raise ValueError("fraction must be in [0, 1)")
    P0 = rates.ps0
    target = P0 + fraction * (rates.plateau - P0)
    if target == P0:
        return 0.0
    a, b = _ab(0.0, rates)
    a, b = numpy.atleast_1d(a), numpy.atleast_1d(b)
    u, lnu, sgn, x0, lg0, r0 = _prepare(numpy.atleast_1d(float(P0)), a, b, rates.K_m)
    t = _elapsed(numpy.log(numpy.atleast_1d(target)), x0, u, b, rates.K_m, lnu, sgn, lg0, r0)
    return float(t[0])


def calibrate(t99, plateau_C=0.0125, C0=0.0026, K_m=1.0) -> dict:
    """Preset rates whose C reaches 99% of the way to plateau_C at t99.

    Units with ps0 = 1: gamma = C0, plateau [PS]* = plateau_C/C0, and
    k_scr = k_P4 ([PS]* + K_m). k_P4 is found by a root find (Brent, in ln
    k_P4) of saturation_time(k_P4, 0.99) = t99.

    Parameters
    ----------
    t99 : float
        Target 99% saturation time, s.
    plateau_C, C0 : float
        Plateau and initial spontaneous curvature, 1/nm.
    K_m : float
        Michaelis constant, conc.

    Returns
    -------
    dict
        ``k_scr, K_m, k_P4, gamma, ps0`` (unrounded).
    """
    from scipy.optimize import brentq  # lazy: only calibrate() needs it; scene imports this module (start-up time)

    gamma = C0
    ps_star = plateau_C / C0

    def rates_for(k_P4):
        return LipidRates(k_scr=k_P4 * (ps_star + K_m), K_m=K_m, k_P4=k_P4, gamma=gamma, ps0=1.0)

    def f(log_k):
        return math.log(saturation_time(rates_for(math.exp(log_k)))) - math.log(t99)

    log_k = brentq(f, math.log(1e-9), math.log(1e6), xtol=1e-15, rtol=4 * numpy.finfo(float).eps)
    r = rates_for(math.exp(log_k))
    return {"k_scr": r.k_scr, "K_m": r.K_m, "k_P4": r.k_P4, "gamma": r.gamma, "ps0": r.ps0}
