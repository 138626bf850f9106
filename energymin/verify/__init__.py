"""Checks against other methods: reference problems and the bench, the BVP solver, compare, the extremes suite.

One idea per module:

- ``reference_problems``: the bench's scenes, what each measures, its closed form
- ``timing``: timed repeated solves, the machine facts
- ``bench``: ``energymin bench``: the runs, fine references, tables, plot
- ``bvp``: the shape equations as a boundary-value problem (scipy solve_bvp)
- ``bvp_run``: ``energymin bvp``: guess, solve, output folder
- ``profile_files``: reading run folders and other codes' profile files
- ``distance``: the symmetric distance between two polylines
- ``profile_energy``: energymin's discrete energy of a given profile
- ``conventions``: sign and unit warnings from a profile's own data
- ``compare``: ``energymin compare``: compare_runs, the table, the plot
- ``extremes``: the extremes suite (converge or say why)
- ``overrides``: ``--set KEY=VALUE`` solver settings for every scene a tool runs
"""
