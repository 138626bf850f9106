"""The package's layers (docs/architecture.md): each imports only downward, no cycles,
and an import inside a function says why (``# lazy: <reason>``)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "energymin"
#: Bottom to top. A module may import its own layer and the layers below it.
LAYERS = ("physics", "kinetics", "scene", "solvers", "output", "verify", "app")
#: Modules at the top of the package: the public face and the deprecation shims.
TOP = {"energymin", "energymin.__main__", "energymin.extremes"}


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        yield ".".join(parts), path


def _layer(module):
    if module in TOP:
        return len(LAYERS)
    head = module.split(".")[1]
    assert head in LAYERS, f"{module} is in no layer folder ({', '.join(LAYERS)})"
    return LAYERS.index(head)


def _imports(path, module):
    """(imported energymin module, line, inside a function, the line's text) per import."""
    tree = ast.parse(path.read_text(), str(path))
    lines = path.read_text().splitlines()
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                names = [a.name for a in child.names]
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    base = ".".join(package.split(".")[: len(package.split(".")) - child.level + 1] + ([base] if base else []))
                names = [base] + [f"{base}.{a.name}" for a in child.names]
            else:
                visit(child, inner)
                continue
            text = lines[child.lineno - 1]
            targets = [n for n in names if n == "energymin" or n.startswith("energymin.")]
            found.append((targets, child.lineno, in_function, text))

    visit(tree, False)
    return found


MODULES = dict(_modules())


def _resolve(name):
    """The module an imported dotted name refers to (a name inside a module -> the module)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def test_every_module_is_in_a_layer():
    for module in MODULES:
        _layer(module)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_go_only_downward(module):
    mine = _layer(module)
    for targets, lineno, _, text in _imports(MODULES[module], module):
        for target in {_resolve(t) for t in targets} - {"energymin", ""}:
            assert _layer(target) <= mine, (
                f"{module}:{lineno} imports {target} from the layer above "
                f"({LAYERS[_layer(target)]} > {LAYERS[mine] if mine < len(LAYERS) else 'top'}): {text.strip()}")


def test_no_import_cycles():
    graph = {}
    for module, path in MODULES.items():
        graph[module] = {_resolve(t) for targets, _, inner, _ in _imports(path, module) if not inner
                         for t in targets} - {"", module, "energymin"}
    # a package's __init__ importing its submodules is not a cycle with them
    state, stack = {}, []

    def dfs(m):
        state[m] = "open"
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                cycle = stack[stack.index(n):] + [n]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if n not in state:
                dfs(n)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            dfs(m)


def test_function_local_imports_state_a_reason():
    bare = []
    for module, path in MODULES.items():
        for _, lineno, inner, text in _imports(path, module):
            if inner and "# lazy:" not in text:
                bare.append(f"{path.relative_to(PACKAGE.parent)}:{lineno}: {text.strip()}")
    assert not bare, "imports inside functions without '# lazy: <reason>':\n" + "\n".join(bare)


def test_the_checker_sees_an_upward_import(tmp_path):
    """The rule above can fail: a physics module importing the app is caught."""
    src = tmp_path / "energymin" / "physics"
    src.mkdir(parents=True)
    (src / "bad.py").write_text("from energymin.app import cli\n\ndef f():\n    import os\n")
    found = _imports(src / "bad.py", "energymin.physics.bad")
    targets = [t for ts, *_ in found for t in ts]
    assert "energymin.app" in targets and _layer("energymin.app") > _layer("energymin.physics.bad")
    assert any(inner and "# lazy:" not in text for _, _, inner, text in found)
