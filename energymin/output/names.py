"""The names in an output folder (../docs, interface.md), in one place: its files and
the columns of its tables.

This module imports nothing, so that :mod:`energymin.app.sweep` can name the sweep
table without loading numpy (a sweep worker pins its BLAS threads first).
"""

SUMMARY_FILE = "summary.json"
PROFILE_FILE = "profile.csv"
TIMESERIES_FILE = "timeseries.csv"
RESULT_FILE = "result.npz"
SWEEP_FILE = "sweep.csv"
PHASE_MAP_FILE = "phase_map.png"
CHECKPOINT_FILE = "checkpoint.npz"
#: A kinetics run's shapes as a time series: the PVD collection and the folder of its frames.
SERIES_FILE = "series.pvd"
SERIES_FOLDER = "series"
#: Layout of result.npz: 2 adds (saved shapes, nodes) arrays beside the flat keys of 1.
RESULT_FORMAT = 2
#: The marker file energymin writes into every folder it writes (JSON; see
#: :func:`energymin.output.folders.folder_info`).
MARKER_FILE = ".energymin"

#: Columns of profile.csv, in order (one row per node, pole -> edge): arclength s (nm),
#: radius r (nm), height z (nm), tangent angle psi (rad), mean curvature H (1/nm),
#: spontaneous curvature C (1/nm), bound-linker fraction phi (empty without linkers).
#: The same columns, in the same order, are a saved shape of a kinetics run
#: (result.npz, checkpoint.npz).
PROFILE_COLUMNS = ("s", "r", "z", "psi", "H", "C", "phi")
#: Columns profile.csv must provide; the others may be absent (written empty).
PROFILE_REQUIRED = ("s", "r", "z")
#: Columns of timeseries.csv for kinetics runs, in order: what the time loop writes
#: (:func:`energymin.output.runs.write_kinetics_run`), followed by one
#: ``energy_<term>`` column (pN nm) per modelled energy term.  Units: t in s, lengths
#: in nm, C_pole in 1/nm, energy in pN nm, max_abs_psi in rad.
TIMESERIES_COLUMNS = (
    "step",
    "t",
    "pole_height",
    "z_max",
    "phi_pole",
    "C_pole",
    "energy",
    "overhang",
    "neck_radius",
    "iterations",
    "substeps",
    "converged",
    "max_abs_psi",
    "event",
)
