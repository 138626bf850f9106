"""``python -m energymin``: the command line, :func:`energymin.app.cli.console`."""

from energymin.app.cli import console

console()
