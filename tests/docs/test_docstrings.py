"""Every public name has a numpydoc docstring: a summary, a ``Parameters`` section that
names each parameter it takes (and no other), and a ``Returns`` (or ``Yields``) section
when it gives something back.

The public API is what the pages of ``docs/api`` list (``autofunction``, ``autoclass``,
``autoexception`` and their ``:members:``), the names of ``hcde.__all__``, and the public
methods and properties of all these classes that hcde defines. The docs build enforces the
same rules (``numpydoc_validation_checks`` in ``docs/conf.py``) on the pages' own names;
this test also covers the methods the pages do not show, and runs the docstrings'
``Examples`` (the docs build does not run doctests).
"""

from __future__ import annotations

import ast
import doctest
import importlib
import inspect
import re
import textwrap
from pathlib import Path

import pytest
from numpydoc.docscrape import NumpyDocString

import hcde

ROOT = Path(__file__).resolve().parents[2]
API = ROOT / "docs" / "api"

_DIRECTIVE = re.compile(r"^\.\. (?:auto(class|function|exception|data|module)|currentmodule):: (\S+)")


def _locate(name: str):
    """The object of a dotted name: the longest importable module, then attributes."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            obj = inspect.getattr_static(obj, attr) if inspect.isclass(obj) else getattr(obj, attr)
        return obj
    raise ImportError(name)


def _page_names() -> list[str]:
    """Dotted names of the functions, classes and members that the API pages document."""
    names: list[str] = []
    for rst in sorted(API.glob("*.rst")):
        module = None
        lines = rst.read_text(encoding="utf-8").splitlines()
        for i, line in enumerate(lines):
            m = _DIRECTIVE.match(line)
            if not m:
                continue
            kind, target = m.groups()
            if kind is None:  # currentmodule
                module = target
                continue
            if kind in ("data", "module"):
                continue  # data carry a #: comment, modules their own docstring
            full = target if target.startswith("hcde.") else f"{module}.{target}"
            names.append(full)
            # the options below the directive: ":members: a, b," possibly over several lines
            options = []
            for follow in lines[i + 1:]:
                if not follow.startswith("   "):
                    break
                options.append(follow.strip())
            text = " ".join(options)
            members = re.search(r":members:(.*?)(?=\s:\w[\w-]*:|$)", text)
            if members:
                names += [f"{full}.{x.strip()}" for x in members.group(1).split(",") if x.strip()]
    return names


def _methods(cls) -> list[str]:
    """Public methods and properties of ``cls`` that hcde defines (its bases included)."""
    found = []
    for base in cls.__mro__:
        if not base.__module__.startswith("hcde"):
            continue
        for key, value in vars(base).items():
            if key.startswith("_") or key in found:
                continue
            if isinstance(value, (staticmethod, classmethod)):
                value = value.__func__
            if isinstance(value, property) or (
                    inspect.isfunction(value) and value.__module__.startswith("hcde")):
                found.append(key)
    return found


def public_names() -> list[str]:
    names = _page_names() + [f"hcde.{n}" for n in hcde.__all__]
    for name in list(names):
        obj = _locate(name)
        if inspect.isclass(obj):
            names += [f"{name}.{m}" for m in _methods(obj)]
    return list(dict.fromkeys(names))


def _signature_parameters(obj) -> list[str] | None:
    target = obj.fget if isinstance(obj, property) else obj
    if isinstance(target, (staticmethod, classmethod)):
        target = target.__func__
    if isinstance(obj, property):
        return []
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return None
    out = []
    for i, p in enumerate(sig.parameters.values()):
        if i == 0 and p.name in ("self", "cls") and not inspect.isclass(target):
            continue
        out.append({p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name)
    return out


def _returns_or_yields(func) -> tuple[bool, bool]:
    """Whether the body of ``func`` (not its nested functions) returns a value, or yields."""
    try:
        source = textwrap.dedent(inspect.getsource(func))
    except (OSError, TypeError):
        return False, False
    tree = ast.parse(source).body[0]
    returns = yields = False
    stack = list(ast.iter_child_nodes(tree))
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        if isinstance(node, ast.Return) and node.value is not None and not (
                isinstance(node.value, ast.Constant) and node.value.value is None):
            returns = True
        if isinstance(node, (ast.Yield, ast.YieldFrom)):
            yields = True
        stack.extend(ast.iter_child_nodes(node))
    return returns, yields


def _raises_not_implemented_only(func) -> bool:
    try:
        body = ast.parse(textwrap.dedent(inspect.getsource(func))).body[0].body
    except (OSError, TypeError):
        return False
    body = [s for s in body if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant))]
    return len(body) == 1 and isinstance(body[0], ast.Raise)


def _documented(section) -> list[str]:
    names = []
    for p in section:
        names += [n.strip() for n in p.name.split(",") if n.strip()]
    return names


def _problems(name: str) -> list[str]:
    obj = _locate(name)
    if isinstance(obj, property):
        doc = inspect.cleandoc(obj.__doc__) if obj.__doc__ else inspect.getdoc(obj.fget)
    else:
        doc = inspect.getdoc(obj)
    if inspect.isclass(obj):
        doc = obj.__doc__ and inspect.cleandoc(obj.__doc__)  # not a base class's
    if not doc:
        return ["no docstring"]
    parsed = NumpyDocString(doc)
    problems = []
    if not "".join(parsed["Summary"]).strip():
        problems.append("no one-line summary")
    if isinstance(obj, property):
        return problems
    func = obj.__func__ if isinstance(obj, (staticmethod, classmethod)) else obj
    params = _signature_parameters(func)
    if params is not None:
        documented = _documented(parsed["Parameters"]) + _documented(parsed["Other Parameters"])
        bare = {p.lstrip("*") for p in params}
        missing = [p for p in params if p not in documented and p.lstrip("*") not in documented]
        unknown = [d for d in documented if d.lstrip("*") not in bare]
        if missing:
            problems.append(f"parameters not documented: {', '.join(missing)}")
        if unknown:
            problems.append(f"documented parameters it does not take: {', '.join(unknown)}")
        for p in parsed["Parameters"]:
            if not p.type.strip() and not p.name.startswith("*"):  # **kwargs need no type
                problems.append(f"parameter {p.name} has no type")
            if not "".join(p.desc).strip():
                problems.append(f"parameter {p.name} has no description")
    if inspect.isfunction(func) and not _raises_not_implemented_only(func):
        returns, yields = _returns_or_yields(func)
        if yields and not parsed["Yields"]:
            problems.append("yields but has no Yields section")
        elif returns and not yields and not parsed["Returns"]:
            problems.append("returns a value but has no Returns section")
    return problems


NAMES = public_names()


def test_the_walk_finds_the_public_api():
    # a guard against a walk that silently finds nothing (a renamed page, a changed directive)
    for name in ("hcde.Actuator", "hcde.Actuator.solve", "hcde.analysis.paths.voltage_path",
                 "hcde.fitting.static.fit", "hcde.surveys.run_survey", "hcde.State.voltage",
                 "hcde.errors.FoldPassed", "hcde.table1_design", "hcde.NeoHookean.derivatives"):
        assert name in NAMES, name
    assert len(NAMES) > 200


@pytest.mark.parametrize("name", NAMES)
def test_public_name_has_a_numpydoc_docstring(name):
    assert _problems(name) == []


def _examples() -> list[str]:
    out = []
    for name in NAMES:
        obj = _locate(name)
        if ">>>" in (obj.__doc__ or ""):
            out.append(name)
    return out


@pytest.mark.parametrize("name", _examples())
def test_the_examples_of_the_docstrings_hold(name):
    obj = _locate(name)
    test = doctest.DocTestParser().get_doctest(obj.__doc__, {}, name, None, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    result = runner.run(test, out=out.append)
    assert result.failed == 0, "".join(out)


def test_the_check_catches_an_undocumented_function(monkeypatch):
    import hcde.analysis.paths

    def undocumented(voltage, *, normalized=False):
        return voltage

    def half(voltage):
        """Half a voltage."""
        return voltage / 2

    monkeypatch.setattr(hcde.analysis.paths, "undocumented", undocumented, raising=False)
    monkeypatch.setattr(hcde.analysis.paths, "half", half, raising=False)
    assert _problems("hcde.analysis.paths.undocumented") == ["no docstring"]
    assert _problems("hcde.analysis.paths.half") == ["parameters not documented: voltage",
                                                   "returns a value but has no Returns section"]
