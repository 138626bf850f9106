"""A result's numbers as plain Python values and as a pandas table.

Each result class, :class:`~energymin.solvers.equilibrium.Equilibrium`,
:class:`~energymin.verify.bvp.BvpResult` and the kinetics
:class:`~energymin.app.simulate.Run`, has two methods built on this module:

* ``to_dict()``: every number of the result as plain Python (bool, int,
  float, str, None, and lists and dicts of them), so that ``json.dumps``
  writes it and ``json.loads`` gives back the same floats bit for bit.
  Arrays become lists; a non-finite float becomes None (JSON has no NaN).
* ``to_frame()``: the result's table (a profile, one row per node; a time
  series, one row per step) as a pandas DataFrame.

pandas is an optional extra (``pip install 'energymin[pandas]'``): it is
imported by ``to_frame()`` only, and without it ``to_frame()`` raises an
ImportError that names the extra.
"""

import math
import numbers
import os
from collections.abc import Mapping

import numpy

__all__ = ["plain", "data_frame", "PANDAS_EXTRA"]

#: How to install what ``to_frame()`` needs.
PANDAS_EXTRA = "pip install 'energymin[pandas]'"


def plain(value):
    """``value`` with numpy arrays and scalars turned into plain Python, recursively.

    The one conversion for to_dict() and for the JSON files of an output folder
    (:func:`energymin.output.formats.to_jsonable` is this function).

    Parameters
    ----------
    value : None, bool, str, number, numpy array or scalar, path, or a mapping,
        list, tuple or set of these

    Returns
    -------
    None, bool, int, float, str, list or dict
        Arrays, tuples and sets become lists, mapping keys become str, numpy
        scalars Python numbers, paths str; a float that is NaN or infinite
        becomes None.

    Raises
    ------
    TypeError
        For anything else, a complex number included (naming its type).
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, numpy.bool_):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        x = float(value)
        return x if math.isfinite(x) else None
    if isinstance(value, numpy.ndarray):
        return [plain(v) for v in value.tolist()] if value.ndim else plain(value.item())
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [plain(v) for v in value]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if not isinstance(value, numbers.Complex) and hasattr(value, "item") and callable(value.item):
        return plain(value.item())  # other numpy-like scalars
    raise TypeError(f"a value of type {type(value).__name__} has no plain (JSON) form")


def _pandas():
    try:
        import pandas  # lazy: pandas is an optional extra, needed by to_frame() only
    except ImportError as exc:
        raise ImportError(f"to_frame() needs pandas, an optional extra of energymin: {PANDAS_EXTRA}") from exc
    return pandas


def data_frame(data):
    """A pandas DataFrame of ``data``: columns (name -> (n,) values) or rows (list of dicts).

    Raises
    ------
    ImportError
        Without pandas, naming the extra (:data:`PANDAS_EXTRA`).
    """
    return _pandas().DataFrame(data)
