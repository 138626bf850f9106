"""The profile's geometry linearised in the segment angles.

Every height is a sum over the segments outside it,
z_i = -sum_{j >= i} l_j sin psi_j, and the mean curvature of a node depends
on the two segments beside it.  With the segment lengths held fixed these
give d z / d psi (upper triangular, every entry of column j equal to
-l_j cos psi_j) and d H / d psi (bidiagonal, with the radii held fixed as
well: the r in c2 = sin(psibar) / r reads every segment inside the node,
and it is left out; benchmarks/gauss_newton_radius.py measures what that
costs a tether): the first derivatives the
terms' Gauss-Newton Hessian estimates are built from
(:attr:`energymin.physics.terms.Term.hessian_estimate`,
:meth:`energymin.solvers.problem.Problem.gauss_newton`).  Both are
kept in O(n) form (``slope``, ``dH_diagonal``, ``dH_below``); the dense
matrices are formed only on request.
"""

from dataclasses import dataclass

import numpy

__all__ = ["Linearisation", "linearise"]


@dataclass(frozen=True)
class Linearisation:
    """d z / d psi and d H / d psi of a profile of n segments, at fixed segment lengths.

    Attributes
    ----------
    profile : Profile
        The geometry (numpy arrays).
    slope : (n,) float
        l_j cos psi_j, nm: d z_i / d psi_j = -slope_j for every node i <= j.
    dH_diagonal, dH_below : (n,) float
        d H_j / d psi_j and d H_j+1 / d psi_j, 1/(nm rad): the two entries of
        column j of d H / d psi.
    """

    profile: object
    slope: numpy.ndarray
    dH_diagonal: numpy.ndarray
    dH_below: numpy.ndarray

    @property
    def dz(self):
        """d z / d psi, (n+1, n) nm / rad, upper triangular (dense: O(n^2))."""
        n = self.slope.shape[0]
        return -numpy.triu(numpy.ones((n + 1, n))) * self.slope[None, :]

    @property
    def dH(self):
        """d H / d psi, (n+1, n) 1/(nm rad), bidiagonal (dense: O(n^2))."""
        n = self.slope.shape[0]
        dH = numpy.zeros((n + 1, n))
        j = numpy.arange(n)
        dH[j, j] = self.dH_diagonal
        dH[j + 1, j] = self.dH_below
        return dH


def linearise(profile):
    """d z / d psi and d H / d psi at fixed segment lengths.

    Parameters
    ----------
    profile : Profile
        Geometry (numpy arrays) of n segments.

    Returns
    -------
    Linearisation
        H_i depends on the two segments beside node i, through c1 and
        through psibar in c2 (r_i held fixed); at the pole H = -c1 = -psi_0 / h_0, at the edge
        c2 = 0 and c1 = -psi_{n-1} / h_n.
    """
    p = profile
    n = p.psi.shape[0]
    h = p.cell_length
    i = numpy.arange(1, n)
    half_c2 = numpy.cos(p.psi_node[i]) / (2.0 * p.r[i])
    diagonal = numpy.empty(n)
    below = numpy.empty(n)
    diagonal[0] = -1.0 / h[0]  # pole
    diagonal[1:] = -0.5 * (1.0 / h[i] + half_c2)  # d H_i / d psi_i
    below[:-1] = -0.5 * (-1.0 / h[i] + half_c2)  # d H_i / d psi_i-1
    below[-1] = 0.5 / h[n]  # edge
    return Linearisation(p, p.lengths * numpy.cos(p.psi), diagonal, below)
