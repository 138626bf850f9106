"""Run the tutorial's code blocks, in order, as a learner would.

    python docs/tutorial/run_tutorial.py [PAGE.md ...] [--figures DIR] [--keep DIR]

Every page of docs/tutorial/ (or the pages named) runs in a fresh, empty folder:
```console blocks command by command in bash (a command starts with "$ "; `energymin` is
this checkout's command line), ```python blocks in one namespace per page. A command that
should fail says so at the end of its line (`# exit 1`, `# exit 2`); any other exit code
fails the page. --figures copies the PNGs a page shows to DIR/<page>/ (how the figures in
docs/tutorial/figures/ are made); --keep leaves the working folders in DIR.
tests/test_tutorial.py runs every page through :func:`run_page`.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
BLOCK = re.compile(r"^```(console|python)\n(.*?)^```\n", re.S | re.M)
EXPECT = re.compile(r"#\s*exit\s+(\d+)\s*$")


def pages():
    """The tutorial's pages in reading order (numbered pages, then the exercises)."""
    return sorted(HERE.glob("[0-9]*.md")) + [HERE / "exercises.md"]


def blocks(page):
    """(kind, code, line number) of every console and python block of a page."""
    text = Path(page).read_text(encoding="utf-8")
    return [(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1) for m in BLOCK.finditer(text)]


def commands(code):
    """The commands of a console block: a line starting with "$ " and the lines after it
    up to the next "$ " line (a here-document's body). Console blocks show no output."""
    cmds = []
    for line in code.splitlines():
        if line.startswith("$ "):
            cmds.append(line[2:])
        elif cmds:
            cmds[-1] += "\n" + line
    return cmds


def _command_shim(folder):
    """A folder with an `energymin` executable that runs this checkout's package."""
    bin_dir = Path(folder) / ".bin"
    bin_dir.mkdir()
    shim = bin_dir / "energymin"
    shim.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m energymin "$@"\n')
    shim.chmod(shim.stat().st_mode | stat.S_IEXEC)
    return bin_dir


class PageError(AssertionError):
    """A block of a tutorial page did not do what the page says."""


def run_page(page, workdir, timeout=600):
    """Run one page's blocks in ``workdir`` (an empty folder); raise PageError on the first
    command with an unexpected exit code or the first python block that raises."""
    page = Path(page).resolve()
    workdir = Path(workdir)
    env = dict(os.environ)
    env["PATH"] = f"{_command_shim(workdir)}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = f"{ROOT}{os.pathsep}{env.get('PYTHONPATH', '')}".rstrip(os.pathsep)
    env["MPLBACKEND"] = "Agg"
    namespace = {"__name__": f"tutorial_{page.stem}"}
    old_cwd, old_env = os.getcwd(), dict(os.environ)
    sys.path.insert(0, str(ROOT))
    try:
        os.chdir(workdir)
        os.environ.update(env)  # python blocks that call the command line find it too
        for kind, code, line in blocks(page):
            if kind == "console":
                for cmd in commands(code):
                    m = EXPECT.search(cmd.splitlines()[0])
                    want = int(m.group(1)) if m else 0
                    proc = subprocess.run(["bash", "-c", cmd], cwd=workdir, env=env, capture_output=True,
                                          text=True, timeout=timeout)
                    if proc.returncode != want:
                        raise PageError(f"{page.name}:{line}: `{cmd}` exited {proc.returncode}, the page says "
                                        f"{want}\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
            else:
                try:
                    exec(compile(code, f"{page.name}:{line}", "exec"), namespace)
                except Exception as err:  # the page's reader would see this traceback
                    raise PageError(f"{page.name}:{line}: the python block raised {type(err).__name__}: {err}") from err
    finally:
        os.chdir(old_cwd)
        os.environ.clear()
        os.environ.update(old_env)
        sys.path.remove(str(ROOT))
    return namespace


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("pages", nargs="*", type=Path)
    ap.add_argument("--figures", type=Path, help="copy the PNGs each page wrote to FIGURES/<page>/")
    ap.add_argument("--keep", type=Path, help="keep the working folders under KEEP/<page>/")
    args = ap.parse_args(argv)
    for page in args.pages or pages():
        if args.keep:
            work = args.keep / page.stem
            work.mkdir(parents=True, exist_ok=False)
        else:
            work = Path(tempfile.mkdtemp(prefix=f"tutorial-{page.stem}-"))
        try:
            run_page(page, work)
            print(f"{page.name}: ok")
            if args.figures:
                dest = args.figures / page.stem
                dest.mkdir(parents=True, exist_ok=True)
                text = page.read_text(encoding="utf-8")
                for png in work.rglob("*.png"):
                    name = "_".join(png.relative_to(work).parts)
                    if f"figures/{page.stem}/{name}" in text:  # only the figures the page shows
                        shutil.copyfile(png, dest / name)
        finally:
            if not args.keep:
                shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
