"""Checks against other methods: reference problems and the bench, the BVP solver, compare, the extremes suite."""
