"""``python -m energymin``: the command line, :func:`energymin.app.cli.main`."""

from energymin.app.cli import main
import sys

sys.exit(main())
