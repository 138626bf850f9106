"""The exit-code contract under generated input (hypothesis).

Every command, given anything a user can give it, ends with exit code 0, 1 or
2, never a Python traceback; on exit 2 nothing is written; nothing the user
had is deleted or changed. docs/reliability.md ("The fuzz suite") says what
is generated and how to run the long profile:

    ENERGYMIN_FUZZ_REPORT=fuzz.json python -m pytest -m slow tests/test_fuzz.py

The CLI is called in-process (energymin.app.cli.main with stdout and stderr
captured, the current folder a fresh temporary folder per case); a handful
of cases at the end run the real ``python -m energymin`` in a subprocess.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import io as _stdio
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from energymin.app import sweep as sweep_module
from energymin.app.cli import main

ROOT = Path(__file__).resolve().parents[1]

#: Cases per generator in the default suite (a few hundred, well under a minute alone)
#: and in the long profile (``-m slow``; 10,000 or more in all).
FAST = {"scene": 140, "sweep": 50, "argv": 90, "corrupt": 80}
LONG = {"scene": 5000, "sweep": 1500, "argv": 2500, "corrupt": 2000}

#: Outcomes of every case run in this process: (generator, command, exit code) -> count.
OUTCOMES: Counter = Counter()

_SETTINGS = dict(
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
    print_blob=True,
)


# ---------------------------------------------------------------------------
# Running a case and checking the contract
# ---------------------------------------------------------------------------


def snapshot(folder: Path) -> dict:
    """Every entry under ``folder``: relative path -> sha256 of a file, "dir" for a folder."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(folder):
        for d in dirnames:
            out[os.path.relpath(os.path.join(dirpath, d), folder)] = "dir"
        for f in filenames:
            p = os.path.join(dirpath, f)
            if os.path.islink(p):
                out[os.path.relpath(p, folder)] = "link"
                continue
            h = hashlib.sha256()
            with open(p, "rb") as fh:
                h.update(fh.read())
            out[os.path.relpath(p, folder)] = h.hexdigest()
    return out


def run_cli(argv, cwd):
    """``energymin.app.cli.main(argv)`` in ``cwd``; returns (code, stdout, stderr)."""
    out, err = _stdio.StringIO(), _stdio.StringIO()
    old = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in argv])
    finally:
        os.chdir(old)
    return code, out.getvalue(), err.getvalue()


def check_contract(generator, argv, cwd, may_change=()):
    """Run one case and assert the contract; return the exit code.

    Parameters
    ----------
    generator : str
        Which generator made the case (for the counts).
    argv : list
        The command line after ``energymin``.
    cwd : Path
        The case's folder, holding the user's files the case made.
    may_change : sequence of str
        Paths (relative to ``cwd``) the command may replace or consume when it
        succeeds: a kinetics run's own ``.partial`` work folder on a resume.
    """
    before = snapshot(cwd)
    t0 = time.perf_counter()
    code, out, err = run_cli(argv, cwd)
    elapsed = time.perf_counter() - t0
    if os.environ.get("ENERGYMIN_FUZZ_SLOWLOG") and elapsed > 2.0:
        with open(os.environ["ENERGYMIN_FUZZ_SLOWLOG"], "a") as fh:
            fh.write(f"{elapsed:7.1f} s exit {code}: energymin {' '.join(map(str, argv))}\n")
    after = snapshot(cwd)
    command = str(argv[0]) if argv else "(none)"
    OUTCOMES[(generator, command, code)] += 1
    where = f"energymin {' '.join(map(str, argv))}\nexit {code}\nstderr:\n{err[-3000:]}"
    assert code in (0, 1, 2), where
    assert "Traceback" not in err and "Traceback" not in out, where
    assert "internal error" not in err, where
    if code == 2:
        lines = [ln for ln in err.splitlines() if ln.startswith("energymin: ") or ln.startswith("energymin ")]
        assert err.strip(), "exit 2 without a message\n" + where
        assert lines or "usage:" in err, where
        assert after == before, f"exit 2 but files changed: {sorted(set(after.items()) ^ set(before.items()))}\n{where}"
    else:
        def exempt(rel):
            return any(rel == m or rel.startswith(m.rstrip("/") + os.sep) for m in may_change)

        lost = {k: v for k, v in before.items() if after.get(k) != v and not (code == 0 and exempt(k))}
        assert not lost, f"the user's files were deleted or changed: {sorted(lost)}\n{where}"
    return code


@contextlib.contextmanager
def case_folder():
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        yield Path(tmp)


# ---------------------------------------------------------------------------
# TOML text (tomllib reads; nothing writes it, so a small emitter here)
# ---------------------------------------------------------------------------


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (datetime.date, datetime.datetime)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_text(d: dict) -> str:
    """A dict of top-level keys and tables as TOML (tables as [name] sections)."""
    lines = [f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"[{json.dumps(str(k))}]")
            lines.extend(f"{json.dumps(str(kk))} = {toml_value(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------

EXTREME_FLOATS = st.sampled_from([
    0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e-30, 1e-12, 1e-6, 0.5, 1.0, 7.0, 1e6, 1e12, 1e30, 1e300,
    1.7976931348623157e308, -1e308, -1e6, -1.0, float("nan"), float("inf"), float("-inf"),
])
ODD_VALUES = st.one_of(
    EXTREME_FLOATS,
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**64), max_value=2**64),
    st.sampled_from([0, 1, -1, 10**7, 10**18]),
    st.booleans(),
    st.text(max_size=8),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.sampled_from(["a", "value", "x"]), st.integers(0, 3), max_size=2),
    st.dates(),
)


def log_uniform(lo, hi):
    return st.floats(min_value=math.log10(lo), max_value=math.log10(hi)).map(lambda e: float(10**e))


#: One term at a time, cheap enough to solve at 20-30 nodes and a small iteration budget.
TERMS = {
    "force": st.fixed_dictionaries({"value": st.floats(-3.0, 3.0)}),
    "pole": st.fixed_dictionaries({"height": st.sampled_from([-50.0, 20.0, 80.0, 300.0])}),
    "pressure": st.fixed_dictionaries({"value": st.sampled_from([-2e-5, 1e-6, 5e-5])}),
    "curvature": st.fixed_dictionaries({"value": st.floats(-0.02, 0.02), "area": log_uniform(1e3, 1e5)}),
    "linkers": st.fixed_dictionaries({"stiffness": log_uniform(0.01, 0.5)}, optional={
        "density": log_uniform(1e-6, 1e-3), "zeta": log_uniform(1e-3, 1.0), "phi": st.floats(0.0, 1.0)}),
}


@st.composite
def valid_scene(draw):
    """A cheap scene inside the documented ranges (it solves, or stops with a reason)."""
    kappa = ({"kappa": draw(log_uniform(40.0, 600.0))} if draw(st.booleans())
             else {"kappa_kBT": draw(log_uniform(10.0, 150.0))})
    d = {
        "membrane": {**kappa, "tension": draw(log_uniform(1e-3, 0.1)), "area": draw(log_uniform(1e6, 4e7))},
        "mesh": {"nodes": draw(st.integers(20, 26)),
                 "distribution": draw(st.sampled_from(["adaptive", "uniform"]))},
        "solver": {"maxiter": draw(st.integers(1, 150)), "gtol": draw(st.sampled_from([1e-3, 1e-4, 1e-6]))},
    }
    if draw(st.booleans()):
        d["name"] = draw(st.text(min_size=1, max_size=12))
    for term in draw(st.lists(st.sampled_from(sorted(TERMS)), max_size=2, unique=True)):
        if term == "pole" and "force" in d or term == "force" and "pole" in d:
            continue
        d[term] = draw(TERMS[term])
    if "curvature" in d and d["curvature"]["area"] >= d["membrane"]["area"]:
        d["curvature"]["area"] = d["membrane"]["area"] / 10
    if draw(st.integers(0, 6)) == 4:  # kinetics, 1 to 3 steps
        d["time"] = {"duration": draw(st.sampled_from([1.0, 60.0])), "steps": draw(st.integers(1, 3))}
        if "curvature" in d and draw(st.booleans()):
            d["curvature"].pop("value")
            d["lipids"] = {"preset": draw(st.sampled_from(["wt", "fast", "slow"]))}
        if "linkers" in d and draw(st.booleans()):
            d["noise"] = {"initial": 0.01, "amplitude": 0.01, "seed": draw(st.integers(0, 2**32))}
    return d


@st.composite
def mutated_scene(draw):
    """A valid scene with one to three things done to it."""
    d = draw(valid_scene())
    tables = ["membrane", "mesh", "force", "pole", "pressure", "curvature", "linkers", "solver",
              "time", "lipids", "noise"]
    keys = {"membrane": ["kappa", "kappa_kBT", "tension", "area"], "mesh": ["nodes", "distribution"],
            "force": ["value"], "pole": ["height"], "pressure": ["value"],
            "curvature": ["value", "area", "edge_width"],
            "linkers": ["stiffness", "density", "bond_length", "k_on", "zeta", "phi"],
            "solver": ["gtol", "maxiter", "history", "method", "precondition"],
            "time": ["duration", "step", "steps", "save_every", "checkpoint_every", "max_halvings",
                     "regrid_every", "pinch_radius"],
            "lipids": ["preset", "k_scr", "K_m", "k_P4", "gamma", "ps0", "alpha", "beta"],
            "noise": ["initial", "amplitude", "seed"]}
    for _ in range(draw(st.integers(1, 3))):
        action = draw(st.sampled_from(["set", "set", "set", "drop_key", "drop_table", "unknown_key",
                                       "unknown_table", "table_to_value", "nest"]))
        table = draw(st.sampled_from(tables))
        if action == "set":
            d.setdefault(table, {})
            if isinstance(d[table], dict):
                d[table][draw(st.sampled_from(keys[table]))] = draw(ODD_VALUES)
        elif action == "drop_key" and isinstance(d.get(table), dict) and d[table]:
            d[table].pop(draw(st.sampled_from(sorted(d[table]))))
        elif action == "drop_table":
            d.pop(table, None)
        elif action == "unknown_key" and isinstance(d.get(table), dict):
            d[table][draw(st.sampled_from(["kapa", "Value", "nodes ", "x"]))] = 1.0
        elif action == "unknown_table":
            d[draw(st.sampled_from(["membranes", "Force", "extra"]))] = {"value": 1.0}
        elif action == "table_to_value":
            d[table] = draw(ODD_VALUES)
        elif action == "nest":
            depth = draw(st.sampled_from([2, 5, 50, 400]))
            v = 1.0
            for _ in range(depth):
                v = {"a": v}
            d.setdefault(table, {})
            if isinstance(d[table], dict):
                d[table][draw(st.sampled_from(keys[table]))] = v
    return d


@st.composite
def scene_bytes(draw):
    """The bytes of a scene file: valid, mutated, re-encoded, truncated or garbled."""
    d = draw(st.one_of(valid_scene(), mutated_scene(), mutated_scene()))
    text = toml_text(d)
    kind = draw(st.sampled_from(["utf8"] * 6 + ["utf16", "latin1", "truncate", "garbage", "deep", "bytes"]))
    if kind == "utf16":
        return text.encode("utf-16")
    if kind == "latin1":
        return (text.replace('name = "', 'name = "\u00e9') + '# caf\u00e9\n').encode("latin-1")
    if kind == "truncate":
        raw = text.encode()
        return raw[: draw(st.integers(0, max(0, len(raw) - 1)))]
    if kind == "garbage":
        raw = bytearray(text.encode())
        for _ in range(draw(st.integers(1, 5))):
            if raw:
                raw[draw(st.integers(0, len(raw) - 1))] = draw(st.integers(0, 255))
        return bytes(raw)
    if kind == "deep":
        n = draw(st.sampled_from([100, 1000, 5000]))
        return (text + "deep = " + "[" * n + "]" * n + "\n").encode()
    if kind == "bytes":
        return draw(st.binary(max_size=200))
    return text.encode()


#: bvp is drawn less often and with a small collocation mesh: at --max-nodes 2000 some
#: generated scenes kept solve_bvp busy for 2-4 minutes (exit 1 in the end).
COMMAND = st.sampled_from(["check"] * 4 + ["run"] * 6 + ["bvp"])


@given(raw=scene_bytes(), command=COMMAND, outname=st.sampled_from(["out", "a/b/out", "scene_out"]))
def _scene_case(raw, command, outname):
    with case_folder() as cwd:
        (cwd / "scene.toml").write_bytes(raw)
        (cwd / "mine.txt").write_text("the user's own file\n")
        argv = [command, "scene.toml"]
        if command in ("run", "bvp"):
            argv += ["-o", outname, "--quiet"]
        if command == "bvp":
            argv += ["--max-nodes", "300", "--tol", "1e-3"]
        check_contract("scene", argv, cwd)


# --- sweep files ---------------------------------------------------------------

SWEEP_KEYS = st.sampled_from(["mesh.nodes", "force.value", "solver.maxiter", "membrane.tension",
                              "linkers.zeta", "nodes", "a.b.c", "force", "membrane.kapa", ""])


@st.composite
def sweep_bytes(draw):
    base_scene = {"membrane": {"kappa": 370.26, "tension": 0.01, "area": 1e6}, "mesh": {"nodes": 20},
                  "solver": {"maxiter": 60, "gtol": 1e-3}, "force": {"value": 0.5}}
    d = {}
    if draw(st.booleans()):
        d["name"] = draw(st.one_of(st.text(max_size=6), ODD_VALUES))
    base_kind = draw(st.sampled_from(["file", "file", "inline", "missing", "nofile", "odd", "badscene"]))
    if base_kind == "file":
        d["base"] = "base.toml"
    elif base_kind == "inline":
        d["base"] = base_scene
    elif base_kind == "nofile":
        d["base"] = "nope/base.toml"
    elif base_kind == "odd":
        d["base"] = draw(ODD_VALUES)
    elif base_kind == "badscene":
        d["base"] = {"membrane": {"kappa": -1.0}}
    grid = draw(st.dictionaries(SWEEP_KEYS, st.one_of(
        st.lists(st.sampled_from([20, 21, 0.5, 0.01, 1e308, -1.0, "x", True]), max_size=2),
        ODD_VALUES), max_size=2))
    if grid or draw(st.booleans()):
        d["grid"] = grid
    if draw(st.integers(0, 3)) == 0:
        d["points"] = draw(st.one_of(
            st.lists(st.dictionaries(SWEEP_KEYS, st.sampled_from([20, 0.2, "x", 1e308]), max_size=2), max_size=2),
            ODD_VALUES))
    if draw(st.integers(0, 3)) == 0:
        d[draw(st.sampled_from(["extra", "Grid"]))] = 1
    # the rare sweep that really runs: one or two cheap points
    if draw(st.integers(0, 40)) == 23:
        d = {"base": base_scene, "grid": {"force.value": draw(st.lists(st.sampled_from([0.2, 0.4]),
                                                                       min_size=1, max_size=2, unique=True))}}
    text = toml_text(d) if all(isinstance(k, str) for k in d) else ""
    kind = draw(st.sampled_from(["utf8"] * 5 + ["utf16", "truncate", "deep"]))
    raw = text.encode()
    if kind == "utf16":
        raw = text.encode("utf-16")
    elif kind == "truncate":
        raw = raw[: draw(st.integers(0, max(0, len(raw) - 1)))]
    elif kind == "deep":
        raw += ("x = " + "{a=" * 2000 + "1" + "}" * 2000 + "\n").encode()
    return raw, toml_text(base_scene).encode()


@given(case=sweep_bytes(), scheduler=st.sampled_from([None] * 8 + ["nonsense", "tcp://:99999",
                                                                   "tcp://localhost", "127.0.0.1:1"]))
def _sweep_case(case, scheduler):
    raw, base = case
    with case_folder() as cwd:
        (cwd / "sweep.toml").write_bytes(raw)
        (cwd / "base.toml").write_bytes(base)
        argv = ["sweep", "sweep.toml", "-o", "sw_out", "--quiet", "--workers", "1"]
        if scheduler is not None:
            argv += ["--scheduler", scheduler]
        check_contract("sweep", argv, cwd)


# --- argument lists ------------------------------------------------------------

OPTION_VALUES = st.sampled_from(["0", "-1", "1", "20", "0.01", "1e-3", "nan", "inf", "-inf", "abc", "",
                                 "10000000", "1e308", "tether", "sphere,bud", "r,z", "s,r,z,_", "x,x",
                                 "lbfgs", "uniform", "paper", "out.png", "no/such/dir/x.png", "scene.toml",
                                 "run_out", "mine.txt", "."])
OPTIONS = {
    "run": ["-o", "--nodes", "--accuracy", "--quiet", "--resume"],
    "check": [],
    "plot": ["--x", "--y"],
    "sweep": ["-o", "--workers", "--scheduler", "--quiet"],
    "bench": ["--problems", "--nodes", "--repeats", "--reference-nodes", "--reference-gtol", "--plot",
              "--markdown", "--gtol", "--history", "--distribution", "--method"],
    "compare": ["--scene", "--length-unit", "--length-unit-a", "--length-unit-b", "--columns",
                "--tolerance", "--plot", "--json"],
    "bvp": ["-o", "--nodes", "--tol", "--max-nodes", "--edge", "--quiet"],
}
FLAGS = {"--quiet", "--resume"}
POSITIONALS = {"run": 1, "check": 1, "plot": 1, "sweep": 1, "bench": 0, "compare": 2, "bvp": 1}
PATHS = st.sampled_from(["scene.toml", "run_out", "kin_out", "sweep_out", "profile.txt", "mine.txt", "nope",
                         ".", "", "run_out/profile.csv", "-x"])


@st.composite
def argv_case(draw):
    command = draw(st.sampled_from(sorted(OPTIONS) + ["", "runn", "--help", "--version"]))
    if command not in OPTIONS:
        return [command] if command else []
    n = POSITIONALS[command] + draw(st.sampled_from([0, 0, 0, 0, -1, 1]))
    argv = [command] + [draw(PATHS) for _ in range(max(0, n))]
    for _ in range(draw(st.integers(0, 4))):
        opt = draw(st.sampled_from(OPTIONS[command] + ["--bogus", "-z"]))
        argv.append(opt)
        if opt not in FLAGS and draw(st.integers(0, 9)):
            argv.append(draw(OPTION_VALUES))
    if command == "bench":
        # never a real bench of minutes: an invalid value is always added last
        argv += [draw(st.sampled_from(["--nodes", "--repeats", "--reference-nodes"])),
                 draw(st.sampled_from(["0", "-3", "abc", "1e9", "99999"]))]
    return argv


@pytest.fixture(scope="module")
def user_world(tmp_path_factory):
    """A folder as a user has it: a scene, a finished run, a kinetics run and a sweep."""
    root = tmp_path_factory.mktemp("world")
    scene = ("[membrane]\nkappa = 370.26\ntension = 0.01\narea = 1.0e6\n[mesh]\nnodes = 24\n"
             "[solver]\nmaxiter = 300\ngtol = 1e-4\n[force]\nvalue = 0.5\n")
    (root / "scene.toml").write_text(scene)
    kin = ("[membrane]\nkappa_kBT = 90.0\ntension = 0.001\narea = 4.0e6\n[mesh]\nnodes = 20\n"
           "[linkers]\nstiffness = 0.1\n[pressure]\nvalue = 2e-5\n[time]\nduration = 20.0\nsteps = 2\n")
    (root / "kin.toml").write_text(kin)
    (root / "mine.txt").write_text("the user's own file\n")
    assert run_cli(["run", "scene.toml", "-o", "run_out", "--quiet"], root)[0] == 0
    assert run_cli(["run", "kin.toml", "-o", "kin_out", "--quiet"], root)[0] == 0
    from energymin.scene import load_scene
    from energymin.app.simulate import simulate

    simulate(load_scene(root / "kin.toml"), root / "kin_out.partial", progress=False)  # a checkpoint
    prof = numpy.loadtxt(root / "run_out" / "profile.csv", delimiter=",", skiprows=1, usecols=(1, 2))
    numpy.savetxt(root / "profile.txt", prof, header="r z", comments="")
    (root / "sweep.toml").write_text(
        'base = "scene.toml"\n[grid]\n"force.value" = [0.3, 0.6]\n')
    code, _, err = run_cli(["sweep", "sweep.toml", "-o", "sweep_out", "--quiet", "--workers", "1"], root)
    assert code == 0, err
    return root


def _copy_world(world, cwd):
    for p in world.iterdir():
        if p.is_dir():
            shutil.copytree(p, cwd / p.name)
        else:
            shutil.copy2(p, cwd / p.name)


# --- corrupted output folders ----------------------------------------------------

#: A corrupted checkpoint given to --resume is the reliability branch's (checkpoint
#: validation, energymin.output.checkpoint.checkpoint_problem): exit 2, the partial run kept.
CHECKPOINT_CASES = True
CORRUPTIBLE = ["run_out/summary.json", "run_out/profile.csv", "kin_out/summary.json", "kin_out/profile.csv",
               "kin_out/timeseries.csv", "kin_out/result.npz", "sweep_out/sweep.csv"] + (
    ["kin_out.partial/checkpoint.npz"] if CHECKPOINT_CASES else [])


@st.composite
def corruption(draw):
    target = draw(st.sampled_from(CORRUPTIBLE))
    how = draw(st.sampled_from(["truncate", "garbage", "empty", "delete", "folder", "flip", "json", "numbers"]))
    offset = draw(st.floats(0.0, 1.0))
    payload = draw(st.binary(min_size=1, max_size=64))
    value = draw(ODD_VALUES)
    return target, how, offset, payload, value


def corrupt(path: Path, how, offset, payload, value):
    raw = path.read_bytes()
    cut = int(offset * len(raw))
    if how == "truncate":
        path.write_bytes(raw[:cut])
    elif how == "garbage":
        path.write_bytes(raw[:cut] + payload + raw[cut + len(payload):])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "delete":
        path.unlink()
    elif how == "folder":
        path.unlink()
        path.mkdir()
    elif how == "flip":
        b = bytearray(raw)
        if b:
            b[min(cut, len(b) - 1)] ^= 0xFF
        path.write_bytes(bytes(b))
    elif how == "json" and path.suffix == ".json":
        d = json.loads(raw)
        key = sorted(d)[int(offset * (len(d) - 1))]
        d[key] = value if not isinstance(value, (datetime.date, float)) or isinstance(value, float) and \
            math.isfinite(value) else str(value)
        path.write_text(json.dumps(d))
    elif how == "numbers" and path.suffix == ".csv":
        lines = raw.decode().splitlines()
        if len(lines) > 1:
            i = 1 + int(offset * (len(lines) - 2))
            cells = lines[i].split(",")
            cells[int(offset * (len(cells) - 1))] = toml_value(value) if not isinstance(value, (dict, list)) else "x"
            lines[i] = ",".join(cells)
        path.write_text("\n".join(lines) + "\n")
    else:
        path.write_bytes(payload)


CORRUPT_COMMANDS = {
    "run_out": [["plot", "run_out"], ["compare", "run_out", "profile.txt"], ["compare", "run_out", "kin_out"]],
    "kin_out": [["plot", "kin_out"], ["compare", "kin_out", "run_out"]],
    "sweep_out": [["plot", "sweep_out"], ["plot", "sweep_out", "--x", "force.value"]],
    "kin_out.partial": [["run", "kin.toml", "-o", "kin_new", "--resume", "--quiet"]],
}


def _corrupt_case_body(world, case, pick):
    target, how, offset, payload, value = case
    with case_folder() as cwd:
        _copy_world(world, cwd)
        if (cwd / target).is_file():
            corrupt(cwd / target, how, offset, payload, value)
        folder = target.split("/")[0]
        commands = CORRUPT_COMMANDS[folder]
        argv = commands[pick % len(commands)]
        may_change = ()
        if folder == "kin_out.partial":
            # the resume reads kin_new.partial: the corrupted checkpoint is moved there
            shutil.move(cwd / "kin_out.partial", cwd / "kin_new.partial")
            may_change = ("kin_new.partial",)
        check_contract("corrupt", argv, cwd, may_change=may_change)


def replaced_output_folders(argv, cwd):
    """Existing energymin output folders an argument list names with -o.

    Today run, bvp and sweep replace (or resume into) their own output
    folders without being asked; interface.md wants an explicit flag for
    that, which the reliability branch adds (``--overwrite``). Until it is
    merged such a folder, and its ``.partial`` work folder, may change.
    """
    out = []
    for flag, value in zip(argv, argv[1:]):
        if flag in ("-o", "--output") and value:
            folder = cwd / value
            if (folder / "summary.json").is_file() or (folder / "sweep.csv").is_file():
                out.extend([str(Path(value)), str(Path(value)) + ".partial"])
    return tuple(out)


def _argv_case_body(world, argv):
    with case_folder() as cwd:
        _copy_world(world, cwd)
        check_contract("argv", argv, cwd, may_change=replaced_output_folders(argv, cwd))


# ---------------------------------------------------------------------------
# The tests
# ---------------------------------------------------------------------------


def _run(test, n, **kwargs):
    settings(max_examples=n, derandomize=n <= 500, **_SETTINGS)(test)(**kwargs)


@pytest.fixture(autouse=True)
def _short_scheduler_timeout(monkeypatch):
    monkeypatch.setattr(sweep_module, "SCHEDULER_TIMEOUT", 0.5)


def test_fuzz_scene_files():
    _run(_scene_case, FAST["scene"])


def test_fuzz_sweep_files():
    _run(_sweep_case, FAST["sweep"])


def test_fuzz_argument_lists(user_world):
    @given(argv=argv_case())
    def case(argv):
        _argv_case_body(user_world, argv)

    _run(case, FAST["argv"])


def test_fuzz_corrupted_folders(user_world):
    @given(case=corruption(), pick=st.integers(0, 5))
    def case(case, pick):
        _corrupt_case_body(user_world, case, pick)

    _run(case, FAST["corrupt"])


@pytest.mark.slow
def test_fuzz_long_profile(user_world):
    """The long profile: 10,000 cases or more; ENERGYMIN_FUZZ_REPORT names a JSON file for the counts."""
    OUTCOMES.clear()
    scale = float(os.environ.get("ENERGYMIN_FUZZ_SCALE", "1"))
    t0 = time.perf_counter()

    @given(argv=argv_case())
    def argv_case_test(argv):
        _argv_case_body(user_world, argv)

    @given(case=corruption(), pick=st.integers(0, 5))
    def corrupt_case_test(case, pick):
        _corrupt_case_body(user_world, case, pick)

    only = [g for g in os.environ.get("ENERGYMIN_FUZZ_GENERATORS", "").split(",") if g] or list(LONG)
    for name, test in (("scene", _scene_case), ("sweep", _sweep_case), ("argv", argv_case_test),
                       ("corrupt", corrupt_case_test)):
        if name in only:
            _run(test, max(1, int(LONG[name] * scale)))
    report = os.environ.get("ENERGYMIN_FUZZ_REPORT")
    if report:
        rows = [{"generator": g, "command": c, "exit": e, "cases": n} for (g, c, e), n in sorted(OUTCOMES.items())]
        Path(report).write_text(json.dumps({"cases": sum(OUTCOMES.values()), "wall_time_s": time.perf_counter() - t0,
                                            "outcomes": rows}, indent=1))
    assert sum(OUTCOMES.values()) >= sum(LONG[g] for g in only) * scale * 0.9


# ---------------------------------------------------------------------------
# Real subprocesses: what an in-process call cannot show
# ---------------------------------------------------------------------------


def _energymin(args, cwd, **kwargs):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "energymin", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, **kwargs)


def test_subprocess_nested_toml_and_utf16_sweep(tmp_path):
    (tmp_path / "deep.toml").write_text("x = " + "[" * 3000 + "]" * 3000 + "\n")
    r = _energymin(["check", "deep.toml"], tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "deep.toml" in r.stderr
    (tmp_path / "s.toml").write_bytes('base = "deep.toml"\n[grid]\n"mesh.nodes" = [20]\n'.encode("utf-16"))
    before = snapshot(tmp_path)
    r = _energymin(["sweep", "s.toml", "-o", "out"], tmp_path)
    assert r.returncode == 2 and "UTF-16" in r.stderr and "Traceback" not in r.stderr
    assert snapshot(tmp_path) == before


def test_subprocess_broken_pipe(tmp_path):
    """stdout closed before energymin writes: exit 2, one line, no traceback, no 'Exception ignored'."""
    (tmp_path / "scene.toml").write_text("[membrane]\nkappa = 370.26\n[force]\nvalue = 1.0\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "energymin", "check", "scene.toml"], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader is gone before the first byte
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 2, err
    assert "broken pipe" in err and "Traceback" not in err and "Exception ignored" not in err


def test_subprocess_scheduler_refused_fast_and_writes_nothing(tmp_path):
    (tmp_path / "s.toml").write_text('[base.membrane]\nkappa = 370.26\n[base.force]\nvalue = 1.0\n'
                                     '[grid]\n"force.value" = [1.0]\n')
    before = snapshot(tmp_path)
    for address, text in (("not an address", "not a scheduler address"),
                          ("tcp://127.0.0.1:1", "no scheduler answered within 10 s")):
        r = _energymin(["sweep", "s.toml", "-o", "out", "--scheduler", address], tmp_path)
        assert r.returncode == 2 and text in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert snapshot(tmp_path) == before


KINETICS_LONG = ("[membrane]\nkappa_kBT = 90.0\ntension = 0.001\narea = 4.0e6\n[mesh]\nnodes = 30\n"
                 "[linkers]\nstiffness = 0.1\n[pressure]\nvalue = 2e-5\n[noise]\namplitude = 0.02\n"
                 "[time]\nduration = 4000.0\nsteps = 4000\ncheckpoint_every = 1\n")


def test_subprocess_ctrl_c_keeps_the_checkpoint_and_resume_finishes(tmp_path):
    """SIGINT during a kinetics run: exit 130, one line, no output folder, the checkpoint kept."""
    (tmp_path / "k.toml").write_text(KINETICS_LONG)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # -X faulthandler: if the run does not exit after SIGINT, SIGABRT makes it print
    # every thread's traceback, so that a failure says where it was.  SIGINT is given
    # back its default action in the child: a suite started in the background by a
    # non-interactive shell (nohup ... &) ignores SIGINT, the child inherits that, and
    # Python then installs no KeyboardInterrupt handler (the run went on untouched).
    proc = subprocess.Popen([sys.executable, "-X", "faulthandler", "-m", "energymin", "run", "k.toml", "-o", "out",
                             "--quiet"], cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    checkpoint = tmp_path / "out.partial" / "checkpoint.npz"
    deadline = time.time() + 240
    while not checkpoint.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert checkpoint.exists(), proc.stderr.read().decode() if proc.poll() is not None else "no checkpoint"
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        out, err = proc.communicate(timeout=60)
        pytest.fail("the run did not exit within 120 s of SIGINT; its threads then (faulthandler):\n"
                    + err.decode()[-6000:])
    err = err.decode()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "--resume" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
    assert checkpoint.exists()
    with numpy.load(checkpoint) as f:
        assert int(f["step"]) >= 1


# ---------------------------------------------------------------------------
# A read-only folder and a full file system (tmpfs; needs root, else skipped)
# ---------------------------------------------------------------------------


@contextlib.contextmanager
def small_tmpfs(size="2m"):
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    folder = Path(tempfile.mkdtemp(prefix="energymin-fs-"))
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True)
    if r.returncode != 0:
        folder.rmdir()
        pytest.skip(f"mount -t tmpfs not permitted here: {r.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], capture_output=True)
        folder.rmdir()


SCENE = "[membrane]\nkappa = 370.26\ntension = 0.01\narea = 1.0e6\n[mesh]\nnodes = 40\n[force]\nvalue = 1.0\n"


def test_read_only_folder(tmp_path):
    with small_tmpfs() as fs:
        (fs / "scene.toml").write_text(SCENE)
        (fs / "mine.txt").write_text("mine\n")
        assert run_cli(["run", "scene.toml", "-o", str(tmp_path / "run_out"), "--quiet"], fs)[0] == 0
        shutil.copytree(tmp_path / "run_out", fs / "run_out")
        subprocess.run(["mount", "-o", "remount,ro", str(fs)], check=True)
        before = snapshot(fs)
        for argv, text in ((["run", "scene.toml", "-o", "out"], "read-only file system"),
                           (["run", "scene.toml"], "read-only file system"),
                           (["plot", "run_out"], "read-only file system"),
                           (["bvp", "scene.toml", "-o", "b"], "read-only file system"),
                           (["sweep", "s.toml"], "s.toml")):
            code, out, err = run_cli(argv, fs)
            assert code == 2 and text in err and "Traceback" not in err, (argv, err)
            assert snapshot(fs) == before


def test_full_file_system():
    """No space left while the output folder is written: exit 2, nothing half-written, the user's file kept."""
    with small_tmpfs("2m") as fs:
        (fs / "scene.toml").write_text(SCENE)
        (fs / "mine.txt").write_text("mine\n")
        # leave about 40 kB: enough for the staging folder to start, not for the meshes
        free = os.statvfs(fs).f_bavail * os.statvfs(fs).f_frsize
        (fs / "ballast").write_bytes(b"\0" * max(0, free - 40_000))
        before = snapshot(fs)
        code, out, err = run_cli(["run", "scene.toml", "-o", "out", "--quiet"], fs)
        assert code == 2, err
        assert "no space left on the device" in err and "Traceback" not in err
        assert snapshot(fs) == before  # no out/, no hidden staging folder


# ---------------------------------------------------------------------------
# One case per class of the issue, with the exit code and the words expected
# ---------------------------------------------------------------------------

_M = "[membrane]\nkappa = 370.26\ntension = 0.01\n[mesh]\nnodes = 20\n"
_KIN = _M + "[linkers]\nstiffness = 0.1\n[time]\nduration = 1.0\n"

CLASSES = [
    # (label, scene text, argv after "energymin", exit code, words in stderr)
    ("kappa 1e308", "[membrane]\nkappa = 1e308\n[force]\nvalue = 1.0\n", ["run", "s.toml"], 2,
     ["s.toml", "membrane.kappa", "[0.1, 1e+06]"]),
    ("pole height 1e308", _M + "[pole]\nheight = 1e308\n", ["run", "s.toml"], 2, ["pole.height", "10**7"]),
    ("pole height beyond the patch", _M + "[pole]\nheight = 1e6\n", ["run", "s.toml"], 2,
     ["pole.height", "more than membrane.area"]),
    ("denormal step", _KIN + "step = 5e-324\n", ["run", "s.toml"], 2, ["time.step", "at most 100000 steps"]),
    ("too many steps", _KIN + "steps = 1000000\n", ["check", "s.toml"], 2, ["time.steps", "100000"]),
    ("pressure 1 on linkers", _M + "[pressure]\nvalue = 1.0\n[linkers]\nstiffness = 0.1\n", ["run", "s.toml"], 2,
     ["pressure.value", "<= 0.01"]),
    ("alpha 1000", _M + "[curvature]\narea = 50265.0\n[lipids]\nalpha = 1000.0\n[time]\nduration = 960.0\nstep = 60.0\n",
     ["run", "s.toml"], 2, ["lipids.alpha", "<= 100"]),
    ("coat too large", _M + "[curvature]\nvalue = 0.01\narea = 1e6\n", ["run", "s.toml"], 2, ["curvature.area"]),
    ("gamma beyond |C| <= 1", _M + "[curvature]\narea = 50265.0\n[lipids]\ngamma = 1.0\n[time]\nduration = 1.0\n"
     "steps = 1\n", ["check", "s.toml"], 2, ["lipids.gamma", "C = "]),
    ("nested TOML", "x = " + "{a=" * 3000 + "1" + "}" * 3000 + "\n", ["check", "s.toml"], 2, ["nested too deeply"]),
    ("-o onto a file", _M + "[force]\nvalue = 1.0\n", ["run", "s.toml", "-o", "mine.txt"], 2,
     ["mine.txt", "not a folder", "never replaces a file"]),
    ("-o under a file", _M + "[force]\nvalue = 1.0\n", ["run", "s.toml", "-o", "mine.txt/out"], 2,
     ["mine.txt", "is a file"]),
    ("-o . (the user's folder)", _M + "[force]\nvalue = 1.0\n", ["run", "s.toml", "-o", "."], 2,
     ["is the current folder", "cannot replace it"]),
    ("sweep -o the user's folder", None, ["sweep", "nope.toml", "-o", "."], 2, ["nope.toml"]),
    ("bvp -o onto a file", _M + "[force]\nvalue = 1.0\n", ["bvp", "s.toml", "-o", "mine.txt"], 2, ["not a folder"]),
    ("bvp ends across the axis",
     "[membrane]\nkappa = 56.23413251903491\ntension = 0.001\narea = 1e6\nedge = \"frame\"\n[mesh]\nnodes = 20\n"
     "[solver]\nmaxiter = 1\ngtol = 0.001\n[force]\nvalue = 2.0\n",
     ["bvp", "s.toml", "-o", "out", "--quiet", "--max-nodes", "300", "--tol", "1e-3"], 1,
     ["crosses the axis", "nothing written"]),
    ("missing scene", None, ["run", "nope.toml"], 2, ["nope.toml", "file not found"]),
    ("plot: not a folder", None, ["plot", "nope"], 2, ["nope", "no such"]),
    ("plot: --x on a run folder", None, ["plot", "."], 2, ["not an energymin run folder"]),
    ("bench --repeats huge", None, ["bench", "--repeats", "1000000"], 2, ["--repeats in [1, 1000]"]),
    ("compare --plot onto a scene file", None, ["compare", "a", "b", "--plot", "scene.toml"], 2,
     ["--plot scene.toml", "figure file name"]),
    ("bench --plot not a figure", None, ["bench", "--problems", "sphere", "--nodes", "20", "--repeats", "1",
                                         "--plot", "x.toml"], 2, ["--plot x.toml", "figure file name"]),
    ("bench --markdown nowhere", None, ["bench", "--problems", "sphere", "--nodes", "20", "--repeats", "1",
                                        "--markdown", "no/dir/x.md"], 2, ["--markdown", "does not exist"]),
    ("an unknown option", None, ["run", "s.toml", "--bogus"], 2, ["unrecognized arguments"]),
    ("scheduler malformed", None, ["sweep", "nope.toml", "--scheduler", "x"], 2, ["nope.toml"]),
]


@pytest.mark.parametrize("label, text, argv, code, words", CLASSES, ids=[c[0] for c in CLASSES])
def test_each_class_of_error(tmp_path, label, text, argv, code, words):
    if text is not None:
        (tmp_path / "s.toml").write_text(text)
    (tmp_path / "mine.txt").write_text("the user's own file\n")
    before = snapshot(tmp_path)
    got, out, err = run_cli(argv, tmp_path)
    assert got == code, err
    for w in words:
        assert w in err, (w, err)
    assert "Traceback" not in err and len([ln for ln in err.splitlines() if ln.strip()]) <= 3
    assert snapshot(tmp_path) == before


def test_scheduler_checked_before_the_sweep_folder(tmp_path):
    (tmp_path / "s.toml").write_text('[base.membrane]\nkappa = 370.26\n[base.force]\nvalue = 1.0\n'
                                     '[grid]\n"force.value" = [1.0]\n')
    for address in ("x", "tcp://host", "tcp://h:0", "tcp://h:70000", "http://h:80"):
        code, out, err = run_cli(["sweep", "s.toml", "-o", "out", "--scheduler", address], tmp_path)
        assert code == 2 and "not a scheduler address" in err, (address, err)
        assert not (tmp_path / "out").exists()


def test_plot_of_a_sweep_table_with_a_non_number_in_a_result_column(tmp_path):
    """Found by the long profile: a ':' in first_overhang_t was an internal error."""
    (tmp_path / "sw").mkdir()
    (tmp_path / "sw" / "sweep.csv").write_text(
        "linkers.zeta,status,reason,converged,overhang,first_overhang_t,neck_radius,z_max,phi_pole,"
        "stop_reason,wall_time_s,folder\n"
        "0.1,done,,true,false,:,,1.0,0.5,,1.0,p0\n0.2,done,,true,false,,,2.0,0.4,,1.0,p1\n")
    before = snapshot(tmp_path)
    got, out, err = run_cli(["plot", "sw"], tmp_path)
    assert got == 2, err
    assert "sweep.csv" in err and "'first_overhang_t' is not numbers" in err
    assert snapshot(tmp_path) == before
