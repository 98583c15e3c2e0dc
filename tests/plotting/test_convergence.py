"""``plot_convergence``: costs on the axes, penalties on a twin, from records built by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rccvrptw import InputError
from rccvrptw.hgs.statistics import IterationRecord, Statistics
from rccvrptw.plotting import plot_convergence


def _record(i: int, best: float, average: float, warp: float, capacity: float) -> IterationRecord:
    return IterationRecord(
        iteration=i,
        runtime_s=0.5 * i,
        best_cost=best,
        current_cost=average + 1,
        feasible_avg_cost=average,
        infeasible_avg_cost=average + 5,
        num_feasible=3,
        num_infeasible=2,
        feasible_share=0.5,
        penalty_time_warp=warp,
        penalty_capacity=capacity,
    )


@pytest.fixture()
def stats() -> Statistics:
    """Four iterations: no feasible plan at first, then 100 → 90."""
    s = Statistics()
    for rec in (
        _record(1, math.nan, math.nan, 10.0, 20.0),
        _record(2, 100.0, 120.0, 12.0, 18.0),
        _record(3, 100.0, 110.0, 14.0, 16.0),
        _record(4, 90.0, 105.0, 15.0, 15.0),
    ):
        s.add(rec)
    return s


def test_costs_and_penalties_on_twin_axes(stats: Statistics) -> None:
    """Best and average feasible cost on the axes, the two penalties on a twin sharing the run time."""
    ax = plot_convergence(stats)
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels == ["best feasible latency", "feasible sub-population, average cost"]
    (twin,) = [other for other in ax.figure.axes if other is not ax]
    assert [line.get_label() for line in twin.get_lines()] == ["time-warp penalty", "capacity penalty"]
    assert np.allclose(twin.get_lines()[0].get_ydata(), [10, 12, 14, 15])
    best = ax.get_lines()[0]
    assert np.isnan(best.get_ydata()[0]) and best.get_ydata()[-1] == 90.0
    assert np.allclose(best.get_xdata(), [0.5, 1.0, 1.5, 2.0])
    assert ax.get_xlabel() == "run time (s)" and "cost" in ax.get_ylabel() and twin.get_ylabel() == "penalty weight"
    assert ax.get_title() == "HGS convergence: 4 iterations, best 90"
    assert len(ax.get_legend().get_texts()) == 4


def test_dataframe_and_iterations(stats: Statistics) -> None:
    """The DataFrame of to_dataframe() draws the same lines; x="iteration" uses the iteration numbers."""
    ax = plot_convergence(stats.to_dataframe(), x="iteration")
    assert ax.get_xlabel() == "iteration"
    assert np.allclose(ax.get_lines()[1].get_xdata(), [1, 2, 3, 4])
    assert np.allclose(ax.get_lines()[1].get_ydata()[1:], [120, 110, 105])


def test_without_a_feasible_plan(stats: Statistics) -> None:
    """A run that never found a feasible plan says so in the title."""
    none = Statistics(records=stats.records[:1])
    assert "no feasible plan" in plot_convergence(none).get_title()


def test_bad_statistics(stats: Statistics) -> None:
    """No records, a frame without the columns, something else, or an unknown x is an InputError."""
    with pytest.raises(InputError, match="no iterations recorded"):
        plot_convergence(Statistics())
    with pytest.raises(InputError, match="no iterations recorded"):
        plot_convergence(Statistics().to_dataframe())
    with pytest.raises(InputError, match="lacks the column"):
        plot_convergence(stats.to_dataframe().drop(columns=["penalty_capacity"]))
    with pytest.raises(InputError, match="expected the Statistics of an HGS run"):
        plot_convergence([1, 2, 3])  # type: ignore[arg-type]
    with pytest.raises(InputError, match="x: expected one of"):
        plot_convergence(stats, x="time")
