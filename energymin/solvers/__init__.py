"""From a model to an equilibrium: the problem, the minimiser and its stopping rules, preconditioners, node grids, starting shapes, the edge condition and the equilibrium stages.

One idea per module, in the order the data flows:

- problem: the energy of the unknowns (value, gradient, admissibility, Hessian estimates)
- linearisation: d z / d psi and d H / d psi, from which the terms' Hessian estimates are built
- precondition: the change of variables (Gauss-Newton or diagonal)
- stopping: the scale-free convergence measure and the verdict
- result: the Minimum a minimiser returns, with its status and iteration log
- minimizer: preconditioned L-BFGS (and check_gradient); trust_krylov: the Newton-Krylov alternative
- threads: BLAS single-threaded inside the minimisers
- edge: the clamped patch and the edge-radius root find of the seed's edge condition
- mechanics: the shape at fixed fields (pole-height control, the edge loop, a region pressure's ring)
- fixedpoint: Anderson acceleration; steady_state: the linker steady state on one node distribution
- grid: node distributions; guess: starting shapes
- equilibrium: the coarse-to-fine stages, and the Equilibrium with its verdict
"""
