"""From a model to an equilibrium: the problem, the minimiser and its stopping rules, preconditioners, node grids, starting shapes, the edge condition and the equilibrium stages."""
