"""The package's layout: folders are layers, and imports run one way, down the floors.

Every import counts, also those inside functions (an import moved into a function to
dodge a cycle is still a cycle of the design). The rules:

* each folder (and each module at the root) imports only from the layers below it, in
  the order of :data:`LAYERS`; the package root (``hcde/__init__.py``, the facade) and
  the table of old module names (``hcde/deprecated.py``) stand above them all;
* no module reads another module's private name, imported or as an attribute;
* matplotlib is imported only under ``hcde/plotting/``;
* an import inside a function is of a third-party or standard module, never of hcde,
  and says why it is not at the top (a comment on its line or the line above);
* no file-level import cycle, within a folder either.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import hcde

PACKAGE = Path(hcde.__file__).parent

#: the floors, from the ground up; a module imports from its own floor and those below
LAYERS = ("errors", "lazy", "jit", "units", "limits", "specs", "solvers", "materials", "design",
          "membrane", "results", "actuator", "analysis", "time", "io", "protocols", "fitting",
          "surveys", "plotting", "explore", "cli")
#: above every floor: the facade and the table of old names
TOP = ("__init__", "__main__", "deprecated")
#: private names of other libraries that hcde uses on purpose, with the reason
FOREIGN_PRIVATE = {
    "_exit": "os._exit: end the process without the interpreter's teardown (hcde.cli.run)",
    "_replace": "namedtuple's public API",
    "_asdict": "namedtuple's public API",
    "_fields": "namedtuple's public API",
    "_REGISTRY": "pint's application registry (hcde.units)",
}


def _modules() -> dict[str, Path]:
    mods = {}
    for f in PACKAGE.rglob("*.py"):
        parts = ("hcde",) + f.relative_to(PACKAGE).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = f
    return mods


@functools.cache
def _parse(path: Path) -> ast.Module:
    return ast.parse(path.read_text())


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(mods):
    """(importer, imported module, imported name, node) for every hcde import."""
    out = []
    for name, f in mods.items():
        for node in ast.walk(_parse(f)):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and \
                    node.module.split(".")[0] == "hcde":
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    out.append((name, sub if sub in mods else node.module, alias.name, node))
            elif isinstance(node, ast.Import):
                out += [(name, a.name, "", node) for a in node.names
                        if a.name.split(".")[0] == "hcde"]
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


def layer_violations(mods) -> list[tuple[str, str]]:
    rank = {name: i for i, name in enumerate(LAYERS)}
    bad = []
    for importer, imported, name, _ in _imports(mods):
        low, high = _layer(importer), _layer(imported)
        if low in TOP:
            continue
        if imported == "hcde":
            if name != "__version__":  # the version is a leaf of data, not the facade
                bad.append((importer, f"hcde.{name} (the package root)"))
            continue
        if high in TOP or rank[high] > rank[low]:
            bad.append((importer, imported))
    return sorted(set(bad))


def test_every_folder_and_root_module_has_a_floor():
    floors = {_layer(m) for m in _modules()} - set(TOP)
    assert floors <= set(LAYERS), floors - set(LAYERS)


def test_imports_run_down_the_floors():
    assert layer_violations(_modules()) == []


def test_no_import_cycles():
    mods = _modules()
    graph: dict[str, set] = {}
    for importer, imported, name, _ in _imports(mods):
        if imported == "hcde" and name == "__version__":
            continue
        if imported in mods and imported != importer:
            graph.setdefault(importer, set()).add(imported)
    assert _cycles(graph) == []


def test_no_module_imports_another_modules_private_name():
    private = [(importer, imported, name) for importer, imported, name, _ in _imports(_modules())
               if name.startswith("_") and not name.startswith("__")
               and not imported.startswith(importer)]
    assert private == []


def _owned_private_names(tree) -> set[str]:
    """The private names a module defines: its functions, classes and globals, its classes'
    methods and class attributes, and the attributes it assigns on ``self``."""
    owned = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            owned.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            owned.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            owned.add(node.id)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            owned.add(node.target.id)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                re.fullmatch(r"_[a-z]\w*", node.value):
            owned.add(node.value)  # set through setattr or object.__setattr__ (frozen)
    return {n for n in owned if n.startswith("_")}


def private_attribute_uses(mods) -> list[str]:
    """``obj._name`` where the module does not define ``_name`` itself."""
    out = []
    for name, f in mods.items():
        tree = _parse(f)
        owned = _owned_private_names(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and \
                    not node.attr.startswith("__") and node.attr not in owned and \
                    node.attr not in FOREIGN_PRIVATE:
                out.append(f"{name}:{node.lineno}: {ast.unparse(node)}")
    return out


def test_no_private_attribute_is_used_across_modules():
    assert private_attribute_uses(_modules()) == []


def test_matplotlib_only_under_plotting():
    bad = []
    for name, f in _modules().items():
        if name.startswith("hcde.plotting"):
            continue
        for node in ast.walk(_parse(f)):
            mod = (node.module if isinstance(node, ast.ImportFrom) else
                   node.names[0].name if isinstance(node, ast.Import) else None)
            if mod and mod.split(".")[0] == "matplotlib":
                bad.append(f"{name}:{node.lineno}")
    assert bad == []


def function_imports(mods) -> list[str]:
    """Imports inside functions that import hcde, or that do not say why they are there."""
    bad = []
    for name, f in mods.items():
        lines = f.read_text().splitlines()
        tree = _parse(f)
        inner = set()
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                inner |= {id(n) for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))}
        for node in ast.walk(tree):
            if id(node) not in inner:
                continue
            mod = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
            here = lines[node.lineno - 1]
            above = lines[node.lineno - 2].strip() if node.lineno > 1 else ""
            if (mod or "").split(".")[0] == "hcde":
                bad.append(f"{name}:{node.lineno}: {here.strip()} (an hcde import in a function)")
            elif "#" not in here and not above.startswith("#"):
                bad.append(f"{name}:{node.lineno}: {here.strip()} (no reason given)")
    return bad


def test_imports_in_functions_are_optional_dependencies_with_their_reason():
    assert function_imports(_modules()) == []


def test_no_module_or_class_over_a_thousand_lines():
    long = []
    for name, f in _modules().items():
        text = f.read_text()
        if text.count("\n") > 1000:
            long.append(f"{name}: {text.count(chr(10))} lines")
        for node in ast.walk(_parse(f)):
            if isinstance(node, ast.ClassDef) and node.end_lineno - node.lineno >= 1000:
                long.append(f"{name}.{node.name}")
    assert long == []


def test_the_actuator_facade_is_small():
    from hcde.actuator import actuator

    tree = ast.parse(Path(actuator.__file__).read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Actuator")
    assert cls.end_lineno - cls.lineno + 1 < 600


def test_the_checks_see_what_they_check(tmp_path):
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    files = {
        "hcde.membrane.up": "from hcde.actuator.pair import Pair\n",
        "hcde.actuator.down": "from hcde.membrane.model import Membrane\n",
        "hcde.actuator.inner": "def f():\n    from hcde.errors import HCDEError\n",
        "hcde.actuator.silent": "def f():\n    import pandas\n",
        "hcde.actuator.said": "def f():\n    import pandas  # lazy: 0.3 s at import\n",
        "hcde.actuator.peek": "class A:\n    def _f(self):\n        self._x = 1\n"
                              "def g(a, b):\n    return a._x, b._y\n",
    }
    mods = {}
    for name, text in files.items():
        path = tmp_path / (name + ".py")
        path.write_text(text)
        mods[name] = path
    assert layer_violations(mods) == [("hcde.membrane.up", "hcde.actuator.pair")]
    assert [line.split(":")[0] for line in function_imports(mods)] == [
        "hcde.actuator.inner", "hcde.actuator.silent"]
    assert private_attribute_uses(mods) == ["hcde.actuator.peek:5: b._y"]
