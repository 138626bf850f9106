"""The application: a static run, a kinetics run, sweeps and the command line."""
