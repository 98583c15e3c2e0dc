"""The example notebooks are stored without outputs: the docs build executes them.

A notebook saved after running it carries outputs and execution counts (large diffs, stale
results that nothing checks); clear them before committing (e.g. ``jupyter nbconvert
--clear-output --inplace examples/*.ipynb``).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))
EXPECTED = {"quickstart", "paper_study", "robustness", "field_trial"}


def test_the_documented_notebooks_exist() -> None:
    assert {p.stem for p in NOTEBOOKS} >= EXPECTED


def _problems(notebook: dict) -> list[str]:
    problems = []
    if notebook.get("nbformat") != 4:
        problems.append(f"nbformat {notebook.get('nbformat')!r}, expected 4")
    for index, cell in enumerate(notebook.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        if cell.get("outputs"):
            problems.append(f"cell {index}: has outputs")
        if cell.get("execution_count") is not None:
            problems.append(f"cell {index}: execution count {cell['execution_count']}")
    if not any(cell.get("cell_type") == "code" for cell in notebook.get("cells", [])):
        problems.append("no code cell")
    return problems


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path: Path) -> None:
    problems = _problems(json.loads(path.read_text(encoding="utf-8")))
    assert not problems, f"{path.name}: " + "; ".join(problems)


def test_the_check_sees_outputs() -> None:
    executed = {
        "nbformat": 4,
        "cells": [{"cell_type": "code", "execution_count": 3, "outputs": [{"output_type": "stream", "text": "1"}]}],
    }
    assert _problems(executed) == ["cell 0: has outputs", "cell 0: execution count 3"]
