"""What a minimisation returns: the point, why it stopped, and its iteration log.

Like scipy's ``OptimizeResult``, a :class:`Minimum` says honestly why the
minimiser stopped (:attr:`Minimum.status`, :attr:`Minimum.message`) and
how much it spent (iterations, evaluations); like pymanopt's result it
carries a log of the run (:class:`IterationLog`).
"""

from dataclasses import dataclass, field

import numpy

__all__ = ["Minimum", "IterationLog", "STATUSES"]

#: Why a minimisation stopped (:attr:`Minimum.status`):
#: ``"converged"`` the scaled gradient is at most gtol (possibly at the start);
#: ``"maxiter"`` the iteration budget is spent;
#: ``"stalled"`` the method could make no more progress (L-BFGS: its line
#: search failed after every fresh-history restart);
#: ``"inadmissible start"`` the starting profile crosses the axis.
STATUSES = ("converged", "maxiter", "stalled", "inadmissible start")


@dataclass(frozen=True)
class IterationLog:
    """One row per iteration of a minimisation, over its restarts.

    Recorded at the accepted point of each iteration, where the stopping
    rule is checked (always on: the values are already computed there).

    Attributes
    ----------
    energy : (k,) float
        Total energy of the problem minimised, pN nm (with pole-height
        control, the augmented-Lagrangian terms included).
    scaled_gradient : (k,) float
        The convergence measure as the stopping rule saw it
        (:func:`energymin.solvers.stopping.scaled_gradient` with the Hessian
        diagonal of the start of that run or restart); dimensionless.
    """

    energy: numpy.ndarray = field(default_factory=lambda: numpy.zeros(0))
    scaled_gradient: numpy.ndarray = field(default_factory=lambda: numpy.zeros(0))

    def __len__(self):
        return int(self.energy.shape[0])


@dataclass(frozen=True)
class Minimum:
    """What the minimiser found, and why it stopped.

    Attributes
    ----------
    x : (n,) float
        Unknowns at the end, rad.
    energy : float
        Total energy there, pN nm.
    scaled_gradient : float
        The convergence measure there (dimensionless).
    converged : bool
        ``scaled_gradient <= gtol``.
    iterations, evaluations, restarts : int
        ``evaluations`` counts energy-and-gradient evaluations.
    message : str
        The verdict and scipy's last message.
    status : str
        One of :data:`STATUSES`.
    log : IterationLog
        Energy and scaled gradient of every iteration.
    hessian_products : int
        Hessian-vector products (trust-krylov only; each costs about three
        gradients).
    hessians : int
        Hessians (:func:`energymin.solvers.hessian.minimiser_hessian`, or
        beyond MAX_DENSE unknowns the sparse KKT system of
        :mod:`energymin.solvers.kkt_newton`) taken by Newton steps or a
        Hessian preconditioner.
    """

    x: numpy.ndarray
    energy: float
    scaled_gradient: float
    converged: bool
    iterations: int
    evaluations: int
    restarts: int
    message: str
    status: str
    log: IterationLog
    hessian_products: int = 0
    hessians: int = 0
