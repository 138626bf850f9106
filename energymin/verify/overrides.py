"""``--set KEY=VALUE`` options: solver settings for every scene a tool runs.

One parser for every command that takes them: the extremes suite
(``python -m energymin.verify.extremes --set ...``) and the measuring scripts
of benchmarks/ (through benchmarks/measurement.py).

* :func:`parse_overrides` - ``["solver.method=newton"]`` as dotted scene
  changes (``{"solver.method": "newton"}``), checked against the scene schema;
* :func:`check_overrides` - the same check for changes already parsed.
"""

import tomllib

from energymin.scene import SceneError, with_changes
from energymin.verify.reference_problems import tether

__all__ = ["parse_overrides", "check_overrides"]


def _value(text):
    """A TOML value (``1e-7``, ``true``, ``"x"``) or, failing that, the bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_overrides(items):
    """``["solver.gtol=1e-7", "solver.method=lbfgs"]`` -> ``{"solver.gtol": 1e-7, ...}``.

    Parameters
    ----------
    items : sequence of str
        ``KEY=VALUE`` with a dotted scene key (docs/scenes.md); the value
        is read as TOML (numbers, booleans, quoted strings) or else as a
        bare string.

    Returns
    -------
    dict of str -> value
        In the order given; a key given twice keeps its last value.

    Raises
    ------
    ValueError
        An item without ``=``, or a key or value the scene schema refuses
        (the message names the option and the key).
    """
    out = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set: KEY=VALUE with a dotted scene key, e.g. solver.gtol=1e-7 (got {item!r})")
        out[key.strip()] = _value(raw.strip())
    check_overrides(out)
    return out


def check_overrides(changes):
    """Raise ValueError if the dotted ``changes`` do not apply to a scene (checked on the tether).

    Parameters
    ----------
    changes : Mapping of str -> value
    """
    if not changes:
        return
    try:
        with_changes(tether(50), dict(changes))
    except SceneError as exc:
        raise ValueError(f"--set: {exc}") from None
