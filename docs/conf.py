"""Sphinx configuration of the rccvrptw documentation site.

Build (strict, as in CI), from the repository root::

    python -m sphinx -T -W --keep-going -n -b html docs docs/_build/html

Markdown pages and the notebooks of ``examples/`` (reached through the ``docs/examples``
symbolic link) are read by myst-nb; the notebooks are executed during the build, so a
notebook that fails fails the build. Nothing is fetched from the network.
"""

from __future__ import annotations

import os
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TypeVar

from sphinx.util.docstrings import prepare_docstring

ROOT = Path(__file__).resolve().parent.parent
# Document (and execute the notebooks against) the checkout this file belongs to: the
# notebooks' kernels inherit PYTHONPATH.
sys.path.insert(0, str(ROOT))
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, (str(ROOT), os.environ.get("PYTHONPATH"))))

project = "rccvrptw"
author = "rccvrptw developers"
copyright = "rccvrptw developers"
try:
    release = version("rccvrptw")
except PackageNotFoundError:  # pragma: no cover - building from an uninstalled checkout
    release = "unknown"
version = release

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "sphinx.ext.mathjax",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "jupyter_execute", "**.ipynb_checkpoints", "examples/README.md"]
root_doc = "index"

# -- Markdown (MyST) ------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# -- Notebooks (myst-nb) --------------------------------------------------------------------
# Every notebook is executed on every build (they are stored without outputs); an error in a
# cell fails the build.
nb_execution_mode = "force"
nb_execution_timeout = 180
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# -- API reference (autodoc, napoleon for the numpydoc sections) -----------------------------
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
autodoc_preserve_defaults = True
# An override without a docstring of its own is not shown with its base class's (argparse's...).
autodoc_inherit_docstrings = False
# Array aliases are shown by name (``FloatArray``), not expanded to numpy's generic types.
autodoc_type_aliases = {"FloatArray": "FloatArray", "IntArray": "IntArray", "ArrayLike": "ArrayLike"}
autosummary_generate = False
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
napoleon_preprocess_types = False
napoleon_attr_annotations = True

# Cross-references are checked (``-n``); without intersphinx (no network at build time), names
# of the standard library and of third-party packages cannot resolve. Only those namespaces are
# ignored here, never rccvrptw's or robot_stack's own.
_EXTERNAL = (
    r"(builtins|typing|typing_extensions|collections|collections\.abc|os|pathlib|io|enum|dataclasses|"
    r"datetime|logging|argparse|importlib|numbers|types|random|concurrent|multiprocessing|"
    r"numpy|np|numpy\.typing|npt|pandas|pd|matplotlib|plt|pyomo|highspy|numba|pydantic|networkx|nx|"
    r"tqdm|dask|distributed|vrplib|ortools|hypothesis)(\..+)?"
)
nitpick_ignore_regex = [
    (r"py:(class|obj|data|func|meth|attr|exc|mod)", _EXTERNAL),
]

# -- HTML ------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"rccvrptw {release}"


# -- Re-exported names -----------------------------------------------------------------------
# Objects are documented where they are defined (``rccvrptw.problem.ProblemData``), but users
# and docstrings name them where they are imported from (``rccvrptw.ProblemData``, or
# ``ProblemData`` in a module that imports it). A reference that does not resolve by name is
# resolved by object: the name is imported as Python would (absolute, then relative to the
# referring module), and the reference goes to the documented name of that same object.
# A reference that names no importable object still fails the build.


def _import_object(name: str) -> object | None:
    """The object ``name`` denotes (``package.module.attr.attr``), or ``None``."""
    import importlib

    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _documented_names(env: object) -> dict[int, str]:
    """``id(object) -> documented name`` for every documented rccvrptw/robot_stack object."""
    cache = getattr(env, "_rccvrptw_documented", None)
    if cache is None:
        cache = {}
        for name in env.get_domain("py").objects:  # type: ignore[attr-defined]
            if name.split(".")[0] in ("rccvrptw", "robot_stack"):
                obj = _import_object(name)
                if obj is not None and not isinstance(obj, int | float | str | bytes | bool | tuple):
                    cache.setdefault(id(obj), name)
        env._rccvrptw_documented = cache  # type: ignore[attr-defined]
    return cache


def _imported_name(module: str, name: str) -> str | None:
    """Where ``name`` comes from in ``module``'s imports (those under ``TYPE_CHECKING`` too)."""
    import ast
    import importlib
    import inspect

    try:
        tree = ast.parse(inspect.getsource(importlib.import_module(module)))
    except (ImportError, OSError, TypeError, SyntaxError):
        return None
    head, _, rest = name.partition(".")
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                if (alias.asname or alias.name) == head:
                    return ".".join(filter(None, (node.module, alias.name, rest)))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.asname == head or (alias.asname is None and alias.name.split(".")[0] == head):
                    return ".".join(filter(None, ((alias.name if alias.asname else head), rest)))
    return None


def _is_project(name: str) -> bool:
    return name.split(".")[0] in ("rccvrptw", "robot_stack")


def _defining_module(node) -> str | None:  # type: ignore[no-untyped-def]
    """The module that defines the object whose description contains ``node``.

    A re-exported object is documented under its package (``rccvrptw.io.write_solution``),
    but its docstring and annotations use the names of the module that defines it.
    """
    from sphinx import addnodes

    parent = node.parent
    while parent is not None:
        if isinstance(parent, addnodes.desc):
            for signature in parent.findall(addnodes.desc_signature):
                module, fullname = signature.get("module"), signature.get("fullname")
                if module and fullname:
                    obj = _import_object(f"{module}.{fullname}")
                    obj = getattr(obj, "fget", obj)  # a property's getter knows its module
                    defined_in = getattr(obj, "__module__", None)
                    if isinstance(defined_in, str):
                        return defined_in
                break  # an instance attribute or a constant: ask the enclosing description
        parent = parent.parent
    return None


def _resolve_reexport(app, env, node, contnode):  # type: ignore[no-untyped-def]
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip("~.")
    module = node.get("py:module") or ""
    cls = node.get("py:class")
    candidates = [f"{module}.{cls}.{target}"] if module and cls else []
    candidates += [f"{module}.{target}"] if module else []
    candidates.append(target)
    defining = _defining_module(node)
    for scope in dict.fromkeys(m for m in (module, defining) if m):
        if scope != module:
            candidates.append(f"{scope}.{target}")
        origin = _imported_name(scope, target)
        if origin is not None:
            if not _is_project(origin):
                # A name of the standard library or a third-party package (no intersphinx).
                return contnode
            candidates.append(origin)
    for candidate in candidates:
        if not _is_project(candidate):
            continue
        obj = _import_object(candidate)
        if obj is None:
            continue
        if isinstance(obj, TypeVar):
            # A type variable of a signature: nothing to link to.
            return contnode
        origin_module = getattr(getattr(obj, "__origin__", None), "__module__", None)
        if isinstance(origin_module, str) and not _is_project(origin_module):
            # A project-level alias of a third-party type (``FloatArray = NDArray[np.float64]``).
            return contnode
        documented = _documented_names(env).get(id(obj))
        if documented is None or documented == candidate:
            continue
        domain = env.get_domain("py")
        return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], documented, node, contnode)
    return None


def _reset_documented(app, env, *args):  # type: ignore[no-untyped-def]
    if hasattr(env, "_rccvrptw_documented"):
        del env._rccvrptw_documented


# -- Docstring processing ----------------------------------------------------------------------
# napoleon reads the first line of an attribute's docstring as "type: description"; the
# project's one-line attribute and property docstrings (``#:`` comments) are prose, so napoleon
# is kept off them. NamedTuple fields ("Alias for field number N") are described in their
# class's "Attributes" section, not as members of their own.

_PROSE = ("attribute", "data", "property")


def _keep_prose(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    if what in ("data", "attribute") and lines and not isinstance(obj, type):
        # A constant without a ``#:`` comment: autodoc falls back to its type's docstring.
        own = prepare_docstring(type(obj).__doc__ or "")
        if [line.strip() for line in lines if line.strip()] == [line.strip() for line in own if line.strip()]:
            lines[:] = []
    if what in _PROSE:
        app.env._rccvrptw_prose = list(lines)  # type: ignore[attr-defined]


def _restore_prose(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    kept = getattr(app.env, "_rccvrptw_prose", None)
    if what in _PROSE and kept is not None:
        lines[:] = kept
    app.env._rccvrptw_prose = None  # type: ignore[attr-defined]


def _skip_member(app, what, name, obj, skip, options):  # type: ignore[no-untyped-def]
    doc = getattr(obj, "__doc__", None) or ""
    if what == "class" and isinstance(doc, str) and doc.startswith("Alias for field number"):
        return True
    return None


def _alias_names_in_unions() -> None:
    """Show an alias inside a union by its name (Sphinx would print ``TypeAliasForwardRef('FloatArray')``)."""
    from sphinx.util import inspect as sphinx_inspect

    forward_ref = getattr(sphinx_inspect, "TypeAliasForwardRef", None)
    if forward_ref is not None:
        forward_ref.__repr__ = lambda self: str(self.name)


def setup(app):  # type: ignore[no-untyped-def]
    _alias_names_in_unions()
    app.connect("env-updated", _reset_documented)
    app.connect("autodoc-process-docstring", _keep_prose, priority=100)
    app.connect("autodoc-process-docstring", _restore_prose, priority=900)
    app.connect("autodoc-skip-member", _skip_member)
    app.connect("missing-reference", _resolve_reexport)
