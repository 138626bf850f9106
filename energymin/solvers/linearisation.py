"""The profile's geometry linearised in the segment angles.

Every height is a sum over the segments outside it,
z_i = -sum_{j >= i} l_j sin psi_j, and the mean curvature of a node depends
on the two segments beside it.  With the segment lengths held fixed these
give d z / d psi (dense, upper triangular) and d H / d psi (bidiagonal):
the first derivatives the terms' Gauss-Newton Hessian estimates are built
from (:attr:`energymin.physics.terms.Term.hessian_estimate`,
:meth:`energymin.solvers.problem.Problem.hessian_estimates`).
"""

from collections import namedtuple

import numpy

__all__ = ["Linearisation", "linearise"]

#: The geometry (``profile``, a Profile of numpy arrays) and its
#: derivatives ``dz`` and ``dH``, each (n+1, n), in nm / rad and 1/(nm rad).
Linearisation = namedtuple("Linearisation", ["profile", "dz", "dH"])


def linearise(profile):
    """d z / d psi and d H / d psi at fixed segment lengths.

    Parameters
    ----------
    profile : Profile
        Geometry (numpy arrays) of n segments.

    Returns
    -------
    Linearisation
        ``dz`` : (n+1, n), upper triangular, dz_i/dpsi_j = -l_j cos psi_j for
        j >= i; ``dH`` : (n+1, n), bidiagonal: H_i depends on the two
        segments beside node i through c1 and through psibar in c2.
    """
    p = profile
    n = p.psi.shape[0]
    dz = -numpy.triu(numpy.ones((n + 1, n))) * (p.lengths * numpy.cos(p.psi))[None, :]
    dH = numpy.zeros((n + 1, n))
    h = p.cell_length
    i = numpy.arange(1, n)
    half_c2 = numpy.cos(p.psi_node[i]) / (2.0 * p.r[i])
    dH[i, i - 1] = -0.5 * (-1.0 / h[i] + half_c2)
    dH[i, i] = -0.5 * (1.0 / h[i] + half_c2)
    dH[0, 0] = -1.0 / h[0]  # pole: H = -c1 = -psi_0 / h_0
    dH[n, n - 1] = 0.5 / h[n]  # edge: c2 = 0, c1 = -psi_{n-1} / h_n
    return Linearisation(p, dz, dH)
