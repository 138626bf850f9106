"""Parameter sweeps: many ordinary runs of one base scene, on one machine or a Dask cluster.

A sweep file (TOML)::

    name = "fig4"                               # optional (default: the file stem)
    base = "../wt_bud/wt_bud.toml"              # relative to the sweep file, or an inline [base] table
    [grid]                                      # product grid: dotted scene key -> list of values
    "linkers.zeta" = [0.01, 0.1, 1.0]
    "lipids.preset" = ["wt", "fast", "slow"]
    [[points]]                                  # optional explicit points, added to the grid
    "linkers.zeta" = 10.0
    "lipids.preset" = "wt"

Everything is validated before anything runs (each point's scene through
:func:`energymin.scene.with_changes`); a problem raises :class:`SweepError`
(a :class:`~energymin.scene.SceneError`) naming the sweep file, the point and the key.

:func:`run_sweep` writes each point as an ordinary run folder ``DIR/<name>``
(static: :func:`energymin.app.run.run_scene`; kinetics: :func:`energymin.app.simulate.run_kinetics`)
and ``DIR/sweep.csv`` (one row per point, rewritten atomically after each finished
point). Points run through the :mod:`concurrent.futures` interface: a local
``ProcessPoolExecutor`` (spawned workers, BLAS threads pinned to 1), or a
``distributed.Client(address).get_executor()`` when a scheduler address is given.

Resume: a point whose folder holds a converged summary.json made from the scene the
sweep asks for now is done and is not rerun; failed and missing points, and points
(or kinetics checkpoints) made from another scene (an edited base scene, other point
values), are (re)run, and the user is told how many and why. sweep.csv is rebuilt
from the point folders on start, so an interrupted sweep loses no finished point.
``overwrite=True`` (``--overwrite``) discards an existing sweep folder instead.

Faults: the sweep folder is locked while the sweep runs (a second sweep into it
fails at once, :class:`energymin.output.folders.OutputError`); each point's writer locks its own
folder; local workers die with the parent process (``PR_SET_PDEATHSIG`` on Linux, a
watchdog thread elsewhere), so a killed sweep leaves no worker writing behind it.

This module imports neither numpy nor energymin's solver at import time, so a
spawned worker can pin the BLAS threads before numpy loads.
"""

from __future__ import annotations

import concurrent.futures
import ctypes
import hashlib
import itertools
import logging
import multiprocessing
import numbers
import os
import re
import secrets
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from energymin.output.progress import Progress
from energymin.output.names import SUMMARY_FILE, SWEEP_FILE

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

__all__ = [
    "SweepError",
    "Point",
    "Sweep",
    "load_sweep",
    "sweep_from_dict",
    "point_folder_name",
    "run_point",
    "run_sweep",
    "check_scheduler",
    "collect_rows",
    "SWEEP_FILE",
    "RESULT_COLUMNS",
    "BLAS_ENV",
]

#: Columns of sweep.csv after the parameter columns.
RESULT_COLUMNS = (
    "status", "reason", "converged", "overhang", "first_overhang_t", "neck_radius",
    "z_max", "phi_pole", "stop_reason", "wall_time_s", "folder",
)
#: Environment variables set to 1 in each local worker before numpy is imported.
BLAS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_TOP_KEYS = ("name", "base", "grid", "points")
_MAX_NAME = 180


def _scene_error_cls():
    from energymin.scene import SceneError  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    return SceneError


def _make_sweep_error():
    SceneError = _scene_error_cls()

    class SweepError(SceneError):
        """A sweep file that cannot be used; the message names the file, the point and the key."""

        def __init__(self, source, key, message):
            self.source = str(source)
            self.key = key
            self.allowed = message
            self.problem = None
            self.value = None
            ValueError.__init__(self, f"{self.source}: {message}")

    SweepError.__module__ = __name__
    return SweepError


def _sweep_error_cls():
    cls = globals().get("SweepError")
    if cls is None:
        cls = globals()["SweepError"] = _make_sweep_error()
    return cls


def __getattr__(name):
    # SweepError subclasses SceneError, whose module imports numpy; it is created on
    # first use so that importing this module (in a spawned worker) does not.
    if name == "SweepError":
        return _sweep_error_cls()
    raise AttributeError(name)


def _error(source, key, message):
    return _sweep_error_cls()(source, key, message)


# ---------------------------------------------------------------------------
# Sweep files
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Point:
    """One point of a sweep: its own changes, the effective parameter values, its scene."""

    changes: dict
    params: dict
    scene: object
    folder: str


@dataclass(frozen=True)
class Sweep:
    """A validated sweep."""

    name: str
    source: str
    base: object
    keys: tuple
    points: tuple = field(default_factory=tuple)


def _fmt_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        return repr(float(v))
    return str(v)


def point_folder_name(changes) -> str:
    """A safe folder name from a point's changes: ``key=value`` joined by ``__``."""
    text = "__".join(f"{k}={_fmt_value(v)}" for k, v in changes.items()) or "base"
    text = re.sub(r"[^A-Za-z0-9._=+-]", "_", text)
    text = text.lstrip(".") or "point"
    if len(text) > _MAX_NAME:
        digest = hashlib.sha1(text.encode()).hexdigest()[:10]
        text = text[: _MAX_NAME - 11] + "_" + digest
    return text


def _effective(scene_dict, dotted):
    parts = dotted.split(".")
    cur = scene_dict
    for p in parts:
        if not isinstance(cur, dict) or p not in cur:
            return None
        cur = cur[p]
    return None if isinstance(cur, dict) else cur


def _check_value(source, where, key, value):
    if isinstance(value, (dict, list)):
        raise _error(source, key, f"{where}: {key}: a sweep value must be a number, string or boolean, "
                                  f"not {'a table' if isinstance(value, dict) else 'an array'}")


def sweep_from_dict(d, source="<dict>", base_dir=None, default_name="sweep") -> Sweep:
    """Validate a sweep given as a dict (the TOML layout); see the module docstring."""
    from energymin.scene import SceneError, load_scene, scene_from_dict, scene_to_dict, with_changes  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    if not isinstance(d, dict):
        raise _error(source, None, "a sweep file must be a table")
    for k in d:
        if k not in _TOP_KEYS:
            raise _error(source, k, f"unknown key {k!r}; allowed: {', '.join(_TOP_KEYS)}")
    name = d.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise _error(source, "name", "name must be a non-empty string")
    base = d.get("base")
    if base is None:
        raise _error(source, "base", "missing base: a scene file path (relative to the sweep file) "
                                     "or an inline [base] table")
    try:
        if isinstance(base, str):
            path = Path(base)
            if not path.is_absolute() and base_dir is not None:
                path = Path(base_dir) / path
            base_scene = load_scene(path)
        elif isinstance(base, dict):
            base_scene = scene_from_dict(base, source=f"{source} [base]", default_name=name)
        else:
            raise _error(source, "base", "base must be a scene file path or a [base] table")
    except SceneError as err:
        if type(err).__name__ == "SweepError":
            raise
        raise _error(source, "base", f"base scene: {err}") from None

    grid = d.get("grid", {})
    if not isinstance(grid, dict):
        raise _error(source, "grid", "[grid] must be a table of dotted scene key -> list of values")
    for k, vals in grid.items():
        if not isinstance(vals, list) or not vals:
            raise _error(source, f"grid.{k}", f"[grid] {k}: must be a non-empty list of values")
        for v in vals:
            _check_value(source, "[grid]", k, v)
    explicit = d.get("points", [])
    if not isinstance(explicit, list) or not all(isinstance(p, dict) for p in explicit):
        raise _error(source, "points", "[[points]] must be an array of tables (dotted key -> value)")
    for i, p in enumerate(explicit):
        if not p:
            raise _error(source, f"points[{i}]", f"[[points]] #{i + 1} is empty")
        for k, v in p.items():
            _check_value(source, f"[[points]] #{i + 1}", k, v)

    changes_list = []
    if grid:
        keys = list(grid)
        for combo in itertools.product(*(grid[k] for k in keys)):
            changes_list.append(("grid point", dict(zip(keys, combo))))
    for i, p in enumerate(explicit):
        changes_list.append((f"[[points]] #{i + 1}", dict(p)))
    if not changes_list:
        raise _error(source, "grid", "nothing to sweep: give a [grid] table and/or [[points]]")

    all_keys: list = []
    for _, ch in changes_list:
        all_keys.extend(k for k in ch if k not in all_keys)

    points = []
    seen = {}
    names = set()
    for where, ch in changes_list:
        label = point_folder_name(ch)
        for k in ch:
            if str(k).count(".") != 1:
                raise _error(source, k, f"{where} {label}: key {k!r}: must be a dotted scene key \"table.key\"")
        try:
            scene = with_changes(base_scene, ch)
        except SceneError as err:
            raise _error(source, err.key, f"{where} {label}: key {err.key or '?'}: {err}") from None
        sd = scene_to_dict(scene)
        params = {k: _effective(sd, k) for k in all_keys}
        ident = tuple((k, repr(params[k])) for k in all_keys)
        if ident in seen:
            continue  # the same point twice (grid and [[points]])
        seen[ident] = True
        folder = label
        n = 2
        while folder in names:
            folder = f"{label}__{n}"
            n += 1
        names.add(folder)
        points.append(Point(changes=ch, params=params, scene=scene, folder=folder))
    return Sweep(name=name, source=source, base=base_scene, keys=tuple(all_keys), points=tuple(points))


def load_sweep(path) -> Sweep:
    """Read and validate a sweep TOML file (raises :class:`SweepError`)."""
    source = os.fspath(path)
    try:
        with open(source, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise _error(source, None, "sweep file not found") from None
    except IsADirectoryError:
        raise _error(source, None, "is a directory, not a sweep file") from None
    except OSError as exc:
        raise _error(source, None, f"cannot read the sweep file: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _error(source, None, f"not UTF-8 text ({_encoding_hint(raw)}byte {exc.start}); "
                                   "TOML files are UTF-8: convert it, e.g. iconv -t UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _error(source, None, f"TOML syntax error: {exc}") from None
    except RecursionError:
        raise _error(source, None, "arrays or tables nested too deeply to be a sweep file") from None
    return sweep_from_dict(data, source=source, base_dir=Path(source).parent,
                           default_name=Path(source).stem or "sweep")


def _encoding_hint(raw):
    """A guess at the encoding of bytes that are not UTF-8 (from a byte-order mark)."""
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return "UTF-16, from its byte-order mark; "
    if raw[:4] in (b"\xff\xfe\x00\x00", b"\x00\x00\xfe\xff"):
        return "UTF-32, from its byte-order mark; "
    return ""


#: How long ``check_scheduler`` waits for a scheduler to answer, s.
SCHEDULER_TIMEOUT = 10.0
_ADDRESS = re.compile(r"^(?:(tcp|tls|ws|wss|ucx|inproc)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})/?$")


def check_scheduler(address, timeout=None):
    """Validate a dask.distributed scheduler address and connect to it once.

    Called before the sweep folder is made, so that a bad address writes
    nothing and fails in seconds, not after distributed's 30 s default.

    Parameters
    ----------
    address : str
        ``[protocol://]host:port``, protocol one of tcp, tls, ws, wss, ucx,
        inproc (tcp by default), port 1 to 65535.
    timeout : float, optional
        Seconds to wait for the scheduler (default :data:`SCHEDULER_TIMEOUT`).

    Raises
    ------
    SweepError
        The address is malformed, dask.distributed is not installed, or no
        scheduler answered within ``timeout`` (the message names
        ``--scheduler`` and the address).
    """
    timeout = SCHEDULER_TIMEOUT if timeout is None else timeout
    text = str(address).strip()
    m = _ADDRESS.match(text)
    if m is None or not 1 <= int(m.group(3)) <= 65535:
        raise _error("--scheduler", None, f"{address!r}: not a scheduler address; expected "
                                           "[tcp://]host:port with a port in 1..65535 (e.g. tcp://10.0.0.5:8786)")
    try:
        from distributed import Client  # lazy: dask is an optional extra
    except ImportError:
        raise _error("--scheduler", None, f"{text}: needs dask.distributed, an optional extra: "
                                           "pip install 'energymin[dask]'") from None
    # distributed logs each failed attempt at length; the one line below says it all.
    quiet = [logging.getLogger(n) for n in ("distributed", "distributed.client", "distributed.comm")]
    levels = [lg.level for lg in quiet]
    try:
        for lg in quiet:
            lg.setLevel(logging.CRITICAL)
        try:
            client = Client(text, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise _error("--scheduler", None, f"{text}: no scheduler answered within {timeout:g} s "
                                               f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})"
                         ) from None
        client.close()
    finally:
        for lg, lvl in zip(quiet, levels):
            lg.setLevel(lvl)


# ---------------------------------------------------------------------------
# One point (runs in a worker)
# ---------------------------------------------------------------------------


def _pin_blas():
    """One BLAS thread (before numpy is imported in a spawned worker)."""
    for var in BLAS_ENV:
        os.environ[var] = "1"


#: prctl option: the signal a process gets when its parent thread exits (linux/prctl.h).
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid, use_prctl=True, poll_s=0.5):
    """Make this process end when the process ``parent_pid`` (its parent) ends.

    On Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through ctypes: the kernel kills
    this process as soon as the thread that started it exits (the thread that called
    :func:`run_sweep`, which waits in it until the pool is shut down). Elsewhere, or
    when prctl is unavailable, a daemon thread polls ``os.getppid()`` every
    ``poll_s`` seconds. Either way, a parent that died before this ran is caught by
    comparing ``os.getppid()`` with ``parent_pid``.
    """

    armed = False
    if use_prctl and sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent_pid:  # the parent is already gone
        os._exit(1)
    if not armed:

        def watch():
            while os.getppid() == parent_pid:
                time.sleep(poll_s)
            os.kill(os.getpid(), signal.SIGKILL)

        threading.Thread(target=watch, name="energymin-parent-watchdog", daemon=True).start()


def _init_worker(parent_pid, use_prctl=True):
    """Local worker initializer: one BLAS thread, and die with the sweep's process."""
    _pin_blas()
    _die_with_parent(parent_pid, use_prctl)


def _row_from_summary(summary) -> dict:
    ev = summary.get("events") or {}
    converged = bool(summary.get("converged"))
    reason = ""
    if not converged:
        reason = ev.get("stop_reason") or summary.get("message") or "not converged"
        if not str(reason).lower().startswith("not converged"):
            reason = f"not converged: {reason}"
    return {
        "status": "done" if converged else "failed",
        "reason": reason,
        "converged": converged,
        "overhang": summary.get("overhang"),
        "first_overhang_t": ev.get("first_overhang_t"),
        "neck_radius": summary.get("neck_radius"),
        "z_max": summary.get("z_max"),
        "phi_pole": summary.get("phi_pole"),
        "stop_reason": ev.get("stop_reason", ""),
        "wall_time_s": summary.get("wall_time_s"),
    }


def run_point(scene_dict, folder) -> dict:
    """Run one point into ``folder`` with the ordinary writer; return its sweep.csv figures.

    Never raises: an exception is returned as ``status = "failed"`` with its reason.
    Module level, and imports energymin lazily, so that process pools and Dask can run it.
    """
    t0 = time.perf_counter()
    try:
        from threadpoolctl import threadpool_limits  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

        from energymin.scene import scene_from_dict  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

        scene = scene_from_dict(scene_dict)
        with threadpool_limits(1):
            if scene.time is None:
                from energymin.app.run import run_scene  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

                _, summary = run_scene(scene, folder, overwrite=True)
            else:
                from energymin.app.simulate import run_kinetics  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

                # the sweep discarded checkpoints of other scenes before submitting
                _, summary = run_kinetics(scene, folder, resume=True, progress=False, overwrite=True)
        row = _row_from_summary(summary)
        row["wall_time_s"] = time.perf_counter() - t0
        return row
    except Exception as exc:  # recorded, never stops the sweep
        return {"status": "failed", "reason": f"{type(exc).__name__}: {exc}",
                "wall_time_s": time.perf_counter() - t0}


# ---------------------------------------------------------------------------
# The sweep
# ---------------------------------------------------------------------------


def _base_row(sweep, point, outdir):
    row = dict(point.params)
    row.update({c: None for c in RESULT_COLUMNS})
    row["folder"] = point.folder
    return row


def collect_rows(sweep, outdir) -> list:
    """sweep.csv rows rebuilt from the point folders (pending where a folder is missing)."""
    from energymin.output import formats  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    outdir = Path(outdir)
    rows = []
    for p in sweep.points:
        row = _base_row(sweep, p, outdir)
        summ = outdir / p.folder / SUMMARY_FILE
        if summ.is_file():
            try:
                row.update(_row_from_summary(formats.read_json(summ)))
            except (OSError, ValueError) as exc:
                row.update(status="failed", reason=f"unreadable summary.json: {exc}")
        else:
            row["status"] = "pending"
        rows.append(row)
    return rows


def _write_table(outdir, sweep, rows):
    from energymin.output import formats  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    path = Path(outdir) / SWEEP_FILE
    tmp = path.with_name(f".{SWEEP_FILE}.tmp-{secrets.token_hex(4)}")  # unique per write
    try:
        formats.write_csv_table(tmp, rows, list(sweep.keys) + list(RESULT_COLUMNS))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _clean_leftovers(outdir):
    """Remove what killed writers left in the sweep folder (the caller holds its lock).

    Staging folders of point writers that have exited (:func:`energymin.output.folders.remove_stale_staging`:
    never one whose writer may still run) and temporary copies of sweep.csv (only the
    sweep's own process writes those).
    """
    from energymin.output import folders  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    folders.remove_stale_staging(outdir)
    for p in Path(outdir).glob(f".{SWEEP_FILE}.tmp-*"):
        if p.is_file():
            p.unlink(missing_ok=True)


def _stale_points(sweep, outdir):
    """Remove point folders and checkpoints made from another scene than the sweep asks now.

    Each point folder's summary.json scene, and a kinetics point's checkpoint
    (:func:`energymin.output.checkpoint.checkpoint_problem`), is compared with the point's scene.
    Only what energymin wrote is removed. Returns (count, an example reason or None).
    """
    from energymin.output import folders, formats, provenance  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)
    from energymin.scene import scene_to_dict  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    count, example = 0, None
    for p in sweep.points:
        folder = Path(outdir) / p.folder
        want = scene_to_dict(p.scene)
        reason = None
        if (folder / SUMMARY_FILE).is_file() and folders.folder_info(folder) is not None:
            try:
                made = formats.read_json(folder / SUMMARY_FILE).get("scene")
            except (OSError, ValueError, AttributeError):
                made = None
            diff = provenance.scene_differences(made, want) if isinstance(made, dict) else ["no scene recorded"]
            if diff:
                reason = f"{p.folder}: {diff[0]}" + (f" (and {len(diff) - 1} more)" if len(diff) > 1 else "")
                folders.remove_owned(folder)
        if p.scene.time is not None:
            from energymin.output.checkpoint import checkpoint_problem, work_folder  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

            work = work_folder(folder)
            if folders.folder_info(work) is not None:
                problem = checkpoint_problem(work, p.scene)
                if problem is not None:
                    reason = reason or f"{work.name}: checkpoint {problem}"
                    folders.remove_owned(work)
        if reason is not None:
            count += 1
            example = example or reason
    return count, example


def _local_executor(workers):
    return concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
        initializer=_init_worker, initargs=(os.getpid(),),
    )


def run_sweep(sweep, outdir, workers=None, scheduler=None, progress=True, say=None, overwrite=False):
    """Run the points of a sweep that are not done yet; return the sweep.csv rows.

    Parameters
    ----------
    sweep : Sweep
    outdir : path
        The sweep folder (created): one run folder per point and sweep.csv. An
        existing one must be an energymin sweep folder (or empty); it is continued,
        or replaced with ``overwrite`` (:func:`energymin.output.folders.check_output_dir`, else
        :class:`energymin.output.folders.OutputError` before anything runs). It is locked while
        the sweep runs.
    workers : int, optional
        Local process-pool size (default ``os.cpu_count()``); ignored with ``scheduler``.
    scheduler : str, optional
        Address of a dask.distributed scheduler (``tcp://host:port``); the points run
        on its workers, which must see ``outdir`` (a shared file system).
    progress : bool
        A progress line on stderr (only on a terminal).
    say : callable, optional
        Called with one-line messages.
    overwrite : bool
        Discard an existing energymin sweep folder (only what energymin wrote in it)
        and start again.
    """
    from energymin.output import folders  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    say = say or (lambda msg: None)
    outdir = folders._output_path(outdir)
    with folders.claim_output_dir(outdir, overwrite=overwrite, kind="sweep", resume=not overwrite):
        return _run_sweep_locked(sweep, outdir, workers, scheduler, progress, say, overwrite)


def _run_sweep_locked(sweep, outdir, workers, scheduler, progress, say, overwrite):
    from energymin.output import folders  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)
    from energymin.scene import scene_to_dict  # lazy: a worker pins BLAS threads before numpy loads (_pin_blas)

    client = None
    if scheduler:
        from distributed import Client  # lazy: dask is an optional extra

        client = Client(scheduler)  # before anything is written
    try:
        if overwrite and folders.check_output_dir(outdir, overwrite=True, kind="sweep") == "replace":
            old = folders._sibling_name(outdir.parent, outdir.name, "old")
            os.rename(outdir, old)
            left = folders.remove_owned(old)
            say(f"--overwrite: discarded the sweep in {outdir}"
                + (f" (kept {old.name}: it holds {', '.join(left)})" if left else ""))
        outdir.mkdir(parents=True, exist_ok=True)
        if folders.folder_info(outdir) is None or folders.folder_info(outdir)["marker"] is None:
            folders.mark_folder(outdir, "sweep")
        _clean_leftovers(outdir)
        stale, example = _stale_points(sweep, outdir)
        if stale:
            say(f"{stale} point(s) recomputed: made from another scene than the sweep asks now "
                f"(e.g. {example})")
        rows = collect_rows(sweep, outdir)
        _write_table(outdir, sweep, rows)
        todo = [i for i, r in enumerate(rows) if r["status"] != "done"]
        say(f"sweep {sweep.name}: {len(rows)} points, {len(rows) - len(todo)} already done, {len(todo)} to run")
        if not todo:
            return rows

        if client is not None:
            executor = client.get_executor(pure=False)
            say(f"running on the Dask scheduler {scheduler}")
        else:
            workers = workers or os.cpu_count() or 1
            executor = _local_executor(min(workers, len(todo)))
            say(f"running on {min(workers, len(todo))} local worker process(es)")
        bar = Progress(len(todo), progress, unit="point", label=f"sweep {sweep.name}")
        failed = 0
        try:
            futures = {}
            for i in todo:
                p = sweep.points[i]
                # a failed point's old folder is replaced atomically when it reruns
                futures[executor.submit(run_point, scene_to_dict(p.scene), str(outdir / p.folder))] = i
            for fut in concurrent.futures.as_completed(futures):
                i = futures[fut]
                try:
                    result = fut.result()
                except BaseException as exc:  # a crashed worker: record, go on
                    if isinstance(exc, KeyboardInterrupt):
                        raise
                    result = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
                rows[i].update(result)
                _write_table(outdir, sweep, rows)
                failed += rows[i]["status"] != "done"
                bar.update(failed=failed)
        except BaseException:
            if client is None:
                executor.shutdown(wait=False, cancel_futures=True)
            raise
        else:
            executor.shutdown(wait=True)
        finally:
            bar.close()
        return rows
    finally:
        if client is not None:
            client.close()
