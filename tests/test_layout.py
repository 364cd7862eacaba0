"""The package's imports run one way: no cycle, no module importing another's private name.

Every import counts, also those inside functions (an import moved into a function to
dodge a cycle is still a cycle of the design).
"""

import ast
from pathlib import Path

import pytest

import hcde

PACKAGE = Path(hcde.__file__).parent


def _modules() -> dict[str, Path]:
    mods = {}
    for f in PACKAGE.rglob("*.py"):
        parts = ("hcde",) + f.relative_to(PACKAGE).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = f
    return mods


def _imports(mods):
    """(importer, imported module, imported name) for every hcde import in the package."""
    out = []
    for name, f in mods.items():
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and \
                    node.module.startswith("hcde"):
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    out.append((name, sub if sub in mods else node.module, alias.name))
            elif isinstance(node, ast.Import):
                out += [(name, a.name, "") for a in node.names if a.name.startswith("hcde")]
    return out


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


@pytest.fixture(scope="module")
def package():
    """The package's modules and every hcde import in them, parsed once for both checks."""
    mods = _modules()
    return mods, _imports(mods)


def test_no_import_cycles(package):
    mods, imports = package
    graph: dict[str, set] = {}
    for importer, imported, name in imports:
        # the package root only for its version: a leaf of data, not the facade it re-exports
        if imported == "hcde" and name == "__version__":
            continue
        if imported in mods and imported != importer:
            graph.setdefault(importer, set()).add(imported)
    assert _cycles(graph) == []


def test_no_module_imports_another_modules_private_name(package):
    private = [(importer, imported, name) for importer, imported, name in package[1]
               if name.startswith("_") and not name.startswith("__")
               and not imported.startswith(importer)]
    assert private == []


def test_the_checks_see_a_cycle_when_there_is_one():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
