"""Output folders and the file formats of a run.

A run writes one folder (see docs / interface: ``summary.json``, ``profile.csv`` and,
for kinetics runs, ``timeseries.csv`` and ``result.npz``). The folder is written
atomically with :func:`atomic_output_dir`: readers see either the finished folder or
none (or the previous run, untouched, if the new one failed).

Output folders (docs/reliability.md): every folder energymin writes carries a marker
file (:data:`MARKER_FILE`); an existing path is replaced only when it is an energymin
folder holding nothing else and the caller asked (``overwrite``), by one rule,
:func:`check_output_dir`, that the command line applies before solving and the
writer again before writing. One writer at a time per folder (:func:`output_lock`).
Refusals raise :class:`OutputError` (exit 2 on the command line).

Formats
-------
* JSON: indent 2, keys in insertion order, numpy scalars and arrays converted to
  Python, non-finite floats (NaN, +-inf) written as ``null`` (strict JSON).
* CSV: comma separated, one header line. Floats are written with ``repr``, the
  shortest string that reads back to the same double, so a write/read round trip is
  exact to the bit. NaN and ``None`` are written as an empty field and read back as
  NaN; infinities as ``inf`` / ``-inf``. Booleans are written ``true`` / ``false``.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import math
import os
import re
import secrets
import shutil
import socket
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

import numpy as np

from energymin import __version__
from energymin.output.names import (
    CHECKPOINT_FILE, MARKER_FILE, PHASE_MAP_FILE, PROFILE_FILE, RESULT_FILE, SUMMARY_FILE, SWEEP_FILE,
    TIMESERIES_FILE,
)

try:
    import fcntl
except ImportError:  # Windows: output folders are not locked
    fcntl = None

__all__ = [
    "PROFILE_COLUMNS",
    "TIMESERIES_COLUMNS",
    "SUMMARY_FILE",
    "PROFILE_FILE",
    "TIMESERIES_FILE",
    "RESULT_FILE",
    "MARKER_FILE",
    "OutputError",
    "folder_info",
    "check_output_dir",
    "claim_output_dir",
    "output_lock",
    "lock_path",
    "mark_folder",
    "remove_stale_staging",
    "remove_owned",
    "scene_differences",
    "writer_record",
    "writer_gone",
    "atomic_output_dir",
    "to_jsonable",
    "write_json",
    "read_json",
    "write_profile_csv",
    "read_profile",
    "write_csv_table",
    "write_timeseries_csv",
    "read_csv_table",
    "SavedRun",
    "read_run",
]

#: Columns of profile.csv, in order (one row per node, pole -> edge).
PROFILE_COLUMNS = ("s", "r", "z", "psi", "H", "C", "phi")
#: Columns profile.csv must provide; the others may be absent (written empty).
PROFILE_REQUIRED = ("s", "r", "z")
#: Columns of timeseries.csv for kinetics runs, in order.
TIMESERIES_COLUMNS = (
    "t",
    "pole_height",
    "z_max",
    "phi_pole",
    "C_pole",
    "energy",
    "overhang",
    "neck_radius",
    "converged",
)



# --------------------------------------------------------------------------------------
# Output folders: the one rule, the marker, the lock, the atomic writer
# --------------------------------------------------------------------------------------
#: Version of the marker's layout.
MARKER_FORMAT = 1
#: The kinds of folder, by family: a run folder may replace a run folder only, etc.
_FAMILY = {"run": "run", "bvp": "run", "kinetics": "run", "partial": "partial", "sweep": "sweep"}
#: Files energymin writes into run folders (also those of releases without the marker).
_RUN_FILES = frozenset({
    SUMMARY_FILE, PROFILE_FILE, TIMESERIES_FILE, RESULT_FILE, "shape.ply", "shape.glb", "shape.vtk",
    "first_overhang.ply", "profile.png", "curvature.png", "timecourse.png", "shapes.png",
})
#: Files of a kinetics work folder (OUTDIR.partial); the second is the temporary name of
#: releases before unique temporary names.
_PARTIAL_FILES = frozenset({CHECKPOINT_FILE, CHECKPOINT_FILE + ".tmp.npz"})
_SWEEP_FILES = frozenset({SWEEP_FILE, PHASE_MAP_FILE})
_HEX = r"[0-9a-f]{8}"
#: Temporary files of energymin's writers inside a folder (figures, checkpoints, sweep.csv).
_TEMP_FILE = re.compile(rf"^\.[A-Za-z0-9_.]+\.tmp-{_HEX}(\.png|\.npz)?$")
_STAGING = re.compile(rf"^\.(?P<name>.+)\.(?P<tag>tmp|old)-{_HEX}$")
_LOCK = re.compile(r"^\..+\.lock$")


class OutputError(Exception):
    """An output path energymin may not use as asked (the command line exits 2).

    ``str(err)`` names the path, says what is wrong and what to do, e.g.
    ``out: holds files that are not an energymin output (notes.txt); energymin deletes
    nothing it did not write: choose a new or empty folder``.

    Attributes
    ----------
    path : pathlib.Path
        The folder or file at fault.
    problem : str
        What is wrong.
    hint : str
        What to do about it.
    """

    def __init__(self, path, problem, hint=""):
        self.path = Path(path)
        self.problem = problem
        self.hint = hint
        super().__init__(f"{self.path}: {problem}" + (f"; {hint}" if hint else ""))


def _output_path(outdir) -> Path:
    """``outdir`` as an absolute path with a real last name (``.`` becomes the folder's name)."""
    return Path(os.path.abspath(os.fspath(outdir)))


def _listdir(path: Path) -> list[str]:
    try:
        return sorted(os.listdir(path))
    except OSError as exc:
        raise OutputError(path, f"cannot be read ({exc.strerror})", "check its permissions") from None


def _read_marker(path: Path) -> dict | None:
    """The marker of a folder (a dict with an "energymin" key), or None."""
    try:
        with open(path / MARKER_FILE, encoding="utf-8") as fh:
            marker = json.load(fh)
    except (OSError, ValueError):
        return None
    return marker if isinstance(marker, dict) and "energymin" in marker else None


def folder_info(path) -> dict | None:
    """What energymin folder ``path`` is, or None when it is not recognisably one.

    A folder is recognised by the marker file (:data:`MARKER_FILE`, written by every
    energymin writer since it was introduced) or, for folders of earlier releases, by
    its content: a ``summary.json`` object carrying energymin's ``"version"`` and
    ``"scene"`` keys (a run folder), a ``sweep.csv`` whose header has the ``status``
    and ``folder`` columns (a sweep folder), or only checkpoint files (a kinetics work
    folder).

    Returns
    -------
    dict or None
        ``{"kind": "run" | "bvp" | "kinetics" | "partial" | "sweep", "family": "run" |
        "partial" | "sweep", "files": set of names the writer listed (empty for earlier
        releases), "marker": the marker dict or None}``.
    """
    path = Path(path)
    if os.path.islink(path) or not path.is_dir():
        return None
    marker = _read_marker(path)
    if marker is not None and marker.get("kind") in _FAMILY:
        kind = marker["kind"]
        files = marker.get("files") or []
        return {"kind": kind, "family": _FAMILY[kind], "marker": marker,
                "files": {f for f in files if isinstance(f, str)}}
    try:
        entries = set(os.listdir(path))
    except OSError:
        return None
    if SUMMARY_FILE in entries:
        try:
            summary = read_json(path / SUMMARY_FILE)
        except (OSError, ValueError):
            summary = None
        if isinstance(summary, dict) and "version" in summary and "scene" in summary:
            return {"kind": "run", "family": "run", "marker": None, "files": set()}
    if "sweep.csv" in entries:
        try:
            with open(path / "sweep.csv", newline="", encoding="utf-8") as fh:
                header = next(csv.reader(fh), [])
        except (OSError, ValueError):
            header = []
        if "status" in header and "folder" in header:
            return {"kind": "sweep", "family": "sweep", "marker": None, "files": set()}
    if entries and entries <= _PARTIAL_FILES:
        return {"kind": "partial", "family": "partial", "marker": None, "files": set()}
    return None


def _owned(path: Path, name: str, info: dict) -> bool:
    """Whether the entry ``name`` of the energymin folder ``path`` is energymin's own."""
    if name == MARKER_FILE or name in info["files"] or _TEMP_FILE.match(name):
        return True
    family = info["family"]
    if family == "run":
        return name in _RUN_FILES
    if family == "partial":
        return name in _PARTIAL_FILES
    # a sweep folder: sweep.csv, the phase map, point folders, their work folders,
    # staging folders and lock files of point writers
    if name in _SWEEP_FILES or _LOCK.match(name):
        return True
    sub = path / name
    if _STAGING.match(name) and sub.is_dir() and not sub.is_symlink():
        return True
    sub_info = folder_info(sub)
    return sub_info is not None and sub_info["family"] in ("run", "partial") and not _foreign(sub, sub_info)


def _foreign(path: Path, info: dict) -> list[str]:
    """The entries of an energymin folder that energymin did not write (sorted)."""
    return [n for n in _listdir(path) if not _owned(path, n, info)]


def _examples(names, k=5):
    return ", ".join(names[:k]) + (f" and {len(names) - k} more" if len(names) > k else "")


def check_output_dir(outdir, overwrite=False, kind="run", resume=False) -> str:
    """The one rule for an output path; raises :class:`OutputError` when it may not be used.

    The command line calls it before solving and :func:`atomic_output_dir` again
    before it writes, so the check and the write cannot disagree. Allowed:

    * a path that does not exist yet (its parent folders are created when writing);
    * an existing empty folder (it is replaced by the finished one);
    * an existing energymin folder of the same family (:func:`folder_info`) holding
      nothing energymin did not write, when ``overwrite`` is true (it is replaced;
      with ``resume`` it is continued and nothing in it is deleted).

    Refused: a file, a symbolic link, the current folder or one that contains it, a
    folder holding anything else (the user's files), an energymin folder of another
    kind (a sweep folder as a run's output), and an energymin folder without
    ``overwrite``.

    Parameters
    ----------
    outdir : path
    overwrite : bool
        The user asked to replace an existing energymin folder (``--overwrite``).
    kind : {"run", "bvp", "kinetics", "partial", "sweep"}
        What will be written there.
    resume : bool
        An existing energymin folder of the same family is to be continued, not
        replaced (a sweep folder).

    Returns
    -------
    str
        ``"absent"``, ``"empty"``, ``"replace"`` or ``"resume"``.
    """
    path = _output_path(outdir)
    family = _FAMILY[kind]
    parent = path.parent
    if os.path.lexists(parent) and not parent.is_dir():
        raise OutputError(parent, "exists and is not a folder", "choose another output path")
    if not os.path.lexists(path):
        return "absent"
    if os.path.islink(path):
        raise OutputError(path, f"is a symbolic link (to {os.readlink(path)}); energymin does not "
                                "write through or replace links", "give a new folder name")
    if not path.is_dir():
        raise OutputError(path, "exists and is not a folder; energymin never replaces a file",
                          "choose a new folder name")
    real, cwd = path.resolve(), Path.cwd().resolve()
    if real == cwd or real in cwd.parents:
        where = "is the current folder" if real == cwd else "contains the current folder"
        raise OutputError(path, f"{where}; energymin cannot replace it",
                          "write into a new folder, e.g. -o NAME_out")
    entries = _listdir(path)
    if not entries:
        return "empty"
    info = folder_info(path)
    if info is None:
        raise OutputError(path, f"holds files that are not an energymin output ({_examples(entries)})",
                          "energymin deletes nothing it did not write: choose a new or empty folder")
    if info["family"] != family:
        raise OutputError(path, f"is an energymin {info['kind']} folder, not a {kind} output",
                          "choose another folder")
    if resume:
        return "resume"
    foreign = _foreign(path, info)
    if foreign:
        raise OutputError(path, f"is an energymin output folder but also holds files energymin did not "
                                f"write ({_examples(foreign)})",
                          "move them out or choose another folder; nothing was deleted")
    if not overwrite:
        raise OutputError(path, f"already holds an energymin {info['kind']} output",
                          "add --overwrite (overwrite=True from Python) to replace it, or choose "
                          "another folder")
    return "replace"


# -- who wrote a staging folder, and is it still running? ------------------------------
def _start_time(pid: int) -> int | None:
    """The start time of process ``pid`` (clock ticks since boot; Linux), or None."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    if fields and fields[0] == "Z":  # a zombie has exited
        return -1
    try:
        return int(fields[19])
    except (IndexError, ValueError):
        return None


def writer_record() -> dict:
    """This process as the writer of a folder: pid, host and (Linux) start time."""
    return {"pid": os.getpid(), "host": socket.gethostname(), "start": _start_time(os.getpid())}


def writer_gone(record) -> bool:
    """True when the process of a :func:`writer_record` has certainly exited.

    False when it may still run: on another host (cannot tell), or a live process
    with that pid (and, where known, the same start time, so a reused pid is not
    mistaken for the writer).
    """
    if not isinstance(record, dict) or record.get("host") != socket.gethostname():
        return False
    pid = record.get("pid")
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        pass
    start = _start_time(pid)
    if start == -1:
        return True
    return start is not None and record.get("start") is not None and start != record["start"]


# -- the lock beside an output folder ---------------------------------------------------
_HELD: dict = {}  # lock path -> [fd, depth, pid]: re-entrant within a process


def lock_path(outdir) -> Path:
    """The lock file of an output folder: ``<parent>/.<name>.lock``."""
    path = _output_path(outdir)
    return path.parent / f".{path.name}.lock"


def _acquire(lock: Path, outdir: Path) -> int:
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(outdir, f"cannot create its lock file {lock.name} in {lock.parent} "
                                      f"({exc.strerror})", "check that the folder is writable") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = os.read(fd, 200).decode("utf-8", "replace").split()
            except OSError:
                holder = []
            os.close(fd)
            who = f" (pid {holder[0]} on {holder[1]})" if len(holder) >= 2 else ""
            raise OutputError(outdir, f"another energymin process{who} is writing it",
                              "wait for that run to finish, or choose another folder") from None
        # The file may have been unlinked by its previous holder between open and flock.
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(lock))
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
            return fd
        os.close(fd)


@contextlib.contextmanager
def output_lock(outdir) -> Iterator[Path]:
    """Hold the lock of an output folder (an ``flock`` on ``<parent>/.<name>.lock``).

    One writer at a time per output folder: a second process raises
    :class:`OutputError` at once (it does not wait). Re-entrant within a process.
    The lock file is removed when released; the kernel releases the lock of a killed
    process. The parent folder must exist. Without ``fcntl`` (Windows) nothing is
    locked.
    """
    path = _output_path(outdir)
    lock = lock_path(path)
    key = str(lock)
    held = _HELD.get(key)
    if fcntl is None or (held is not None and held[2] == os.getpid()):
        if held is not None:
            held[1] += 1
        try:
            yield lock
        finally:
            if held is not None:
                held[1] -= 1
        return
    fd = _acquire(lock, path)
    _HELD[key] = [fd, 1, os.getpid()]
    try:
        yield lock
    finally:
        del _HELD[key]
        with contextlib.suppress(FileNotFoundError):
            os.unlink(lock)
        os.close(fd)


def remove_owned(path) -> list[str]:
    """Delete what energymin wrote in the energymin folder ``path``, then the folder.

    Anything else is left where it is, and so is the folder then; returns the names
    left (empty when the folder is gone).
    """
    path = Path(path)
    info = folder_info(path)
    if info is None:
        return _listdir(path)
    left = []
    for name in _listdir(path):
        if name == MARKER_FILE or not _owned(path, name, info):
            if name != MARKER_FILE:
                left.append(name)
            continue
        sub = path / name
        if sub.is_dir() and not sub.is_symlink():
            if _STAGING.match(name):
                shutil.rmtree(sub, ignore_errors=True)
            else:
                left.extend(f"{name}/{n}" for n in remove_owned(sub))
        else:
            with contextlib.suppress(FileNotFoundError):
                sub.unlink()
    if not left:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path / MARKER_FILE)
        with contextlib.suppress(OSError):
            os.rmdir(path)
    return left


def remove_stale_staging(parent, name=None) -> list[Path]:
    """Remove staging folders ``parent/.<name>.tmp-*`` / ``.old-*`` left by killed writers.

    A staging folder is removed only when nobody holds the lock of its output folder
    (or this process does) and, for a ``tmp`` folder, its writer record says the
    writer has exited (or it is empty). An ``old`` folder (a previous run moved aside
    while it was being replaced) loses only what energymin wrote. ``name=None`` looks
    at every output folder in ``parent``. Returns the folders removed.
    """
    parent = Path(parent)
    removed = []
    try:
        entries = sorted(os.listdir(parent))
    except OSError:
        return removed
    for entry in entries:
        m = _STAGING.match(entry)
        if m is None or (name is not None and m["name"] != name):
            continue
        staging = parent / entry
        if staging.is_symlink() or not staging.is_dir():
            continue
        try:
            with output_lock(parent / m["name"]):
                if m["tag"] == "tmp":
                    marker = _read_marker(staging)
                    if marker is not None and writer_gone(marker.get("writer")):
                        shutil.rmtree(staging, ignore_errors=True)
                    elif not os.listdir(staging):
                        os.rmdir(staging)
                    else:
                        continue
                elif remove_owned(staging):
                    continue
        except (OutputError, OSError):
            continue
        removed.append(staging)
    return removed


def _write_marker(folder: Path, kind: str, state: str, files=()) -> None:

    write_json(folder / MARKER_FILE, {
        "energymin": __version__, "format": MARKER_FORMAT, "kind": kind, "state": state,
        "writer": writer_record(), "files": sorted(files),
    })


def mark_folder(folder, kind) -> None:
    """Write the marker into a folder energymin fills in place (a sweep or work folder)."""
    _write_marker(Path(folder), kind, "open")


def _make_parents(path: Path) -> list[Path]:
    """Create the missing parents of ``path``; return those created, outermost first."""
    missing = []
    p = path.parent
    while not os.path.lexists(p):
        missing.append(p)
        p = p.parent
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(path, f"cannot create its parent folder ({exc.strerror})",
                          "choose a writable location") from None
    return missing[::-1]


@contextlib.contextmanager
def claim_output_dir(outdir, overwrite=False, kind="run", resume=False) -> Iterator[Path]:
    """Check an output path and hold its lock for a whole run (solve and write).

    The command line wraps every solve in this, so a second run on the same folder
    exits 2 at once and a refused path is refused before anything is solved. Raises
    :class:`OutputError` (see :func:`check_output_dir`). Parent folders it created
    are removed again when the block fails before the output folder exists.
    """
    path = _output_path(outdir)
    check_output_dir(path, overwrite, kind, resume)  # before creating anything
    created = _make_parents(path)
    try:
        with output_lock(path):
            check_output_dir(path, overwrite, kind, resume)
            yield path
    finally:
        if not os.path.lexists(path):
            for p in reversed(created):
                with contextlib.suppress(OSError):
                    os.rmdir(p)


def _canonical(obj):
    """``obj`` as plain JSON values (what a JSON write and read would give back)."""
    return json.loads(json.dumps(to_jsonable(obj), allow_nan=False))


def scene_differences(old: Mapping, new: Mapping, prefix: str = "") -> list[str]:
    """Where two scene dicts (:func:`energymin.scene.scene_to_dict`) differ.

    Returns
    -------
    list of str
        One ``"dotted.key: old -> new"`` per differing leaf (``absent`` for a missing
        key or table), sorted; empty when the scenes are the same.
    """
    old, new = _canonical(old), _canonical(new)
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, "absent"), new.get(key, "absent")
        dotted = f"{prefix}{key}"
        if isinstance(a, dict) and isinstance(b, dict):
            out.extend(scene_differences(a, b, dotted + "."))
        elif a != b:
            out.append(f"{dotted}: {json.dumps(a) if a != 'absent' else a} -> "
                       f"{json.dumps(b) if b != 'absent' else b}")
    return out


def _make_sibling_dir(parent: Path, name: str, tag: str) -> Path:
    """Create a new, empty directory ``parent/.<name>.<tag>-<random>`` (respects umask)."""
    for _ in range(100):
        path = parent / f".{name}.{tag}-{secrets.token_hex(4)}"
        try:
            os.mkdir(path)
        except FileExistsError:
            continue
        return path
    raise FileExistsError(f"could not create a temporary directory in {parent}")


def _sibling_name(parent: Path, name: str, tag: str) -> Path:
    """A name ``parent/.<name>.<tag>-<random>`` that does not exist yet."""
    for _ in range(100):
        path = parent / f".{name}.{tag}-{secrets.token_hex(4)}"
        if not os.path.lexists(path):
            return path
    raise FileExistsError(f"could not find a free name in {parent}")


@contextlib.contextmanager
def atomic_output_dir(outdir: str | os.PathLike, overwrite: bool = False,
                      kind: str = "run") -> Iterator[Path]:
    """Write an output folder atomically, replacing only what energymin wrote.

    Under the folder's lock (:func:`output_lock`), checks ``outdir`` with
    :func:`check_output_dir` (the same rule the command line applies before solving;
    :class:`OutputError` before yielding if it may not be used), removes staging
    folders of killed writers, and yields a new staging folder
    ``<parent>/.<name>.tmp-<random>`` (same parent, hence same filesystem) holding a
    marker with this writer's pid and host. Write the run's files into it. On normal
    exit the marker is completed (kind, version, the files written), the rule is
    checked again, and the staging folder is renamed to ``outdir``: over an empty
    folder, or, with ``overwrite`` and an energymin folder there, after moving the old
    one aside (put back if the move fails), which then loses only the files
    energymin wrote. On an exception inside the block the staging folder is deleted,
    ``outdir`` is left exactly as it was, and the exception propagates.

    Parameters
    ----------
    outdir : path
    overwrite : bool
        Replace an existing energymin folder of the same family. Whatever its value, a
        folder that is not recognisably energymin's is never replaced.
    kind : {"run", "bvp", "kinetics", "sweep"}
        Recorded in the marker.
    """
    path = _output_path(outdir)
    check_output_dir(path, overwrite, kind)
    _make_parents(path)
    parent, name = path.parent, path.name
    with output_lock(path):
        check_output_dir(path, overwrite, kind)
        remove_stale_staging(parent, name)
        tmp = _make_sibling_dir(parent, name, "tmp")
        try:
            _write_marker(tmp, kind, "writing")
            yield tmp
            _write_marker(tmp, kind, "complete", [n for n in os.listdir(tmp) if n != MARKER_FILE])
            if check_output_dir(path, overwrite, kind) == "replace":
                old = _sibling_name(parent, name, "old")
                os.rename(path, old)
                try:
                    os.rename(tmp, path)
                except BaseException:
                    os.rename(old, path)  # put the previous run back
                    raise
                remove_owned(old)  # anything written there meanwhile stays, in the old folder
            else:
                try:
                    os.rename(tmp, path)  # absent, or over an empty folder
                except OSError as exc:
                    if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
                        raise
                    raise OutputError(path, "changed while energymin was writing it",
                                      "run again") from None
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise


def output_file_problem(path, figure=False) -> str | None:
    """Why ``path`` cannot be used as an output file (a phrase), or None.

    Checked before any work by the commands that take an output file
    (``bench --plot/--markdown``, ``compare --plot/--json``).

    Parameters
    ----------
    path : str or os.PathLike
        The file to be written.
    figure : bool
        The file is a matplotlib figure: its suffix must name a format
        matplotlib writes (``.png``, ``.pdf``, ``.svg``, ...).
    """
    p = Path(path)
    if p.is_dir():
        return "is a folder, expected a file name"
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        return f"folder {parent} does not exist"
    if figure:
        # Imported here: the formats are matplotlib's, and io is read by
        # commands that draw nothing.
        from matplotlib.backend_bases import FigureCanvasBase  # lazy: matplotlib only when a figure is written (start-up time)

        formats = sorted(FigureCanvasBase.get_supported_filetypes())
        if p.suffix.lstrip(".").lower() not in formats:
            return (f"a figure file name must end in one of .{', .'.join(formats)} "
                    f"(got {p.suffix or 'no suffix'})")
    return None


# --------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------
def to_jsonable(obj: Any) -> Any:
    """Convert ``obj`` to plain JSON types.

    numpy scalars/arrays -> Python numbers/lists, tuples/sets -> lists, Paths -> str,
    non-finite floats -> None. Mapping keys are converted to str.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()] if obj.ndim else to_jsonable(obj.item())
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, complex):
        raise TypeError(f"cannot write complex number {obj!r} to JSON")
    if hasattr(obj, "item") and callable(obj.item):  # other numpy-like scalars
        return to_jsonable(obj.item())
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable")


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as pretty JSON (indent 2, keys in insertion order) to ``path``."""
    path = Path(path)
    text = json.dumps(to_jsonable(obj), indent=2, sort_keys=False, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")
    return path


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file (``null`` stays ``None``)."""
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


# --------------------------------------------------------------------------------------
# CSV cells
# --------------------------------------------------------------------------------------
def _format_cell(value: Any) -> str:
    """One CSV cell: exact floats (repr), empty for None/NaN, true/false for bools."""
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return ""
        return repr(x)  # shortest round-trip repr: 'inf', '-inf', '-0.0', '1e-05', ...
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return _format_cell(value.item())
    return str(value)


_TRUE = {"true"}
_FALSE = {"false"}


def _parse_column(values: Sequence[str]) -> np.ndarray:
    """Type a column of CSV strings.

    All cells int literals (no empty cells) -> int array; all true/false -> bool
    array (float 1/0/NaN if some cells are empty); all numeric or empty -> float
    array with NaN for empty cells; anything else -> str array.
    """
    stripped = [v.strip() for v in values]
    nonempty = [v for v in stripped if v != ""]
    has_empty = len(nonempty) != len(stripped)
    if not nonempty:
        return np.full(len(stripped), np.nan)
    low = [v.lower() for v in nonempty]
    if all(v in _TRUE or v in _FALSE for v in low):
        if not has_empty:
            return np.array([v.lower() in _TRUE for v in stripped], dtype=bool)
        return np.array(
            [np.nan if v == "" else (1.0 if v.lower() in _TRUE else 0.0) for v in stripped]
        )
    if not has_empty:
        try:
            return np.array([int(v) for v in stripped], dtype=np.int64)
        except (ValueError, OverflowError):
            pass
    try:
        return np.array([np.nan if v == "" else float(v) for v in stripped], dtype=float)
    except ValueError:
        return np.array(values, dtype=str)


def _read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise ValueError(f"{path}: empty CSV file (no header)") from None
        header = [h.strip() for h in header]
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if not row:
                continue  # tolerate a trailing blank line
            if len(row) != len(header):
                raise ValueError(
                    f"{path}, line {lineno}: {len(row)} fields, header has {len(header)}"
                )
            rows.append(row)
    if len(set(header)) != len(header):
        raise ValueError(f"{path}: duplicate column names in header {header}")
    return header, rows


# --------------------------------------------------------------------------------------
# Profile table
# --------------------------------------------------------------------------------------
def write_profile_csv(
    path: str | os.PathLike, columns: Mapping[str, Any]
) -> Path:
    """Write profile.csv: header ``s,r,z,psi,H,C,phi``, one row per node pole -> edge.

    ``columns`` maps names to (n,) arrays. ``s``, ``r`` and ``z`` are required; any other
    column of :data:`PROFILE_COLUMNS` that is missing or ``None`` (typically ``phi``
    without linkers) is written as empty fields. Columns not in PROFILE_COLUMNS are
    appended after the standard ones, in the order given. Values are written exactly
    (shortest round-trip repr); NaN is written as an empty field.
    """
    path = Path(path)
    missing = [c for c in PROFILE_REQUIRED if columns.get(c) is None]
    if missing:
        raise ValueError(f"profile for {path}: missing required column(s) {missing}")
    names = list(PROFILE_COLUMNS) + [c for c in columns if c not in PROFILE_COLUMNS]
    n = None
    data: dict[str, np.ndarray | None] = {}
    for name in names:
        col = columns.get(name)
        if col is None:
            data[name] = None
            continue
        arr = np.asarray(col, dtype=float)
        if arr.ndim != 1:
            raise ValueError(f"profile column {name!r} must be 1-D, got shape {arr.shape}")
        if n is None:
            n = arr.shape[0]
        elif arr.shape[0] != n:
            raise ValueError(
                f"profile column {name!r} has {arr.shape[0]} values, expected {n}"
            )
        data[name] = arr
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(names)
        for i in range(n or 0):
            writer.writerow(
                ["" if data[c] is None else _format_cell(data[c][i]) for c in names]
            )
    return path


def read_profile(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read profile.csv into a dict of name -> (n,) float arrays.

    Every column of the file is returned (so all of PROFILE_COLUMNS for a file written
    by :func:`write_profile_csv`). Empty fields read as NaN: a profile without linkers
    has ``phi`` present as an all-NaN array (test with ``np.isnan(p["phi"]).all()``).
    Raises ValueError if ``s``, ``r`` or ``z`` is missing or a value is not a number.
    """
    path = Path(path)
    header, rows = _read_csv(path)
    missing = [c for c in PROFILE_REQUIRED if c not in header]
    if missing:
        raise ValueError(f"{path}: not a profile table, missing column(s) {missing}")
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        try:
            out[name] = np.array(
                [np.nan if row[j].strip() == "" else float(row[j]) for row in rows],
                dtype=float,
            )
        except ValueError as exc:
            raise ValueError(f"{path}: column {name!r}: {exc}") from None
    return out


# --------------------------------------------------------------------------------------
# Generic tables (timeseries.csv, sweep.csv)
# --------------------------------------------------------------------------------------
def write_csv_table(
    path: str | os.PathLike,
    rows: Iterable[Mapping[str, Any]],
    columns: Sequence[str] | None = None,
) -> Path:
    """Write a list of row dicts as CSV.

    ``columns`` fixes the column order; a row key not in ``columns`` is an error, a
    missing key (or None/NaN) is an empty field. With ``columns=None`` the columns are
    the union of the rows' keys in first-seen order. Cells are formatted as described
    in the module docstring (exact floats, true/false, empty for missing).
    """
    path = Path(path)
    rows = list(rows)
    if columns is None:
        cols: list[str] = []
        for row in rows:
            cols.extend(k for k in row if k not in cols)
    else:
        cols = list(columns)
        known = set(cols)
        for i, row in enumerate(rows):
            extra = [k for k in row if k not in known]
            if extra:
                raise ValueError(
                    f"{path}: row {i} has keys {extra} not among the columns {cols}"
                )
    if len(set(cols)) != len(cols):
        raise ValueError(f"{path}: duplicate column names {cols}")
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(cols)
        for row in rows:
            writer.writerow([_format_cell(row.get(c)) for c in cols])
    return path


def write_timeseries_csv(
    path: str | os.PathLike,
    rows: Iterable[Mapping[str, Any]],
    columns: Sequence[str] | None = None,
) -> Path:
    """Write timeseries.csv (one row dict per step).

    ``columns=None`` means :data:`TIMESERIES_COLUMNS` followed by any other keys the
    rows carry (first-seen order). See :func:`write_csv_table`.
    """
    rows = list(rows)
    if columns is None:
        cols = list(TIMESERIES_COLUMNS)
        for row in rows:
            cols.extend(k for k in row if k not in cols)
        columns = cols
    return write_csv_table(path, rows, columns)


def read_csv_table(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a CSV table into a dict of column name -> array (header order).

    Column types are inferred: int (all cells int literals), bool (all true/false;
    float 1/0/NaN if some cells are empty), float (numbers, empty -> NaN), else str.
    """
    path = Path(path)
    header, rows = _read_csv(path)
    return {name: _parse_column([row[j] for row in rows]) for j, name in enumerate(header)}


# --------------------------------------------------------------------------------------
# Reading a finished run
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SavedRun:
    """A finished run folder as read back from disk by :func:`read_run`."""

    path: Path
    summary: dict
    profile: dict  # name -> (n,) float arrays, see read_profile
    timeseries: dict | None = None  # column -> array, when timeseries.csv exists

    @property
    def scene(self) -> dict:
        """The scene dict stored in summary.json (empty dict if absent)."""
        return self.summary.get("scene") or {}

    @property
    def name(self) -> str:
        """The scene's name, or the folder name."""
        return str(self.scene.get("name") or self.path.name)

    @property
    def converged(self) -> bool | None:
        return self.summary.get("converged")


def read_run(outdir: str | os.PathLike) -> SavedRun:
    """Load summary.json, profile.csv (and timeseries.csv if present) of a run folder.

    Raises FileNotFoundError naming the folder when it does not exist or is not a run
    folder (summary.json or profile.csv missing).
    """
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise FileNotFoundError(f"run folder {outdir} does not exist or is not a folder")
    missing = [f for f in (SUMMARY_FILE, PROFILE_FILE) if not (outdir / f).is_file()]
    if missing:
        raise FileNotFoundError(
            f"{outdir} is not an energymin run folder: missing {', '.join(missing)}"
        )
    summary = read_json(outdir / SUMMARY_FILE)
    if not isinstance(summary, dict):
        raise ValueError(f"{outdir / SUMMARY_FILE}: expected a JSON object")
    profile = read_profile(outdir / PROFILE_FILE)
    ts_path = outdir / TIMESERIES_FILE
    timeseries = read_csv_table(ts_path) if ts_path.is_file() else None
    return SavedRun(path=outdir, summary=summary, profile=profile, timeseries=timeseries)
