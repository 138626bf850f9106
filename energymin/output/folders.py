"""Output folders: what energymin may write or replace, and writing them safely.

A run writes one folder (see docs / interface: ``summary.json``, ``profile.csv`` and,
for kinetics runs, ``timeseries.csv`` and ``result.npz``). The folder is written
atomically with :func:`atomic_output_dir`: readers see either the finished folder or
none (or the previous run, untouched, if the new one failed).

Every folder energymin writes carries a marker file
(:data:`~energymin.output.names.MARKER_FILE`); an existing path is replaced only when
it is an energymin folder holding nothing else and the caller asked (``overwrite``),
by one rule, :func:`check_output_dir`, that the command line applies before solving
and the writer again before writing (docs/reliability.md). One writer at a time per
folder (:func:`output_lock`). Refusals raise :class:`OutputError` (exit 2 on the
command line).
"""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import os
import re
import secrets
import shutil
import socket
from pathlib import Path
from typing import Iterator

from energymin import __version__
from energymin.output.formats import read_json, write_json
from energymin.output.names import (
    CHECKPOINT_FILE, MARKER_FILE, PHASE_MAP_FILE, PROFILE_FILE, RESULT_FILE, SERIES_FILE, SERIES_FOLDER,
    SUMMARY_FILE, SWEEP_FILE, TIMESERIES_FILE,
)

try:
    import fcntl
except ImportError:  # Windows: output folders are not locked
    fcntl = None

__all__ = [
    "OutputError",
    "folder_info",
    "check_output_dir",
    "claim_output_dir",
    "output_lock",
    "lock_path",
    "mark_folder",
    "remove_stale_staging",
    "remove_owned",
    "writer_record",
    "writer_gone",
    "atomic_output_dir",
    "output_file_problem",
]

#: Version of the marker's layout.
MARKER_FORMAT = 1
#: The kinds of folder, by family: a run folder may replace a run folder only, etc.
_FAMILY = {"run": "run", "bvp": "run", "kinetics": "run", "partial": "partial", "sweep": "sweep"}
#: Files energymin writes into run folders (also those of releases without the marker).
_RUN_FILES = frozenset({
    SUMMARY_FILE, PROFILE_FILE, TIMESERIES_FILE, RESULT_FILE, "shape.ply", "shape.glb", "shape.vtk",
    "first_overhang.ply", "profile.png", "curvature.png", "timecourse.png", "shapes.png", SERIES_FILE,
})
#: A kinetics run's series folder holds only its frames (energymin.output.series).
_SERIES_FRAME = re.compile(r"^shape_[0-9]{4,}\.vtu$")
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
    if name == SERIES_FOLDER and info["family"] == "run":  # its own only while it holds only frames
        return _is_series_folder(path / name)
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


def _is_series_folder(sub: Path) -> bool:
    """A run folder's ``series/`` holding nothing but frames energymin writes."""
    if sub.name != SERIES_FOLDER or sub.is_symlink() or not sub.is_dir():
        return False
    return all(_SERIES_FRAME.match(n) and (sub / n).is_file() and not (sub / n).is_symlink() for n in _listdir(sub))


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
            if _STAGING.match(name) or (info["family"] == "run" and _is_series_folder(sub)):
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
