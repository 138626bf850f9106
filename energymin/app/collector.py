"""The cyclic garbage collector in a command-line process: its modules left out of its scans.

A command such as ``energymin run`` imports some 1,100 modules (numpy, scipy,
autograd, matplotlib, trimesh and energymin's own) whose ~85,000 objects live
until the process exits. CPython's collector scans all of them in each full
collection: during the imports, during the solve, and again while the
interpreter shuts down. The command-line process (:func:`command_process`,
called by ``python -m energymin`` and the ``energymin`` script) therefore
imports a command's modules with the collector off and then freezes
(:func:`gc.freeze`) what is loaded, so that the collections after it scan only
the objects made after it; the collector is on again while the command works.
docs/performance.md ("Cold start") has the measurement.

Called from Python (``energymin.app.cli.main([...])``, the tests), nothing
changes: freezing there would keep a long-lived process's garbage of the time
for good.
"""

from __future__ import annotations

import contextlib
import gc

__all__ = ["command_process", "command_imports"]

#: True in a process that runs one command and exits (set by :func:`command_process`).
_ONE_COMMAND = False


def command_process():
    """Mark this process as one that runs a single command and then exits."""
    global _ONE_COMMAND
    _ONE_COMMAND = True


@contextlib.contextmanager
def command_imports():
    """Around a command's imports: the collector off while they load, what they loaded frozen after.

    Only in a process marked by :func:`command_process`; elsewhere it does
    nothing. The collector is left as it was found (on, unless the caller
    had turned it off).
    """
    if not _ONE_COMMAND:
        yield
        return
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        gc.freeze()
        if was_enabled:
            gc.enable()
