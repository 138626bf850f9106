"""L-BFGS minimisation with autograd gradients and an honest convergence test.

scipy's L-BFGS-B stops for several reasons: the projected gradient is
small, the relative reduction of the objective is small (``ftol``), the
line search could not make progress, or it ran out of iterations.  Only
the first means a minimum, and its threshold depends on the scale of the
energy, which spans many orders between a near-flat patch under a small
force and a tether.  Here:

* the unknowns are preconditioned (:mod:`energymin.solvers.precondition`): by a
  Gauss-Newton estimate of the Hessian where the terms provide one, by the
  Hessian diagonal estimate otherwise;
* the relative-reduction stop and scipy's own gradient stop are off;
* after every iteration the scale-free measure
  :func:`~energymin.solvers.stopping.scaled_gradient` is computed (and logged,
  :class:`~energymin.solvers.result.IterationLog`) and the run stops once it
  is below ``gtol``: that, and only that, is *converged*
  (:mod:`energymin.solvers.stopping`);
* a line-search failure above the tolerance is retried from the point
  reached with a fresh history (and a fresh preconditioner), a few times,
  while the runs lower the energy; where L-BFGS stalls so (status
  ``"stalled"``), Newton goes on from its point (:func:`_polished`).

The result is a :class:`~energymin.solvers.result.Minimum`: the point, the
status and message of the stop, the counts and the iteration log.

``method="trust-krylov"`` (:mod:`energymin.solvers.trust_krylov`) is the
second-order alternative: scipy's trust-region method with exact Hessian-vector products from autograd (a
reverse-over-reverse product, about three gradients' cost), in the same
preconditioned unknowns and with the same convergence test.  It takes 10 to
20 Newton iterations where L-BFGS takes 100 to 250, but each needs 5 to 10
Hessian products; measured against L-BFGS it was slower on every bench
problem (docs/accuracy.md).

``method="newton"`` and ``method="lbfgs-newton"`` (:mod:`energymin.solvers.newton`)
and ``precondition="hessian"`` use the dense Hessian of
:func:`energymin.solvers.hessian.minimiser_hessian` instead: below
``STRUCTURED_FROM`` = 200 unknowns forward differences of the exact
gradient, n + 1 copies in one batched trace (``scheme="forward"``, 3.5
gradients at 100 nodes), from there the exact structured Hessian
(``scheme="structured"``, 21 coloured products of the lifted energy, 2 to 4
times cheaper from 400 nodes); beyond ``MAX_DENSE`` Newton's step comes
from the sparse KKT system (:mod:`energymin.solvers.kkt_newton`).
Newton needs 4 to 70 iterations over a solve's stages and loops, and (its
factor reused while it serves) fewer Hessians; it wins at 100 nodes (the
tether 6 times, the bleb 1.5 times) and at the tight tolerance 1e-8, which
L-BFGS alone did not reach on the 100-node tether (its line searches
stalled above it; from 2026-12-22 Newton finishes such a stall,
:func:`_polished`, and the default then takes a few Hessians: 6 there,
406 iterations, the review of that change); the Hessian preconditioner
wins on the tether at 400 and 800 nodes (2 to 3 times).  Both lose 1.2 to
5 times on the other bench problems at 400 nodes and more, so L-BFGS stays
the default
(docs/accuracy.md, "Second-order: the batched Hessian").
"""

from dataclasses import replace

import numpy
from autograd import value_and_grad
from scipy.optimize import minimize as _scipy_minimize

from energymin.solvers.hessian import MAX_DENSE
from energymin.solvers.newton import POLISH_FROM, newton
from energymin.solvers.precondition import Preconditioner
from energymin.solvers.result import IterationLog, Minimum
from energymin.solvers.stopping import conclude, scaled_gradient
from energymin.solvers.threads import single_threaded_blas
from energymin.solvers.trust_krylov import trust_krylov

__all__ = ["minimize", "check_gradient", "METHODS", "PRECONDITIONERS"]

#: The minimisers: ``"lbfgs"`` (default), ``"trust-krylov"``, ``"newton"``
#: and ``"lbfgs-newton"`` (L-BFGS, then a Newton polish).
METHODS = ("lbfgs", "trust-krylov", "newton", "lbfgs-newton")
#: The changes of variables of the L-BFGS minimiser.
PRECONDITIONERS = ("gauss-newton", "hessian", "diagonal")


class _Objective:
    """Energy and gradient in the preconditioned unknowns, with the last
    gradient kept for the convergence test."""

    def __init__(self, problem, precond):
        self.problem = problem
        self.precond = precond
        self.energy_scale = problem.kappa
        self._vg = value_and_grad(problem.energy)
        self.last_x = None
        self.last_grad = None
        self.last_value = None
        self.last_energy = None
        self.best_x = None
        self.best_value = numpy.inf
        self._memo = None
        self.nfev = 0

    def _reject(self, y):
        # scipy's L-BFGS-B stops at an infinite value; a large finite one
        # makes its line search back off (interpolating a shorter step).
        base = 0.0 if self.last_value is None else abs(self.last_value)
        return 1e6 * (1.0 + base), numpy.zeros_like(y)

    def __call__(self, y):
        # scipy's first evaluation repeats the point of the start check:
        # answer repeated points from memory.
        if self._memo is not None and numpy.array_equal(y, self._memo[0]):
            return self._memo[1]
        x = self.precond.to_x(y)
        self.nfev += 1
        if not self.problem.admissible(x):
            return self._reject(y)
        value, grad = self._vg(x)
        if not numpy.isfinite(value) or not numpy.all(numpy.isfinite(grad)):
            return self._reject(y)
        self.last_energy = value
        value = value / self.energy_scale
        self.last_x, self.last_grad, self.last_value = x, grad, value
        if value < self.best_value:
            self.best_x, self.best_value = x, value
        out = value, self.precond.gradient(grad) / self.energy_scale
        self._memo = (numpy.array(y, copy=True), out)
        return out

    def value_and_grad_at(self, x):
        """Energy (pN nm) and gradient at x, from memory if x was the last point."""
        if self.last_x is not None and numpy.array_equal(x, self.last_x):
            return self.last_value * self.energy_scale, self.last_grad
        return value_and_grad(self.problem.energy)(x)


def minimize(problem, x0, gtol=1e-6, maxiter=20000, history=40, max_restarts=4,
             precondition="gauss-newton", method="lbfgs", memory=None):
    """Minimise ``problem.energy`` from ``x0`` with preconditioned L-BFGS.

    Parameters
    ----------
    problem : Problem
    x0 : (n,) float
        Starting unknowns (segment angles, rad).
    gtol : float
        Tolerance on :func:`~energymin.solvers.stopping.scaled_gradient`.
    maxiter : int
        Iterations allowed in total (over restarts).
    history : int
        Number of L-BFGS correction pairs kept (scipy's ``maxcor``).
    max_restarts : int
        Fresh-history restarts after a line-search failure.
    precondition : {"gauss-newton", "hessian", "diagonal"}
        The change of variables (:class:`~energymin.solvers.precondition.Preconditioner`);
        Gauss-Newton falls back to diagonal where it is unavailable, the
        Hessian to Gauss-Newton.
    method : {"lbfgs", "trust-krylov", "newton", "lbfgs-newton"}
        L-BFGS-B (where its line searches stall above ``gtol`` but within
        :data:`~energymin.solvers.newton.POLISH_FROM`, Newton goes on from
        there: :func:`_polished`); the trust-region Newton-Krylov method with autograd
        Hessian-vector products (``history`` and ``max_restarts`` then
        unused); modified Newton with the structured exact Hessian
        (:func:`energymin.solvers.newton.newton`); or L-BFGS to a scaled
        gradient of :data:`~energymin.solvers.newton.POLISH_FROM` (or
        ``gtol`` if looser) and Newton from there.  Beyond
        :data:`~energymin.solvers.hessian.MAX_DENSE` unknowns Newton's step
        comes from the sparse KKT system (:mod:`energymin.solvers.kkt_newton`);
        where Newton's line search
        stalls, or it has not converged in
        :data:`~energymin.solvers.newton.PATIENCE` iterations, L-BFGS goes on
        from there.
    memory : HessianMemory or None
        A modified-Hessian factor carried between the minimisations of one
        solve (:class:`energymin.solvers.newton.HessianMemory`): Newton
        starts from it and ``precondition="hessian"`` uses it, on the same
        node distribution; a line-search restart takes a fresh one.

    Returns
    -------
    Minimum
        With its :class:`~energymin.solvers.result.IterationLog` (one row per
        iteration, over the restarts).
    """
    # BLAS single-threaded for the whole minimisation, the preconditioner's
    # factorisation included (why: energymin.solvers.threads).
    with single_threaded_blas():
        return _minimize(problem, x0, gtol, maxiter, history, max_restarts, precondition, method, memory)


def _minimize(problem, x0, gtol, maxiter, history, max_restarts, precondition, method, memory):
    if method == "trust-krylov":
        return trust_krylov(problem, x0, gtol, maxiter, precondition)
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    if precondition not in PRECONDITIONERS:
        raise ValueError(f"unknown precondition {precondition!r}; known: {', '.join(PRECONDITIONERS)}")
    x0 = numpy.asarray(x0, float)
    if method == "lbfgs" or not problem.admissible(x0):
        m = _lbfgs(problem, x0, gtol, maxiter, history, max_restarts, precondition, memory)
        return _polished(problem, m, gtol, maxiter, memory) if m.status == "stalled" else m
    if method == "newton":
        m = newton(problem, x0, gtol, maxiter, memory=memory)
    else:
        first = _lbfgs(problem, x0, max(gtol, POLISH_FROM), maxiter, history, max_restarts, precondition, memory)
        if first.scaled_gradient <= gtol or first.iterations >= maxiter:
            return first
        m = _newton_after(problem, first, gtol, maxiter, memory)
        m = replace(m, message=f"{m.message} (after L-BFGS to {max(gtol, POLISH_FROM):g}: {first.message})")
    if m.status != "stalled":
        return m
    # Newton's line search found no lower admissible point far from the
    # minimum, or Newton ran out of patience (newton.PATIENCE; measured on
    # scenes of the extremes suite): L-BFGS goes on from where it stopped.
    rest = _lbfgs(problem, m.x, gtol, max(1, maxiter - m.iterations), history, max_restarts, precondition, memory)
    log = IterationLog(numpy.concatenate([m.log.energy, rest.log.energy]),
                       numpy.concatenate([m.log.scaled_gradient, rest.log.scaled_gradient]))
    return replace(rest, iterations=m.iterations + rest.iterations, evaluations=m.evaluations + rest.evaluations,
                   hessians=m.hessians + rest.hessians, restarts=m.restarts + rest.restarts, log=log,
                   message=f"{rest.message} (L-BFGS after {method} stalled: {m.message})")


def _polished(problem, m, gtol, maxiter, memory):
    """Newton from where L-BFGS stalled near the minimum (its line searches
    failed above gtol but within :data:`~energymin.solvers.newton.POLISH_FROM`).

    Near a minimum, where the energy changes by little more than its
    rounding, L-BFGS's line search can fail on every restart while one
    Newton step converges.  Measured on the 0.1% preset's tether (400 nodes)
    at 20 rounding-perturbed areas (``python benchmarks/stalls.py``): 2
    solves stopped at a scaled gradient of 1.2e-7 and 1.3e-7 against 1e-7
    before; with this, 20 of 20 converge.  Farther out a stall is left to
    the caller (a stage's next loop, the budget).  Newton's end point is
    kept when it is nearer (a smaller scaled gradient) or lower (the better
    minimum, even at a larger gradient), with the counts and log of both;
    otherwise L-BFGS's result with its own iterations and log, and Newton's
    evaluations and Hessians added (Newton's discarded steps are not
    charged to ``maxiter``).
    """
    if m.scaled_gradient > max(gtol, POLISH_FROM):
        return m
    polish = _newton_after(problem, m, gtol, maxiter, memory)
    if polish.scaled_gradient < m.scaled_gradient or polish.energy < m.energy:
        return replace(polish, message=f"{polish.message} (Newton after L-BFGS stalled: {m.message})")
    return replace(m, evaluations=polish.evaluations, hessians=polish.hessians,
                   message=f"{m.message} (and Newton from there: {polish.message})")


def _newton_after(problem, first, gtol, maxiter, memory):
    """Newton from the end of an L-BFGS run ``first`` (with budget left), continuing
    its counts and log; the restarts and Hessians of both."""
    m = newton(problem, first.x, gtol, max(1, maxiter - first.iterations),
               log=(list(first.log.energy), list(first.log.scaled_gradient)),
               counts=(first.iterations, first.evaluations), memory=memory)
    return replace(m, restarts=first.restarts, hessians=first.hessians + m.hessians)


def _lbfgs(problem, x0, gtol, maxiter, history, max_restarts, precondition, memory=None):
    """Preconditioned L-BFGS-B with restarts (:func:`minimize`'s ``method="lbfgs"``)."""
    x = numpy.asarray(x0, float).copy()
    if not problem.admissible(x):
        value, grad = value_and_grad(problem.energy)(x)
        return Minimum(x=x, energy=float(value), scaled_gradient=float("inf"), converged=False, iterations=0,
                       evaluations=1, restarts=0,
                       message="not converged: the starting profile crosses the axis (r < 0 off the pole)",
                       status="inadmissible start", log=IterationLog())
    nit = nfev = restarts = hessians = 0
    message = ""
    sg = numpy.inf
    energies, measures = [], []  # the iteration log
    while True:
        diagonal = problem.hessian_diagonal(x)
        if restarts and memory is not None:
            memory.forget()  # a line search failed: refresh a kept Hessian
        if precondition == "hessian" and not restarts and x.size <= MAX_DENSE and (
                memory is None or memory.get(problem.dt) is None):
            # a Hessian costs 3.5 to 190 gradients (100 to 800 nodes): none for a converged start
            value, grad = value_and_grad(problem.energy)(x)
            nfev += 1
            if scaled_gradient(problem, x, grad, diagonal) <= gtol:
                message = "already converged at the start"
                break
        precond = Preconditioner(problem, x, precondition, memory)
        hessians += precond.hessians
        objective = _Objective(problem, precond)

        def check(intermediate_result):
            # Called by scipy after each iteration; the last evaluation is at
            # the accepted point.
            if objective.last_grad is None:
                return
            measure = scaled_gradient(problem, objective.last_x, objective.last_grad, diagonal)
            energies.append(objective.last_energy)
            measures.append(measure)
            if measure <= gtol:
                raise StopIteration

        # Converged already (a warm start at the answer)?
        objective(numpy.zeros_like(x))
        start = (x, None if objective.last_value is None else objective.last_value * objective.energy_scale)
        if objective.last_grad is not None and (
            scaled_gradient(problem, x, objective.last_grad, diagonal) <= gtol
        ):
            message = "already converged at the start"
            nfev += objective.nfev
            value, grad = objective.value_and_grad_at(x)
            break
        # (BLAS is single-threaded here: minimize holds the limit for the whole call)
        res = _scipy_minimize(
            objective,
            numpy.zeros_like(x),
            jac=True,
            method="L-BFGS-B",
            callback=check,
            options={
                "maxiter": max(1, maxiter - nit),
                "maxcor": history,
                "ftol": 0.0,
                "gtol": 0.0,
                "maxls": 40,
                "maxfun": 10 * maxiter,
            },
        )
        nit += int(res.nit)
        nfev += objective.nfev
        message = str(res.message)
        x_end = precond.to_x(res.x)
        if numpy.all(numpy.isfinite(x_end)) and problem.admissible(x_end):
            x = x_end
        elif objective.best_x is not None:
            # scipy can end on a rejected (inadmissible) trial point, whose
            # zero gradient looks like a minimum: keep the best admissible one.
            x = objective.best_x
        value, grad = objective.value_and_grad_at(x)
        sg = scaled_gradient(problem, x, grad)
        if sg <= gtol or nit >= maxiter or restarts >= max_restarts:
            break
        if (precondition != "hessian" and start[1] is not None and not value < start[1]
                and numpy.max(numpy.abs(x - start[0])) <= 1e-12 * max(numpy.max(numpy.abs(x)), 1e-300)):
            # Back where it began (no lower energy, no move beyond rounding): a
            # restart there would build the same change of variables and repeat
            # the same line search (measured: four restarts of 23 evaluations
            # each, each moving x by 1e-16).  The energies compared are both
            # E / kappa * kappa, as value_and_grad_at returns them.
            break
        restarts += 1
    return conclude(problem, x, value, grad, gtol, iterations=nit, evaluations=nfev, why=f"scipy: {message}",
                    log=(energies, measures), spent=nit >= maxiter, restarts=restarts, hessians=hessians)


def check_gradient(problem, x, step=1e-6, rtol=1e-5):
    """Compare the autograd gradient of ``problem.energy`` with central differences.

    Parameters
    ----------
    problem : Problem
    x : (n,) float
        Where to check.
    step : float
        Finite-difference step, rad.
    rtol : float
        Allowed error relative to the largest gradient component.

    Returns
    -------
    agrees : bool
        ``max_error <= rtol``.
    max_error : float
        max_j |g_autograd - g_fd| / max_j |g_fd|.
    """
    x = numpy.asarray(x, float)
    _, grad = value_and_grad(problem.energy)(x)
    fd = numpy.empty_like(x)
    for j in range(x.size):
        e = numpy.zeros_like(x)
        e[j] = step
        fd[j] = (problem.energy(x + e) - problem.energy(x - e)) / (2 * step)
    denom = max(numpy.max(numpy.abs(fd)), 1e-300)
    err = float(numpy.max(numpy.abs(grad - fd)) / denom)
    agrees = err <= rtol
    return agrees, err
