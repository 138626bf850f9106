"""Deprecated: ``python -m energymin.extremes`` is now ``python -m energymin.verify.extremes``.

Kept for one release so that existing scripts keep working; it warns and runs the same suite.
"""

import sys
import warnings

from energymin.verify.extremes import main

if __name__ == "__main__":
    warnings.warn("python -m energymin.extremes is deprecated; use python -m energymin.verify.extremes",
                  DeprecationWarning, stacklevel=1)
    print("note: python -m energymin.extremes is deprecated; use python -m energymin.verify.extremes",
          file=sys.stderr)
    sys.exit(main())
