"""Progress of a long run (a kinetics run's steps, a sweep's points) on stderr.

On a terminal or in a Jupyter notebook it is a tqdm bar (tqdm.auto: a text bar
or a notebook widget) with the rate and the time left. Anywhere else (a log
file, a pipe, a batch job's output) a bar's carriage returns would make one
unreadable line, so it prints a plain line every ``every`` of the work (5% by
default) and at the end, each with the time so far and the time left.
"""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


def _in_notebook():
    """True inside a Jupyter kernel (where tqdm.auto draws a widget)."""
    return "ipykernel" in sys.modules


class Progress:
    """Report ``total`` units of work as they are done.

    Parameters
    ----------
    total : int
        Units of work (steps, points); nothing is shown for 0.
    enabled : bool
        False shows nothing (``--quiet``).
    unit : str
        What a unit is ("step", "point"), for the bar and the lines.
    label : str
        Shown before the bar or at the start of each line.
    stream : file, optional
        Where to write (default sys.stderr, looked up when the object is made).
    every : float
        In line mode, the fraction of the work between two lines, in (0, 1].
    initial : int
        Units already done (a resumed run); the time left is estimated from the
        units done here.
    """

    def __init__(self, total, enabled=True, unit="step", label="", stream=None, every=0.05, initial=0):
        self.total = int(total)
        self.initial = int(initial)
        self.stream = sys.stderr if stream is None else stream
        self.unit, self.label = unit, label
        self.enabled = bool(enabled) and self.total > 0
        self.start = time.perf_counter()
        self.done = self.initial
        self.every = float(every)
        self._next_line = (int(self.initial / self.total / self.every + 1e-9) + 1) * self.every if self.total else 1.0
        self._bar = None
        if self.enabled and (_isatty(self.stream) or _in_notebook()):
            from tqdm.auto import tqdm  # lazy: only when a bar is drawn (start-up time)

            self._bar = tqdm(total=self.total, initial=self.initial, unit=unit, desc=label or None,
                             file=self.stream, dynamic_ncols=True, leave=True)

    def update(self, n=1, **status):
        """Count ``n`` more units done; ``status`` (name=value) is shown beside the bar."""
        self.done += n
        if not self.enabled:
            return
        text = "  ".join(f"{k} {_fmt(v)}" for k, v in status.items() if v is not None)
        if self._bar is not None:
            if text:
                self._bar.set_postfix_str(text, refresh=False)
            self._bar.update(n)
            return
        frac = self.done / self.total
        if frac + 1e-12 >= self._next_line or self.done >= self.total:
            while self._next_line <= frac + 1e-12:
                self._next_line += self.every
            elapsed = time.perf_counter() - self.start
            here = self.done - self.initial
            left = elapsed * (self.total - self.done) / here if here else float("nan")
            head = f"{self.label}: " if self.label else ""
            self.stream.write(f"{head}{self.done}/{self.total} {self.unit}s ({100 * frac:3.0f}%), "
                              f"{_clock(elapsed)} so far, {_clock(left)} left" + (f"; {text}" if text else "") + "\n")
            self.stream.flush()

    def close(self):
        """End the bar (a line mode report has nothing to close)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _isatty(stream):
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or not a file
        return False


def _fmt(value):
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _clock(seconds):
    if seconds != seconds:  # nan
        return "?"
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"
