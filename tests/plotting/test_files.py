"""Figures written to files: format from the extension, atomic writes, no pyplot, no backend set at import."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from rccvrptw import InputError, ProblemData, simulate
from rccvrptw.plotting import (
    figure_format,
    save_simulation_figure,
    save_solution_figure,
    simulation_figure,
    solution_figure,
)
from tests.conftest import REPO

PLAN = [[1, 2], [3, 4], [5]]
PNG = b"\x89PNG\r\n\x1a\n"


def test_figure_format_from_the_extension() -> None:
    """The extension names the format, in any case; a missing or unknown one is an InputError listing the formats."""
    assert figure_format("plan.png") == "png"
    assert figure_format(Path("out/plan.PDF")) == "pdf"
    assert figure_format("plan.svg") == "svg"
    with pytest.raises(InputError, match=r"plan\.docx: matplotlib cannot write \.docx files; use one of .*png"):
        figure_format("plan.docx")
    with pytest.raises(InputError, match="plan: no file extension"):
        figure_format("plan")


def test_solution_figure_has_both_panels(square5: ProblemData) -> None:
    """Routes on the left, schedule on the right, on a Figure pyplot does not manage."""
    before = plt.get_fignums()
    figure = solution_figure(square5, PLAN)
    left, right = figure.axes
    assert sum(line.get_label().startswith("route ") for line in left.get_lines()) == 3
    assert sum(len(c) for c in right.containers) == 5
    assert plt.get_fignums() == before


def test_save_solution_figure_atomically(square5: ProblemData, tmp_path: Path) -> None:
    """A PNG (or SVG) is written in full, nothing else is left in the folder; a bad extension writes nothing."""
    path = save_solution_figure(square5, PLAN, tmp_path / "sub" / "plan.png")
    assert path == tmp_path / "sub" / "plan.png" and path.read_bytes().startswith(PNG)
    svg = save_solution_figure(square5, PLAN, tmp_path / "sub" / "plan.svg")
    assert b"<svg" in svg.read_bytes()[:500]
    with pytest.raises(InputError, match=r"cannot write \.txt"):
        save_solution_figure(square5, PLAN, tmp_path / "sub" / "plan.txt")
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["plan.png", "plan.svg"]


def test_save_simulation_figure(square5: ProblemData, tmp_path: Path) -> None:
    """The latency histogram and on-time bars side by side, written as PNG."""
    sim = simulate(square5, PLAN, 100)
    latency, on_time = simulation_figure(sim).axes
    assert latency.get_ylabel() == "executions" and len(on_time.patches) == 5
    assert save_simulation_figure(sim, tmp_path / "sim.png").read_bytes().startswith(PNG)


def test_importing_the_figures_sets_no_backend() -> None:
    """Importing rccvrptw.plotting and robot_stack.plotting leaves the backend the user chose."""
    code = (
        "import matplotlib; matplotlib.use('svg'); "
        "import rccvrptw.plotting, robot_stack.plotting; print(matplotlib.get_backend())"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True)
    assert out.stdout.strip() == "svg"


def test_matplotlib_is_imported_only_in_the_plotting_package() -> None:
    """No rccvrptw module outside rccvrptw/plotting imports matplotlib, and no module calls matplotlib.use."""
    package = REPO / "rccvrptw"
    for path in sorted(package.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        names += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        uses_matplotlib = any(name.split(".")[0] == "matplotlib" for name in names)
        if "plotting" not in path.relative_to(package).parts:
            assert not uses_matplotlib, path
        calls = [
            n
            for n in ast.walk(tree)
            if isinstance(n, ast.Call)
            and isinstance(n.func, ast.Attribute)
            and n.func.attr == "use"
            and isinstance(n.func.value, ast.Name)
            and n.func.value.id == "matplotlib"
        ]
        assert not calls, path
