"""The import graph of the packages: no cycles, and no import up the layer order.

Layers, bottom to top (``docs/architecture.md``)::

    data     errors, problem, uncertainty, schedule, schedule_jit, evaluate, result, methods,
             arcs, highs, io, calibration, progress, compiled,
             objective
    solvers  enumeration, construct, milp, bp, hgs      (they do not import each other)
    solve    solve
    studies  simulate, pareto, bench, plotting, testing
    api      the ``rccvrptw`` package itself (its ``__init__`` re-exports the public names)
    cli      cli, __main__
    robot    robot_stack (uses rccvrptw's public API, never the reverse)

Every ``import`` counts for the layer order, wherever it is written (module level, inside a
function, under ``TYPE_CHECKING``); cycles are those of the imports executed at run time (a
``TYPE_CHECKING`` import between two modules of one layer, e.g. ``problem`` and
``uncertainty`` naming each other's types, is no cycle). ``robot_stack`` may import only
public names of ``rccvrptw`` (no ``_private`` module or name) and, of the command line, only
the public plumbing modules :data:`PUBLIC_CLI_MODULES`. Run ``python tests/test_layers.py`` to list every violation.
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("rccvrptw", "robot_stack")

DATA, SOLVERS, SOLVE, STUDIES, API, CLI, ROBOT = range(7)
LAYER_NAMES = ("data", "solvers", "solve", "studies", "api", "cli", "robot_stack")

#: Layer of each top-level part of ``rccvrptw`` (a module or a subpackage).
LAYERS: dict[str, int] = {
    **dict.fromkeys(
        (
            "errors",
            "problem",
            "uncertainty",
            "schedule",
            "schedule_jit",
            "evaluate",
            "result",
            "methods",
            "arcs",
            "highs",
            "io",
            "calibration",
            "progress",
            "compiled",
            "objective",
        ),
        DATA,
    ),
    **dict.fromkeys(("enumeration", "construct", "milp", "bp", "hgs"), SOLVERS),
    "solve": SOLVE,
    **dict.fromkeys(("simulate", "pareto", "bench", "plotting", "testing"), STUDIES),
    **dict.fromkeys(("cli", "__main__"), CLI),
}

#: The command-line modules ``robot_stack`` may use (parser class, runner, argparse types).
PUBLIC_CLI_MODULES = frozenset({"rccvrptw.cli.runner", "rccvrptw.cli.arguments"})


class Import(NamedTuple):
    """One internal import: the module imported, where, which names, and whether only for type checking."""

    target: str
    line: int
    names: tuple[str, ...]
    typing_only: bool


#: module -> imported module -> its first import in that module (``typing_only`` if every one is).
Graph = dict[str, dict[str, Import]]


def module_name(path: Path) -> str:
    """``rccvrptw/milp/__init__.py`` -> ``rccvrptw.milp``; ``rccvrptw/solve.py`` -> ``rccvrptw.solve``."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    """Every module of the packages, by dotted name."""
    return {module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _absolute(module: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _is_type_checking(node: ast.AST) -> bool:
    test = node.test if isinstance(node, ast.If) else None
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _import_nodes(tree: ast.AST, typing_only: bool = False) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool]]:
    for child in ast.iter_child_nodes(tree):
        if isinstance(child, ast.Import | ast.ImportFrom):
            yield child, typing_only
        elif isinstance(child, ast.If) and _is_type_checking(child):
            for stmt in child.body:
                yield from _import_nodes(ast.Module(body=[stmt], type_ignores=[]), True)
            for stmt in child.orelse:
                yield from _import_nodes(ast.Module(body=[stmt], type_ignores=[]), typing_only)
        else:
            yield from _import_nodes(child, typing_only)


def imports(module: str, path: Path, known: set[str]) -> Iterator[Import]:
    """Every internal import in the file, at any depth."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node, typing_only in _import_nodes(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in PACKAGES:
                    yield Import(alias.name, node.lineno, (), typing_only)
            continue
        target = _absolute(module, path, node)
        if target.split(".")[0] not in PACKAGES:
            continue
        plain: list[str] = []
        for alias in node.names:
            sub = f"{target}.{alias.name}"
            if sub in known:  # ``from pkg import submodule``
                yield Import(sub, node.lineno, (), typing_only)
            else:
                plain.append(alias.name)
        if plain:
            yield Import(target, node.lineno, tuple(plain), typing_only)


def layer(module: str) -> int:
    """The layer of a module (:data:`LAYERS`; unknown parts of ``rccvrptw`` fail loudly)."""
    parts = module.split(".")
    if parts[0] == "robot_stack":
        return ROBOT
    if len(parts) == 1:
        return API
    if parts[1] not in LAYERS:
        raise AssertionError(f"{module}: not in any layer; add {parts[1]!r} to LAYERS in tests/test_layers.py")
    return LAYERS[parts[1]]


def _part(module: str) -> str:
    return ".".join(module.split(".")[:2])


def graph() -> Graph:
    """The internal imports of every module."""
    mods = modules()
    known = set(mods)
    edges: Graph = {}
    for name, path in mods.items():
        out: dict[str, Import] = {}
        for imp in imports(name, path, known):
            if imp.target == name:
                continue
            prev = out.get(imp.target)
            if prev is not None:
                imp = Import(
                    imp.target, min(prev.line, imp.line), prev.names + imp.names, prev.typing_only and imp.typing_only
                )
            out[imp.target] = imp
        edges[name] = out
    return edges


def upward_imports(edges: Graph) -> list[str]:
    """Imports of a higher layer (type-checking ones too), and imports between two different solvers."""
    found = []
    for source, targets in edges.items():
        for target, imp in targets.items():
            src, dst = layer(source), layer(target)
            if dst > src:
                found.append(
                    f"{source}:{imp.line} imports {target} ({LAYER_NAMES[src]} must not import {LAYER_NAMES[dst]})"
                )
            elif src == dst == SOLVERS and _part(source) != _part(target):
                found.append(f"{source}:{imp.line} imports {target} (solvers must not import each other)")
    return sorted(found)


def private_uses(edges: Graph) -> list[str]:
    """``robot_stack`` reaching into private parts of ``rccvrptw``."""
    found = []
    for source, targets in edges.items():
        if not source.startswith("robot_stack"):
            continue
        for target, imp in targets.items():
            if not target.startswith("rccvrptw"):
                continue
            private = [p for p in target.split(".") if p.startswith("_")] + [n for n in imp.names if n.startswith("_")]
            if private:
                found.append(f"{source}:{imp.line} uses private {', '.join(private)} of {target}")
            if target.startswith("rccvrptw.cli") and target not in PUBLIC_CLI_MODULES:
                allowed = ", ".join(sorted(PUBLIC_CLI_MODULES))
                found.append(f"{source}:{imp.line} imports {target} (command-line internals; use {allowed})")
    return sorted(found)


def runtime_edges(edges: Graph) -> dict[str, list[str]]:
    """The imports executed at run time (``TYPE_CHECKING`` blocks left out), between known modules."""
    return {a: sorted(b for b, imp in out.items() if not imp.typing_only and b in edges) for a, out in edges.items()}


def cycles(edges: Graph) -> list[list[str]]:
    """Strongly connected components of more than one module in the run-time import graph (Tarjan)."""
    succ = runtime_edges(edges)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in succ[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(succ) + 100))
    try:
        for v in sorted(succ):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return sorted(found)


def _describe_cycle(component: list[str], edges: Graph) -> str:
    members = set(component)
    succ = runtime_edges(edges)
    arrows = [f"{a}:{edges[a][b].line} -> {b}" for a in component for b in succ[a] if b in members]
    return "cycle between " + ", ".join(component) + " (" + "; ".join(arrows) + ")"


def violations() -> list[str]:
    """Every layering problem, one line each."""
    edges = graph()
    return [
        *(_describe_cycle(c, edges) for c in cycles(edges)),
        *upward_imports(edges),
        *private_uses(edges),
    ]


def test_checker_sees_imports_inside_functions(tmp_path: Path) -> None:
    """The parser finds imports at any depth, relative ones included, and ``from pkg import submodule``."""
    path = ROOT / "rccvrptw" / "bench" / "example.py"
    source = "def f():\n    from rccvrptw.cli import main\n    from . import results\n    from ..milp import x\n"
    fake = tmp_path / "example.py"
    fake.write_text(source)
    known = {"rccvrptw.cli", "rccvrptw.bench.results", "rccvrptw.milp"}
    tree_imports = {imp.target for imp in imports("rccvrptw.bench.example", fake, known)}
    assert tree_imports == {"rccvrptw.cli", "rccvrptw.bench.results", "rccvrptw.milp"}
    assert layer("rccvrptw.cli.runner") > layer("rccvrptw.bench.paper") > layer("rccvrptw.solve")
    assert layer(module_name(path)) == STUDIES


def test_checker_finds_cycles_and_upward_imports() -> None:
    """A two-module cycle, an upward import and a solver-to-solver import are each reported."""

    def edge(target: str, line: int, *names: str, typing_only: bool = False) -> tuple[str, Import]:
        return target, Import(target, line, names, typing_only)

    edges: Graph = {
        "rccvrptw.problem": dict([edge("rccvrptw.evaluate", 3), edge("rccvrptw.result", 4, typing_only=True)]),
        "rccvrptw.evaluate": dict([edge("rccvrptw.problem", 5), edge("rccvrptw.milp", 9)]),
        "rccvrptw.result": dict([edge("rccvrptw.problem", 2)]),
        "rccvrptw.milp": dict([edge("rccvrptw.hgs", 7)]),
        "rccvrptw.hgs": {},
        "robot_stack.cli": dict([edge("rccvrptw.cli.common", 4, "nonnegative_int"), edge("rccvrptw.io", 5, "_x")]),
    }
    assert cycles(edges) == [["rccvrptw.evaluate", "rccvrptw.problem"]]  # the type-only one is no cycle
    up = upward_imports(edges)
    assert any("rccvrptw.evaluate:9" in v and "data must not import solvers" in v for v in up)
    assert any("rccvrptw.milp:7" in v and "solvers must not import each other" in v for v in up)
    private = private_uses(edges)
    assert len(private) == 2 and any("command-line internals" in v for v in private)


def test_every_module_has_a_layer() -> None:
    """Every module of the packages belongs to a layer (a new top-level module must be placed)."""
    for name in modules():
        layer(name)


def test_no_import_cycles_and_no_upward_imports() -> None:
    """No cycle between modules, no import up the layer order, no private use by robot_stack."""
    found = violations()
    assert not found, "layering violations:\n" + "\n".join(found)


if __name__ == "__main__":  # pragma: no cover
    problems = violations()
    print("\n".join(problems) or "no layering violations")
    sys.exit(1 if problems else 0)
