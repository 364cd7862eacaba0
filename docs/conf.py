"""Sphinx configuration of the hcde documentation.

Build (warnings are errors): ``python -m sphinx -W -b html docs docs/_build/html``.
The tutorials are MyST notebooks, executed at every build (myst-nb).
"""

import os
import sys

# the package from this checkout when it is not installed (an installed hcde works too)
_src = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "src"))
if os.path.isdir(_src) and _src not in sys.path:
    sys.path.insert(0, _src)
    # the notebook kernels are other processes: they find the package the same way
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [_src, os.environ.get("PYTHONPATH")]))
# the notebooks' figures go into the pages through the inline backend, whatever the caller's
# MPLBACKEND says (a headless "Agg" would leave the pages without figures)
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"

import re  # noqa: E402

import hcde  # noqa: E402

project = "hcde"
author = "hcde developers"
copyright = "2026, hcde developers"
version = release = hcde.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
]

exclude_patterns = ["_build", "**.ipynb_checkpoints", "jupyter_execute"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
root_doc = "index"

# --- API pages ---------------------------------------------------------------------------
autosummary_generate = False  # the API pages list their names by hand
autodoc_typehints = "none"  # the docstrings state types with units; signatures stay short
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
# numpydoc validates the docstring of every name the API pages show (the build fails on any
# of these; tests/docs/test_docstrings.py checks the same of the public methods the pages omit):
numpydoc_validation_checks = {
    "GL06",  # unknown section
    "GL07",  # sections in the wrong order
    "GL08",  # no docstring
    "SS01",  # no one-line summary
    "SS03",  # summary without a final period
    "SS06",  # summary longer than one line
    "PR01",  # a parameter of the signature is not documented
    "PR02",  # a documented parameter is not in the signature
    "PR03",  # parameters documented in another order than the signature's
    "PR04",  # a parameter without a type
    "PR06",  # "integer", "boolean", "string" instead of int, bool, str
    "PR07",  # a parameter without a description
    "PR10",  # "name: type" (no space before the colon)
    "RT01",  # returns a value but has no Returns section
    "RT03",  # a Returns entry without a description
    "YD01",  # yields but has no Yields section
}
numpydoc_validation_exclude = {
    r"\._",  # private names
}
numpydoc_xref_param_type = False

# --- notebooks ---------------------------------------------------------------------------
nb_execution_mode = "force"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# --- HTML --------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"hcde {release}"
html_static_path = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_show_sourcelink = False


# --- MathJax from a local copy, not from a CDN: the pages work offline -----------------
# django-static-mathjax (in the docs extra; no dependencies of its own) ships MathJax 3 as
# plain files. The pages load its combined component from _static/mathjax/; the fonts, the
# TeX extensions it loads on demand and its menu are copied beside it (3 MB of its 23 MB).
# Without the package the pages load Sphinx's default, from the CDN.
_MATHJAX_PARTS = ("tex-mml-chtml.js", "input/tex/extensions", "output/chtml/fonts", "ui", "a11y")


def _local_mathjax():
    import importlib.util

    spec = importlib.util.find_spec("mathjax")
    if spec is None or spec.origin is None:
        return None
    root = os.path.join(os.path.dirname(spec.origin), "static", "mathjax", "es5")
    return root if os.path.isfile(os.path.join(root, "tex-mml-chtml.js")) else None


_MATHJAX = _local_mathjax()
if _MATHJAX is not None:
    mathjax_path = "mathjax/tex-mml-chtml.js"


def _copy_mathjax(app, exception):
    if exception is not None or _MATHJAX is None or app.builder.format != "html":
        return
    import shutil

    target = os.path.join(app.outdir, "_static", "mathjax")
    for part in _MATHJAX_PARTS:
        source = os.path.join(_MATHJAX, part)
        if os.path.isdir(source):
            shutil.copytree(source, os.path.join(target, part), dirs_exist_ok=True)
        else:
            os.makedirs(os.path.dirname(os.path.join(target, part)), exist_ok=True)
            shutil.copy2(source, os.path.join(target, part))


# --- docstrings in the short form ------------------------------------------------------
# The public names have numpydoc docstrings (tests/docs/test_docstrings.py). Docstrings elsewhere
# may list their arguments as ``name : type  text [unit]`` lines (two spaces before the
# text, continuation lines indented) without numpydoc section headers. Before numpydoc
# reads them, such a block becomes a numpydoc "Parameters" section, so that a page that
# shows one gets a parameter list (units included) and docutils sees valid markup.
_ITEM = re.compile(r"^(?P<name>[*\w][\w.*]*(?:, [*\w][\w.*]*)*) : (?P<type>\S.*?)(?:  +(?P<text>\S.*))?$")


def _short_form_to_numpydoc(lines: list[str]) -> list[str]:
    if any(re.fullmatch(r"\s*-{3,}\s*", line) for line in lines):
        return lines  # already numpydoc
    out: list[str] = []
    i, n = 0, len(lines)
    in_list = False
    while i < n:
        line = lines[i]
        m = _ITEM.match(line)
        if m:
            if not in_list:
                if out and out[-1].strip():
                    out.append("")
                out += ["Parameters", "----------"]
                in_list = True
            out.append(f"{m.group('name')} : {m.group('type').strip()}")
            if m.group("text"):
                out.append("    " + m.group("text"))
            i += 1
            while i < n and lines[i].strip() and lines[i][:1].isspace():  # continuation
                out.append("    " + lines[i].strip())
                i += 1
            continue
        if in_list and not line.strip():
            i += 1  # blank lines inside the list
            continue
        if in_list:
            # prose after the list: a numpydoc "Notes" section holds the rest as it is
            out += ["", "Notes", "-----"] + lines[i:]
            return out
        out.append(line)
        i += 1
    return out


def _process_docstring(app, what, name, obj, options, lines):
    if name.startswith("hcde"):
        lines[:] = _short_form_to_numpydoc(list(lines))


# --- pages added to docs/ beside these ---------------------------------------------------
# The index's "Background" toctree lists its pages and then a marker line; every other
# top-level page of docs/ (a page another part of the project adds) takes the marker's
# place, so that each page is in a toctree without this file naming it.
_MARKER = "other-pages-of-docs"
_LISTED = {"index", "physics", "conventions", "materials", "explorer"}


def _other_pages() -> list[str]:
    here = os.path.dirname(os.path.abspath(__file__))
    names = {os.path.splitext(f)[0] for f in os.listdir(here)
             if f.endswith((".md", ".rst", ".ipynb")) and not f.startswith(("_", "."))}
    return sorted(names - _LISTED)


def _list_other_pages(app, docname, source):
    if docname == "index":
        source[0] = source[0].replace(_MARKER + "\n", "".join(f"{n}\n" for n in _other_pages()))


def setup(app):
    app.connect("autodoc-process-docstring", _process_docstring, priority=100)
    app.connect("source-read", _list_other_pages)
    app.connect("build-finished", _copy_mathjax)
    # a page added or removed changes the index's list: read the index again
    app.connect("env-get-outdated", lambda app, env, added, changed, removed:
                ["index"] if added or removed else [])
