"""Lose nothing, trust no stale state (issue 14): output folders, checkpoints, faults.

What is promised is in docs/reliability.md; each test below checks one promise on a
real folder, a real checkpoint or a real killed process. The scenes are tiny (30 to
40 nodes) so that the whole file stays cheap.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy
import pytest

from energymin.output import folders, formats
from energymin.output.names import MARKER_FILE
from energymin.app.cli import main

ROOT = Path(__file__).resolve().parents[1]

SMALL = """
name = "small"
[membrane]
kappa = 370.26
tension = 0.01
[mesh]
nodes = 30
[force]
value = 0.05
"""


def _tree(path):
    """Every file under ``path`` with its bytes: what 'left untouched' is checked against."""
    path = Path(path)
    return {str(p.relative_to(path)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(path.rglob("*"))}


def _scene(tmp_path, text=SMALL, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _env():
    """A subprocess environment that imports this worktree's energymin."""
    return dict(os.environ, OPENBLAS_NUM_THREADS="1",
                PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))


# ------------------------------------------------------------------ output folders
def test_users_folder_survives_run(tmp_path, capsys):
    scene = _scene(tmp_path)
    user = tmp_path / "results"
    user.mkdir()
    (user / "notes.txt").write_text("my notes")
    (user / "data").mkdir()
    (user / "data" / "x.csv").write_text("1,2\n")
    before = _tree(tmp_path)
    for extra in ([], ["--overwrite"]):
        assert main(["run", str(scene), "-o", str(user), "--quiet", *extra]) == 2
        err = capsys.readouterr().err
        assert str(user) in err and "notes.txt" in err and "not an energymin output" in err
        assert _tree(tmp_path) == before  # nothing deleted, nothing added (no lock, no staging)


def test_dot_and_the_scenes_own_folder_are_refused(tmp_path, monkeypatch, capsys):
    scene = _scene(tmp_path)
    before = _tree(tmp_path)
    assert main(["run", str(scene), "-o", str(tmp_path), "--quiet"]) == 2
    assert "scene.toml" in capsys.readouterr().err
    monkeypatch.chdir(tmp_path)
    assert main(["run", "scene.toml", "-o", ".", "--quiet", "--overwrite"]) == 2
    assert "current folder" in capsys.readouterr().err
    assert _tree(tmp_path) == before


def test_current_folder_is_refused_even_when_empty_or_energymin(tmp_path, monkeypatch):
    scene = _scene(tmp_path)
    run = tmp_path / "run"
    assert main(["run", str(scene), "-o", str(run), "--quiet"]) == 0
    monkeypatch.chdir(run)
    with pytest.raises(folders.OutputError, match="current folder"):
        folders.check_output_dir(".", overwrite=True)
    with pytest.raises(folders.OutputError, match="contains the current folder"):
        folders.check_output_dir(tmp_path, overwrite=True)
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.chdir(empty)
    with pytest.raises(folders.OutputError, match="current folder"):
        folders.check_output_dir(".")


def test_a_file_and_a_symlink_are_refused(tmp_path, capsys):
    scene = _scene(tmp_path)
    target = tmp_path / "elsewhere"
    target.mkdir()
    (tmp_path / "link").symlink_to(target)
    before = _tree(tmp_path)
    for out, words in ((scene, "not a folder"), (tmp_path / "link", "symbolic link")):
        assert main(["run", str(scene), "-o", str(out), "--quiet", "--overwrite"]) == 2
        err = capsys.readouterr().err
        assert str(out) in err and words in err
    assert main(["bvp", str(scene), "-o", str(scene), "--quiet"]) == 2  # refused before the solve
    assert str(scene) in capsys.readouterr().err
    assert _tree(tmp_path) == before


def test_overwrite_needs_the_flag_and_an_energymin_folder(tmp_path, capsys):
    scene = _scene(tmp_path)
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out), "--quiet"]) == 0
    assert folders.folder_info(out)["kind"] == "run"
    first = _tree(out)
    # again without the flag: refused before solving, the run untouched
    assert main(["run", str(scene), "-o", str(out), "--quiet", "--nodes", "24"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert _tree(out) == first
    # with the flag: replaced
    assert main(["run", str(scene), "-o", str(out), "--quiet", "--nodes", "24", "--overwrite"]) == 0
    assert json.loads((out / "summary.json").read_text())["nodes"] == 24
    # a file of the user's inside: never replaced, even with the flag
    (out / "mine.txt").write_text("keep")
    second = _tree(out)
    assert main(["run", str(scene), "-o", str(out), "--quiet", "--overwrite"]) == 2
    assert "mine.txt" in capsys.readouterr().err
    assert _tree(out) == second
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scene.toml"]


def test_empty_folder_is_used_and_earlier_releases_folders_are_recognised(tmp_path):
    scene = _scene(tmp_path)
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["run", str(scene), "-o", str(empty), "--quiet"]) == 0
    assert (empty / "summary.json").is_file()
    # A folder of a release before the marker: summary.json with "version" and "scene".
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    summary = json.loads((empty / "summary.json").read_text())
    for name in ("summary.json", "profile.csv", "shape.ply"):
        (legacy / name).write_bytes((empty / name).read_bytes())
    (legacy / "profile.png").write_bytes(b"png")  # energymin plot's figure
    assert folders.folder_info(legacy)["kind"] == "run"
    assert main(["run", str(scene), "-o", str(legacy), "--quiet", "--overwrite"]) == 0
    assert sorted(p.name for p in legacy.iterdir()) == sorted(p.name for p in empty.iterdir())
    # without the keys it is somebody else's summary.json
    other = tmp_path / "other"
    other.mkdir()
    (other / "summary.json").write_text(json.dumps({k: v for k, v in summary.items() if k != "version"}))
    assert folders.folder_info(other) is None
    with pytest.raises(folders.OutputError, match="not an energymin output"):
        folders.check_output_dir(other, overwrite=True)


def test_the_writer_refuses_a_users_folder_whatever_its_caller_says(tmp_path):
    user = tmp_path / "user"
    user.mkdir()
    (user / "thesis.tex").write_text("years of work")
    before = _tree(tmp_path)
    with pytest.raises(folders.OutputError, match="thesis.tex"):
        with folders.atomic_output_dir(user, overwrite=True) as tmp:
            (tmp / "summary.json").write_text("{}")
    assert _tree(tmp_path) == before
    # and a sweep folder is not a run's to replace
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "sweep.csv").write_text("status,folder\n")
    with pytest.raises(folders.OutputError, match="sweep folder"):
        folders.check_output_dir(sweep, overwrite=True, kind="run")


# ------------------------------------------------------------- checkpoints and resume
KINETICS = """
name = "kinetics"
[membrane]
kappa_kBT = 90.0
tension = 0.001
area = 4.0e6
[mesh]
nodes = 30
[force]
value = 5.0
[linkers]
stiffness = 0.1
density = 1e-5
zeta = 0.1
[time]
duration = 12.0
step = 2.0
checkpoint_every = 1
"""


class Crash(Exception):
    pass


def _partial_run(tmp_path, text=KINETICS, crash_at=3):
    """A kinetics run 'killed' after step ``crash_at``: OUT.partial holds its checkpoint."""
    from energymin.scene import load_scene
    from energymin.app.simulate import simulate
    from energymin.output.checkpoint import work_folder

    scene_file = _scene(tmp_path, text, "k.toml")
    out = tmp_path / "out"

    def crash(state, row):
        if state.step == crash_at:
            raise Crash

    with pytest.raises(Crash):
        simulate(load_scene(scene_file), work_folder(out), progress=False, on_step=crash)
    return scene_file, out, work_folder(out)


@pytest.mark.parametrize("edit, key", [
    (("zeta = 0.1", "zeta = 0.2"), "linkers.zeta"),
    (("step = 2.0", "step = 1.0"), "time.step"),
    (("nodes = 30", "nodes = 32"), "mesh.nodes"),
])
def test_resume_against_an_edited_scene_exits_2_naming_the_key(tmp_path, capsys, edit, key):
    scene_file, out, work = _partial_run(tmp_path)
    before = _tree(tmp_path / work.name)
    scene_file.write_text(KINETICS.replace(*edit))
    assert main(["run", str(scene_file), "-o", str(out), "--resume", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "checkpoint.npz" in err and key in err and "different scene" in err and "Traceback" not in err
    assert _tree(work) == before and not out.exists()


def test_resume_against_another_version_exits_2_naming_both(tmp_path, capsys):
    from energymin import __version__

    scene_file, out, work = _partial_run(tmp_path)
    ckpt = work / "checkpoint.npz"
    with numpy.load(ckpt) as f:
        arrays = {k: f[k] for k in f.files}
    meta = json.loads(str(arrays["meta"]))
    meta["version"] = "0.0.1"
    arrays["meta"] = numpy.array(json.dumps(meta))
    numpy.savez(ckpt, **arrays)
    assert main(["run", str(scene_file), "-o", str(out), "--resume", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "0.0.1" in err and __version__ in err and str(ckpt) in err
    assert ckpt.exists() and not out.exists()


def _zip_flag_flipped(data, field_offset, value):
    """The archive with a field of every central-directory entry set (as one
    flipped byte does): offset 8 is the flag bits (1: encrypted), 10 the
    compression method."""
    data = bytearray(data)
    at = data.find(b"PK\x01\x02")
    while at >= 0:
        data[at + field_offset:at + field_offset + 2] = value.to_bytes(2, "little")
        at = data.find(b"PK\x01\x02", at + 4)
    return bytes(data)


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty", "encrypted", "compression"])
def test_a_damaged_checkpoint_exits_2_and_the_partial_run_is_kept(tmp_path, capsys, damage):
    """Also the damage the slow fuzz test found: a flag bit that makes zipfile
    read a member as encrypted (RuntimeError), and an unknown compression method
    (NotImplementedError); both had been internal errors."""
    scene_file, out, work = _partial_run(tmp_path)
    ckpt = work / "checkpoint.npz"
    data = ckpt.read_bytes()
    ckpt.write_bytes({"truncated": data[: len(data) // 2], "garbage": os.urandom(len(data)), "empty": b"",
                      "encrypted": _zip_flag_flipped(data, 8, 1),
                      "compression": _zip_flag_flipped(data, 10, 99)}[damage])
    before = _tree(work)
    assert main(["run", str(scene_file), "-o", str(out), "--resume", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(ckpt) in err and "cannot be read" in err and "Traceback" not in err
    assert _tree(work) == before and not out.exists()
    # without --resume it is not silently discarded either
    assert main(["run", str(scene_file), "-o", str(out), "--quiet"]) == 2
    assert "unfinished run" in capsys.readouterr().err and _tree(work) == before


def test_a_rerun_beside_a_partial_run_needs_resume_or_overwrite(tmp_path, capsys):
    scene_file, out, work = _partial_run(tmp_path, crash_at=3)
    before = _tree(work)
    assert main(["run", str(scene_file), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(work) in err and "--resume" in err and "--overwrite" in err and "step 2" in err
    assert _tree(work) == before and not out.exists()
    # --overwrite discards it explicitly and starts again from t = 0
    assert main(["run", str(scene_file), "-o", str(out), "--quiet", "--overwrite"]) == 0
    assert not work.exists()
    ts = formats.read_csv_table(out / "timeseries.csv")
    assert list(ts["step"]) == list(range(7))
    # --resume beside the finished run of the same scene: nothing to do, exit 0, untouched
    done = _tree(out)
    assert main(["run", str(scene_file), "-o", str(out), "--quiet", "--resume"]) == 0
    assert _tree(out) == done


@pytest.mark.parametrize("solver", ["", 'method = "newton"', 'precondition = "hessian"', 'method = "lbfgs-newton"'])
def test_resume_continues_the_same_scene_exactly(tmp_path, solver):
    """Resumed after a crash at step 3 = uninterrupted, to the bit (same process, same BLAS),
    also under the second-order settings, whose Hessian factor a checkpoint does not hold."""
    text = KINETICS + (f"[solver]\n{solver}\n" if solver else "")
    scene_file, out, work = _partial_run(tmp_path, text=text)
    assert main(["run", str(scene_file), "-o", str(out), "--quiet", "--resume"]) == 0
    assert main(["run", str(scene_file), "-o", str(tmp_path / "ref"), "--quiet"]) == 0
    a = formats.read_csv_table(tmp_path / "ref" / "timeseries.csv")
    b = formats.read_csv_table(out / "timeseries.csv")
    for col in ("t", "pole_height", "z_max", "phi_pole", "energy"):
        assert numpy.array_equal(a[col], b[col]), col
    assert not work.exists()


def test_a_users_folder_named_like_the_work_folder_is_not_touched(tmp_path, capsys):
    scene_file = _scene(tmp_path, KINETICS, "k.toml")
    work = tmp_path / "out.partial"
    work.mkdir()
    (work / "mine.txt").write_text("keep")
    assert main(["run", str(scene_file), "-o", str(tmp_path / "out"), "--quiet", "--overwrite"]) == 2
    assert "not an energymin work folder" in capsys.readouterr().err
    assert (work / "mine.txt").read_text() == "keep" and not (tmp_path / "out").exists()


# ---------------------------------------------------------------- concurrency and faults
def _fault_rng():
    """Random kill points, reproducible with ENERGYMIN_FAULT_SEED=<seed> (printed)."""
    import random

    seed = int(os.environ.get("ENERGYMIN_FAULT_SEED", random.SystemRandom().randrange(2**32)))
    print(f"ENERGYMIN_FAULT_SEED={seed}")
    return random.Random(seed)


def _alive(pid):
    """A process that exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _children(pid):
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    kids.append(int(d.name))
            except (OSError, IndexError, ValueError):
                pass
    return kids


def _cli(*args):
    return [sys.executable, "-m", "energymin", *map(str, args)]


def test_two_runs_on_one_folder_one_wins_the_other_exits_2(tmp_path):
    scene = _scene(tmp_path, SMALL.replace("nodes = 30", "nodes = 80"))
    out = tmp_path / "out"
    procs = [subprocess.Popen(_cli("run", scene, "-o", out, "--quiet"), env=_env(), cwd=tmp_path,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = sorted((p.wait(timeout=120), p.stderr.read()) for p in procs)
    (ok, _), (lost, err) = results
    assert (ok, lost) == (0, 2), results
    assert "Traceback" not in err and str(out) in err
    assert "another energymin process" in err or "already holds an energymin run" in err
    assert json.loads((out / "summary.json").read_text())["converged"] is True
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scene.toml"]  # no lock, no staging


def test_a_folder_locked_by_another_process_exits_2_naming_it(tmp_path, capsys):
    scene = _scene(tmp_path)
    out = tmp_path / "out"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time\nfrom energymin.output import folders\n"
         f"with folders.output_lock({str(out)!r}):\n    print('locked', flush=True)\n    time.sleep(60)\n"],
        env=_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        sweep = _scene(tmp_path, SWEEP_STATIC, "sweep.toml")
        kinetics = _scene(tmp_path, KINETICS, "k.toml")
        for cmd in (["run", scene], ["run", kinetics], ["bvp", scene], ["sweep", sweep]):
            assert main([*map(str, cmd), "-o", str(out), "--quiet", "--overwrite"]) == 2, cmd
            err = capsys.readouterr().err
            assert f"pid {holder.pid}" in err and "another energymin process" in err, cmd
            assert not out.exists() and not (tmp_path / "out.partial").exists()
        (tmp_path / "sweep.toml").unlink()
        (tmp_path / "k.toml").unlink()
    finally:
        holder.kill()
        holder.wait()
    # the kernel released the lock of the killed holder: the next run proceeds
    assert main(["run", str(scene), "-o", str(out), "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scene.toml"]


def test_staging_folders_of_dead_writers_are_removed_live_ones_kept(tmp_path):
    scene = _scene(tmp_path)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    gone = tmp_path / ".out.tmp-0000dead"
    live = tmp_path / ".out.tmp-0000a11e"
    empty = tmp_path / ".out.tmp-00000000"
    for folder, pid in ((gone, dead.pid), (live, os.getpid())):
        folder.mkdir()
        (folder / "summary.json").write_text("{}")
        formats.write_json(folder / MARKER_FILE, {"energymin": "0.1.0", "kind": "run",
                                                "writer": {"pid": pid, "host": os.uname().nodename}})
    empty.mkdir()
    other = tmp_path / ".elsewhere.tmp-0000dead"  # another folder's: not this writer's business
    other.mkdir()
    assert main(["run", str(scene), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    assert not gone.exists() and not empty.exists()
    assert live.is_dir() and other.is_dir()


def test_kill_9_of_a_static_run_at_a_random_point_then_rerun(tmp_path):
    rng = _fault_rng()
    scene = _scene(tmp_path, SMALL.replace("nodes = 30", "nodes = 120"))
    t0 = time.perf_counter()
    ref = subprocess.run(_cli("run", scene, "-o", tmp_path / "ref", "--quiet"), env=_env(),
                         capture_output=True, text=True)
    total = time.perf_counter() - t0
    assert ref.returncode == 0, ref.stderr
    out = tmp_path / "out"
    proc = subprocess.Popen(_cli("run", scene, "-o", out, "--quiet"), env=_env())
    delay = rng.uniform(0.3, 1.0) * total
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    print(f"killed after {delay:.2f} s of {total:.2f} s")
    # a finished folder or none; never a half-written one
    assert not out.exists() or folders.folder_info(out)["marker"]["state"] == "complete"
    res = subprocess.run(_cli("run", scene, "-o", out, "--quiet", "--overwrite"), env=_env(),
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    a, b = formats.read_profile(tmp_path / "ref" / "profile.csv"), formats.read_profile(out / "profile.csv")
    for col in ("s", "r", "z", "psi"):
        numpy.testing.assert_allclose(b[col], a[col], rtol=1e-12, atol=1e-9, err_msg=col)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "ref", "scene.toml"]


@pytest.mark.parametrize("use_prctl", [True, False], ids=["prctl", "watchdog"])
def test_a_worker_dies_with_its_parent(tmp_path, use_prctl):
    """_die_with_parent in a grandchild; its parent (the 'sweep') is killed with SIGKILL."""
    code = (
        "import os, subprocess, sys, time\n"
        "kid = subprocess.Popen([sys.executable, '-c', 'import os, time\\n"
        "from energymin.app.sweep import _die_with_parent\\n"
        f"_die_with_parent(os.getppid(), use_prctl={use_prctl}, poll_s=0.1)\\n"
        "print(os.getpid(), flush=True)\\ntime.sleep(60)'])\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", code], env=_env())
    try:
        deadline = time.time() + 30
        while time.time() < deadline and not _children(parent.pid):
            time.sleep(0.05)
        (worker,) = _children(parent.pid)
        time.sleep(1.0)  # the worker has armed itself
        assert _alive(worker)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.time() + 5
        while time.time() < deadline and _alive(worker):
            time.sleep(0.05)
        assert not _alive(worker)
    finally:
        parent.kill()
        parent.wait()


SWEEP_KINETICS = """
name = "faults"
[base]
name = "k"
[base.membrane]
kappa_kBT = 90.0
tension = 0.001
area = 4.0e6
[base.mesh]
nodes = 30
[base.force]
value = 5.0
[base.linkers]
stiffness = 0.1
density = 1e-5
zeta = 0.1
[base.time]
duration = 100.0
step = 2.0
checkpoint_every = 1
[grid]
"linkers.zeta" = [0.1, 0.3]
"""


def _same_tables(a, b):
    assert list(a) == list(b)
    for col in a:
        if col == "wall_time_s":
            continue
        if a[col].dtype.kind == "f":
            numpy.testing.assert_allclose(a[col], b[col], rtol=1e-9, equal_nan=True, err_msg=col)
        else:
            assert list(a[col]) == list(b[col]), col


def _workers(pid):
    """The multiprocessing workers among the children of ``pid``."""
    out = []
    for kid in _children(pid):
        try:
            if b"spawn_main" in Path(f"/proc/{kid}/cmdline").read_bytes():
                out.append(kid)
        except OSError:
            pass
    return out


def test_kill_9_of_a_sweep_leaves_no_worker_and_resume_gives_the_same_table(tmp_path):
    rng = _fault_rng()
    sweep = _scene(tmp_path, SWEEP_KINETICS, "faults.toml")
    ref = tmp_path / "ref"
    assert main(["sweep", str(sweep), "-o", str(ref), "--workers", "2", "--quiet"]) == 0
    out = tmp_path / "out"
    proc = subprocess.Popen(_cli("sweep", sweep, "-o", out, "--workers", "2", "--quiet"), env=_env())
    at_step = rng.randrange(2, 20)
    print(f"killing the sweep once a point has checkpointed step {at_step}")
    deadline = time.time() + 120
    reached = False
    while time.time() < deadline and proc.poll() is None and not reached:
        for ckpt in out.glob("*.partial/checkpoint.npz"):
            try:
                with numpy.load(ckpt) as f:
                    reached = reached or int(f["step"]) >= at_step
            except Exception:  # being replaced right now
                pass
        time.sleep(0.02)
    workers = _workers(proc.pid)
    assert proc.poll() is None and reached and workers, "the sweep finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 1.0  # a point has >= 30 steps (> 2 s) left: only dying with the parent is this fast
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.05)
    assert not [w for w in workers if _alive(w)], "workers outlived their sweep"
    assert list(out.glob("*.partial"))  # killed mid-point: checkpoints to resume from
    # resumed: the same table and the same time series as the uninterrupted sweep
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "2", "--quiet"]) == 0
    _same_tables(formats.read_csv_table(ref / "sweep.csv"), formats.read_csv_table(out / "sweep.csv"))
    for folder in formats.read_csv_table(ref / "sweep.csv")["folder"]:
        a = formats.read_csv_table(ref / folder / "timeseries.csv")
        b = formats.read_csv_table(out / folder / "timeseries.csv")
        for col in ("t", "pole_height", "phi_pole", "energy"):
            numpy.testing.assert_allclose(b[col], a[col], rtol=1e-9, err_msg=f"{folder} {col}")
    left = sorted(p.name for p in out.iterdir())
    assert left == sorted([".energymin", "sweep.csv", *formats.read_csv_table(ref / "sweep.csv")["folder"]]), left


SWEEP_STATIC = """
name = "static"
[base]
name = "pf"
[base.membrane]
kappa = 370.26
tension = 0.01
[base.mesh]
nodes = 30
[base.force]
value = 0.05
[grid]
"force.value" = [0.05, 0.1]
"""


def test_sweep_resume_recomputes_points_of_an_older_base_scene(tmp_path, capsys):
    sweep = _scene(tmp_path, SWEEP_STATIC, "static.toml")
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1", "--quiet"]) == 0
    first = _tree(out)
    # the same sweep again: nothing recomputed, nothing touched
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1"]) == 0
    assert "0 to run" in capsys.readouterr().err
    assert {k: v for k, v in _tree(out).items() if k != "sweep.csv"} == \
        {k: v for k, v in first.items() if k != "sweep.csv"}
    # an edited base scene: both points are stale, recomputed, and the user is told
    sweep.write_text(SWEEP_STATIC.replace("nodes = 30", "nodes = 32"))
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "2 point(s) recomputed" in err and "mesh.nodes: 30 -> 32" in err
    for p in formats.read_csv_table(out / "sweep.csv")["folder"]:
        assert json.loads((out / p / "summary.json").read_text())["nodes"] == 32


def test_sweep_folder_rules(tmp_path, capsys):
    sweep = _scene(tmp_path, SWEEP_STATIC, "static.toml")
    user = tmp_path / "user"
    user.mkdir()
    (user / "notes.txt").write_text("keep")
    assert main(["sweep", str(sweep), "-o", str(user), "--quiet"]) == 2
    assert "notes.txt" in capsys.readouterr().err and sorted(os.listdir(user)) == ["notes.txt"]
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1", "--quiet"]) == 0
    (out / "my_plot.png").write_text("mine")
    # a run may not replace a sweep folder; --overwrite may not delete the user's file in it
    assert main(["run", str(sweep), "-o", str(out), "--quiet", "--overwrite"]) == 2
    assert main(["sweep", str(sweep), "-o", str(out), "--quiet", "--overwrite"]) == 2
    assert "my_plot.png" in capsys.readouterr().err
    (out / "my_plot.png").unlink()
    assert main(["sweep", str(sweep), "-o", str(out), "--workers", "1", "--overwrite"]) == 0
    assert "2 to run" in capsys.readouterr().err


def test_sweep_resume_discards_a_checkpoint_of_another_scene(tmp_path, capsys):
    """A kinetics point's OUT.partial from other point values is not continued."""
    from energymin.scene import with_changes
    from energymin.app.simulate import simulate
    from energymin.output.checkpoint import work_folder
    from energymin.app.sweep import load_sweep

    text = SWEEP_KINETICS.replace("duration = 100.0", "duration = 8.0").replace(
        '"linkers.zeta" = [0.1, 0.3]', '"linkers.zeta" = [0.3]')
    sweep_file = _scene(tmp_path, text, "one.toml")
    (point,) = load_sweep(sweep_file).points
    out = tmp_path / "out"
    out.mkdir()
    folders.mark_folder(out, "sweep")  # as a killed sweep of this release leaves it
    work = work_folder(out / point.folder)

    def crash(state, row):
        if state.step == 2:
            raise Crash

    with pytest.raises(Crash):  # the same point folder, made at zeta = 0.1
        simulate(with_changes(point.scene, {"linkers.zeta": 0.1}), work, progress=False, on_step=crash)
    assert (work / "checkpoint.npz").is_file()
    assert main(["sweep", str(sweep_file), "-o", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "1 point(s) recomputed" in err and "linkers.zeta: 0.1 -> 0.3" in err
    summary = json.loads((out / point.folder / "summary.json").read_text())
    assert summary["scene"]["linkers"]["zeta"] == 0.3 and summary["kinetics"]["steps"] == 4
    assert not work.exists()


def test_a_kill_while_replacing_leaves_the_old_run_aside_and_the_next_write_cleans_it(tmp_path):
    """The state a kill -9 between 'move the old run aside' and 'move the new one in' leaves."""
    scene = _scene(tmp_path)
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out), "--quiet"]) == 0
    old = tmp_path / ".out.old-0123abcd"
    out.rename(old)
    (old / "mine.txt").write_text("written into the old run by hand")
    assert main(["run", str(scene), "-o", str(out), "--quiet"]) == 0
    # energymin's files of the old run are gone; the file it did not write is kept (and the
    # marker, which says whose folder this was)
    assert sorted(os.listdir(old)) == [MARKER_FILE, "mine.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".out.old-0123abcd", "out", "scene.toml"]
    # without the user's file the next write removes it altogether
    (old / "mine.txt").unlink()
    assert main(["run", str(scene), "-o", str(out), "--quiet", "--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scene.toml"]


FULL_DISK = r"""
import json, os, sys
from pathlib import Path
from energymin.app.cli import main

disk, scene = Path(sys.argv[1]), sys.argv[2]
out = disk / "out"
first = main(["run", scene, "-o", str(out), "--quiet"])
before = {p.name: p.read_bytes() for p in out.iterdir()}
try:
    second = main(["run", scene, "-o", str(out), "--quiet", "--overwrite"])
except OSError as exc:  # the exit code of a full disk is the cli's error handling (issue 14)
    second = f"{type(exc).__name__}: {exc.strerror}"
after = {p.name: p.read_bytes() for p in out.iterdir()}
print(json.dumps({"first": first, "second": second, "intact": before == after,
                  "listing": sorted(os.listdir(disk))}))
"""


def test_a_full_disk_leaves_the_previous_run_intact(tmp_path):
    """On a 512 KiB tmpfs (a private mount namespace: root only) a 30-node run (~330 KB)
    fits once; replacing it runs out of space half-way, and must leave it untouched."""
    import shutil

    if os.geteuid() != 0 or shutil.which("unshare") is None:
        pytest.skip("needs root and unshare to mount a small filesystem")
    scene = _scene(tmp_path)
    disk = tmp_path / "disk"
    disk.mkdir()
    script = tmp_path / "full_disk.py"
    script.write_text(FULL_DISK)
    cmd = ["unshare", "-m", "--propagation", "private", "sh", "-c",
           f'mount -t tmpfs -o size=512k tmpfs "{disk}" && exec "{sys.executable}" "{script}" "{disk}" "{scene}"']
    res = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=120)
    if res.returncode != 0 and "mount" in res.stderr:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.strip()}")
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout.strip().splitlines()[-1])
    assert got["first"] == 0
    assert got["second"] == 2 or "No space left" in str(got["second"]), got  # it did run out of space
    assert got["intact"], got
    assert got["listing"] == ["out"], got  # no staging folder, no lock file left
