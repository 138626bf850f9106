"""Write docs/api.md, the public API of energymin, and the module table of
docs/architecture.md, from the docstrings.

    python docs/make_api.py           # rewrite both
    python docs/make_api.py --check   # exit 1 when either is not what this writes

docs/api.md: every name of ``energymin.__all__`` (the public face,
energymin/__init__.py) under one of :data:`GROUPS`, with its signature,
where it is defined and its docstring as written; a class also gets its
public methods and properties, a module its own ``__all__``.

docs/architecture.md: between its two ``modules`` markers, one row per
module of the package, layer by layer (the order of ``LAYERS`` in
tests/test_layers.py), with the first paragraph of the module's docstring.
The rest of that page is written by hand.

tests/test_api.py checks that both are what this script writes now, so a
changed docstring, a new module or a new public name means running it
again.  It imports the package from the repository it lives in, whatever
the current folder.
"""

import argparse
import ast
import inspect
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
API_MD = ROOT / "docs" / "api.md"
ARCHITECTURE_MD = ROOT / "docs" / "architecture.md"
LAYERS_TEST = ROOT / "tests" / "test_layers.py"
MODULES_BEGIN = "<!-- modules: written by docs/make_api.py from the module docstrings -->"
MODULES_END = "<!-- end of modules -->"

#: Section heading -> the public names it holds, in the order shown.
GROUPS = (
    ("Scenes", ("load_scene", "scene_from_dict", "scene_to_dict", "with_changes", "describe", "SceneError")),
    ("Equilibria", ("solve", "solve_bvp", "check_gradient", "check_hessian")),
    ("Kinetics and sweeps", ("simulate", "sweep", "load_sweep")),
    ("Output folders", ("run_scene", "run_kinetics", "read_run", "read_shapes", "read_series")),
    ("Comparing profiles", ("compare", "read_profile")),
    ("Results", ("Equilibrium", "Run", "BvpResult")),
    ("Figures", ("plot_profile", "plot_curvature", "profile_figure", "timecourse_figure")),
    ("Closed forms", ("closed_forms",)),
)


def _import_energymin():
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    import energymin

    return energymin


def _doc(obj):
    text = inspect.getdoc(obj)
    return ["```text", text, "```"] if text else ["*(no docstring)*"]


def _summary(obj):
    text = inspect.getdoc(obj) or ""
    return text.split("\n\n")[0].replace("\n", " ").replace("|", "\\|")


def _where(obj):
    if inspect.ismodule(obj):
        return obj.__name__
    return f"{obj.__module__}.{obj.__qualname__}"


def _signature(obj, method=False):
    """``(a, b=1)``: the call's parameters (a method's without ``self``)."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return "(...)"
    if method:
        sig = sig.replace(parameters=list(sig.parameters.values())[1:])
    return str(sig)


def _members(cls):
    """The public methods and properties a class defines itself, in definition order."""
    out = []
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(value, property):
            out.append((name, value, "property"))
        elif inspect.isfunction(value):
            out.append((name, value, "method"))
    return out


def _entry(name, obj):
    """The lines of one public name: a heading, its signature, where it is defined, its docstring."""
    if inspect.ismodule(obj):
        lines = [f"### `energymin.{name}`", "", f"The module `{_where(obj)}`.", ""] + _doc(obj)
        for member in getattr(obj, "__all__", ()):
            value = getattr(obj, member)
            if callable(value):
                lines += ["", f"#### `{name}.{member}`", "", f"`{name}.{member}{_signature(value)}`", ""]
                lines += _doc(value)
            else:
                lines += ["", f"#### `{name}.{member}`", "", f"`{name}.{member} = {value!r}`"]
        return lines
    if inspect.isclass(obj):
        lines = [f"### `energymin.{name}`", "", f"A class, defined in `{_where(obj)}`.", ""] + _doc(obj)
        for member, value, kind in _members(obj):
            if kind == "property":
                lines += ["", f"#### `{name}.{member}`", "", f"(property) {_summary(value) or '*(no docstring)*'}"]
            else:
                lines += ["", f"#### `{name}.{member}`", "", f"`{name}.{member}{_signature(value, method=True)}`", ""]
                lines += _doc(value)
        return lines
    return [f"### `energymin.{name}`", "", f"`energymin.{name}{_signature(obj)}`, defined in `{_where(obj)}`.",
            ""] + _doc(obj)


def render():
    """The text of docs/api.md for the package as it is now.

    Raises
    ------
    ValueError
        A public name in no group of :data:`GROUPS`, or a grouped name that
        is not public (naming them).
    """
    energymin = _import_energymin()
    public = [n for n in energymin.__all__ if n != "__version__"]
    grouped = [n for _, names in GROUPS for n in names]
    missing = [n for n in public if n not in grouped]
    extra = [n for n in grouped if n not in public]
    if missing or extra:
        raise ValueError("docs/make_api.py GROUPS out of step with energymin.__all__: "
                         + "; ".join(filter(None, [missing and f"not in a group: {', '.join(missing)}",
                                                   extra and f"not public: {', '.join(extra)}"])))
    lines = [
        "# The public API",
        "",
        "<!-- Written by docs/make_api.py from the docstrings; do not edit by hand:",
        "     run `python docs/make_api.py` (tests/test_api.py checks it is current). -->",
        "",
        f"`import energymin` (version {energymin.__version__}) is enough for a script or a notebook:",
        "every name below is an attribute of the package, loaded on first use. The",
        "package's own docstring:",
        "",
        *_doc(energymin),
        "",
        "| name | what it is | defined in |",
        "|---|---|---|",
    ]
    for _, names in GROUPS:
        for n in names:
            obj = getattr(energymin, n)
            lines.append(f"| [`{n}`](#{_anchor(n)}) | {_summary(obj)} | `{_where(obj)}` |")
    for heading, names in GROUPS:
        lines += ["", f"## {heading}"]
        for n in names:
            lines += [""] + _entry(n, getattr(energymin, n))
    return "\n".join(lines) + "\n"


def _anchor(name):
    """GitHub's anchor of the heading `energymin.<name>` (lower case, punctuation dropped)."""
    return "".join(c for c in f"energymin.{name}".lower() if c.isalnum() or c in "-_")


def _layers():
    """The layer folders bottom to top: ``LAYERS`` of tests/test_layers.py."""
    for node in ast.parse(LAYERS_TEST.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(getattr(n, "id", None) == "LAYERS" for n in node.targets):
            return ast.literal_eval(node.value)
    raise ValueError(f"{LAYERS_TEST}: no LAYERS tuple")


def module_table():
    """The module rows of docs/architecture.md: layer, module, its docstring's first paragraph."""
    package = ROOT / "energymin"
    order = {name: k for k, name in enumerate(_layers())}
    rows = []
    for path in package.rglob("*.py"):
        rel = path.relative_to(package)
        layer = rel.parts[0] if len(rel.parts) > 1 else "top"
        doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or "*(no docstring)*"
        first = " ".join(doc.split("\n\n")[0].split()).replace("|", "\\|")
        rows.append((order.get(layer, len(order)), layer, rel.as_posix(), first))
    lines = ["| layer | module | what it is |", "|---|---|---|"]
    lines += [f"| {layer} | `{module}` | {first} |" for _, layer, module, first in sorted(rows)]
    return "\n".join(lines)


def render_architecture():
    """The text of docs/architecture.md with its module table as the package is now.

    Raises
    ------
    ValueError
        The page lacks the two ``modules`` markers.
    """
    text = ARCHITECTURE_MD.read_text(encoding="utf-8")
    if text.count(MODULES_BEGIN) != 1 or text.count(MODULES_END) != 1:
        raise ValueError(f"{ARCHITECTURE_MD}: needs one line {MODULES_BEGIN} and one {MODULES_END}")
    head, rest = text.split(MODULES_BEGIN)
    _, tail = rest.split(MODULES_END)
    return f"{head}{MODULES_BEGIN}\n{module_table()}\n{MODULES_END}{tail}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when a page is not current")
    args = ap.parse_args(argv)
    pages = ((API_MD, render()), (ARCHITECTURE_MD, render_architecture()))
    if args.check:
        stale = [str(path) for path, text in pages
                 if (path.read_text(encoding="utf-8") if path.is_file() else "") != text]
        if stale:
            print(f"out of date: {', '.join(stale)}: run python docs/make_api.py", file=sys.stderr)
            return 1
        return 0
    for path, text in pages:
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
