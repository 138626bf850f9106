"""The names of the files in an output folder (../docs, interface.md), in one place.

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
#: The marker file energymin writes into every folder it writes (JSON; see io.folder_info).
MARKER_FILE = ".energymin"
