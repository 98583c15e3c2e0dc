"""``plot_front``: points, the staircase in order of x, hollow unproven points, and the column contract."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes

from rccvrptw import InputError
from rccvrptw.plotting import plot_front

FRONT = pd.DataFrame(
    {
        "label": ["c", "a", "b"],
        "latency": [300.0, 100.0, 200.0],
        "robustness": [1.0, 9.0, 4.0],
        "proven": [True, True, False],
    }
)


def _scatter(ax: Axes, label: str) -> np.ndarray:
    (hit,) = [c for c in ax.collections if c.get_label() == label]
    return np.asarray(hit.get_offsets())


def test_staircase_in_order_of_x() -> None:
    """The first two numeric columns are drawn, joined by a post-step line sorted by x."""
    ax = plot_front(FRONT)
    (step,) = ax.get_lines()
    assert step.get_drawstyle() == "steps-post"
    assert np.allclose(step.get_xdata(), [100, 200, 300]) and np.allclose(step.get_ydata(), [9, 4, 1])
    assert ax.get_xlabel() == "latency" and ax.get_ylabel() == "robustness"
    assert ax.get_title() == "Pareto front: 3 points"


def test_unproven_points_are_hollow() -> None:
    """Proven points are filled, unproven ones hollow, each in the legend."""
    ax = plot_front(FRONT)
    assert np.allclose(_scatter(ax, "proven Pareto-optimal"), [[100, 9], [300, 1]])
    assert np.allclose(_scatter(ax, "not proven"), [[200, 4]])
    (hollow,) = [c for c in ax.collections if c.get_label() == "not proven"]
    assert np.allclose(hollow.get_facecolors()[0], [1, 1, 1, 1])
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "not proven" in legend and "proven Pareto-optimal" in legend


def test_list_of_dicts_and_named_objectives() -> None:
    """A list of dicts is a front too; objectives=(x, y) picks and orders the columns."""
    rows = [{"a": 1, "b": 5.0, "c": 2.0}, {"a": 2, "b": 3.0, "c": 1.0}]
    ax = plot_front(rows, objectives=("c", "b"))
    assert ax.get_xlabel() == "c" and ax.get_ylabel() == "b"
    assert np.allclose(ax.get_lines()[0].get_xdata(), [1, 2])
    assert np.allclose(_scatter(ax, "points"), [[1, 3], [2, 5]])


@pytest.mark.parametrize(
    ("front", "objectives", "message"),
    [
        (pd.DataFrame(), None, "no points"),
        ([], None, "no points"),
        ("latency", None, "expected a DataFrame or a list of dicts"),
        (FRONT[["label", "latency", "proven"]], None, "need two numeric objective columns"),
        (FRONT, ("latency", "cost"), "no column 'cost'"),
        (FRONT, ("latency", "label"), "column 'label' is not numeric"),
        (FRONT, ("latency",), "expected two column names"),
        (FRONT.assign(proven=["yes", "no", "yes"]), None, "column 'proven' must hold True/False"),
        (FRONT.assign(robustness=[1.0, np.nan, 2.0]), None, "point 1 has no finite value"),
    ],
)
def test_bad_fronts(front: object, objectives: tuple[str, ...] | None, message: str) -> None:
    """Fronts that break the contract are InputErrors naming the problem."""
    with pytest.raises(InputError, match=message):
        plot_front(front, objectives=objectives)  # type: ignore[arg-type]
