"""The error a scene that cannot be used raises, and how its values are shown.

Every problem with a scene file or scene dict raises :class:`SceneError`,
whose message names the file, the dotted key (``membrane.kappa``) and what is
allowed there. :func:`toml_repr` and :func:`type_name` render the offending
value and its type in those messages as the file would spell them.
"""

import math
import numbers
from typing import Mapping

__all__ = ["SceneError", "toml_repr", "type_name"]

_NOVALUE = object()


class SceneError(ValueError):
    """A scene file or scene dict that cannot be used.

    Parameters
    ----------
    source : str
        The file path, or ``"<dict>"`` for scenes built from a dict.
    key : str or None
        Dotted name of the offending entry (``"membrane.kappa"``), a table
        name (``"pole"``), or ``None`` when the whole file is at fault
        (missing file, TOML syntax error).
    allowed : str
        Human-readable text of what is allowed there, e.g.
        ``"a number > 0 (pN nm)"``.
    problem : str, optional
        What is wrong, when the value alone does not say it.
    value : object, optional
        The offending value as read.

    Notes
    -----
    ``str(err)`` reads like
    ``tether.toml: membrane.kappa = -1.0: must be a number > 0 (pN nm)``.
    """

    def __init__(self, source, key, allowed, problem=None, value=_NOVALUE):
        self.source = str(source)
        self.key = key
        self.allowed = allowed
        self.problem = problem
        self.value = None if value is _NOVALUE else value
        parts = [self.source]
        if key is not None:
            label = key
            if value is not _NOVALUE:
                label += " = " + toml_repr(value)
            parts.append(label)
        if value is not _NOVALUE:
            tail = f"must be {allowed}"
        else:
            tail = f"allowed: {allowed}"
        if problem:
            tail = f"{problem}; {tail}"
        parts.append(tail)
        super().__init__(": ".join(parts))


def type_name(value) -> str:
    """The kind of a value read from TOML, as an error message names it.

    Parameters
    ----------
    value : object
        A value as :mod:`tomllib` (or a dict built by hand) gives it.

    Returns
    -------
    str
        ``"a boolean"``, ``"a string"``, ``"a table"``, ``"an array"``,
        ``"an integer"``, ``"a float"``, ``"null"`` or ``"a <type>"``.
    """
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, (list, tuple)):
        return "an array"
    if isinstance(value, numbers.Integral):
        return "an integer"
    if isinstance(value, numbers.Real):
        return "a float"
    if value is None:
        return "null"
    return f"a {type(value).__name__}"


def toml_repr(value) -> str:
    """Render a value roughly as it would appear in a TOML file.

    Parameters
    ----------
    value : object
        A value as read, or a choice of a string key.

    Returns
    -------
    str
        ``true``, ``"paper"`` (quoted), ``370.26``, ``nan``, ``{...}``,
        ``[...]``, ``null``; anything else as its ``repr``, cut to 40
        characters.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, Mapping):
        return "{...}" if value else "{}"
    if isinstance(value, (list, tuple)):
        return "[...]" if value else "[]"
    if value is None:
        return "null"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
