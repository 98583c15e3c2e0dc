"""``plot_schedule``: one window bar per customer, the evaluator's starts, waiting and the ε band."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PathCollection

from rccvrptw import InputError, ProblemData, evaluate, solve
from rccvrptw.plotting import plot_schedule

PLAN = [[1, 2], [3, 4], [5]]


def _labelled(ax: Axes, label: str) -> list:
    return [c for c in ax.collections if c.get_label() == label]


def _points(ax: Axes, label: str) -> np.ndarray:
    """All (x, y) offsets of the scatter collections of one legend entry (the first carries the label)."""
    first = _labelled(ax, label)
    assert len(first) == 1, [c.get_label() for c in ax.collections]
    index = ax.collections.index(first[0])
    kind = first[0].get_paths()[0].vertices.shape
    same = [first[0]]
    for c in ax.collections[index + 1 :]:
        if isinstance(c, PathCollection) and c.get_label() == "_nolegend_" and c.get_paths()[0].vertices.shape == kind:
            same.append(c)
    return np.vstack([c.get_offsets() for c in same])


def test_one_bar_per_customer_spanning_its_window(square5: ProblemData) -> None:
    """Every visited customer has one bar from ready to due, one container per route, routes in order."""
    ax = plot_schedule(square5, PLAN)
    assert len(ax.containers) == len(PLAN)
    assert sum(len(c) for c in ax.containers) == 5
    for container, route in zip(ax.containers, PLAN):
        assert container.get_label() == f"route {PLAN.index(route)} windows"
        for bar, c in zip(container, route):
            assert bar.get_x() == pytest.approx(square5.ready[c])
            assert bar.get_width() == pytest.approx(square5.due[c] - square5.ready[c])
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels == ["1", "2", "3", "4", "5"]
    assert ax.get_xlabel() == "time" and "customer" in ax.get_ylabel()
    assert "square5" in ax.get_title() and "box(ε=1)" in ax.get_title()


def test_starts_are_the_evaluators(square5: ProblemData) -> None:
    """Promised and nominal start markers sit at the evaluator's worst-case and nominal service starts."""
    ev = evaluate(square5, PLAN)
    ax = plot_schedule(square5, PLAN)
    promised = _points(ax, "promised (worst-case) start")
    nominal = _points(ax, "nominal start")
    assert np.allclose(promised[:, 0], np.concatenate([r.service_start for r in ev.routes]))
    assert np.allclose(nominal[:, 0], np.concatenate([r.nominal_service_start for r in ev.routes]))
    assert np.array_equal(promised[:, 1], nominal[:, 1])
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend.count("promised (worst-case) start") == 1 and legend.count("nominal start") == 1


def test_epsilon_band_and_waiting(square5: ProblemData) -> None:
    """The ε band runs from the nominal to the worst-case start; waiting from arrival to the window's opening."""
    ev = evaluate(square5, PLAN)
    ax = plot_schedule(square5, PLAN)
    bands = [c for c in ax.collections if isinstance(c, LineCollection) and c.get_linewidth()[0] == 4]
    drawn = {(round(seg[0][0], 9), round(seg[1][0], 9)) for band in bands for seg in band.get_segments()}
    slips = {(round(n, 9), round(w, 9)) for r in ev.routes for n, w in zip(r.nominal_service_start, r.service_start)}
    assert drawn == {(n, w) for n, w in slips if w > n} and len(drawn) > 0
    assert _labelled(ax, "ε band (nominal to worst case)")
    # customer 2 opens at 10 but the vehicle arrives at 3 + 3 (+ε): it waits
    waiting = _labelled(ax, "waiting (worst case)")
    assert len(waiting) == 1
    (segment,) = waiting[0].get_segments()
    assert segment[0][0] == pytest.approx(ev.routes[0].arrival[1]) and segment[1][0] == pytest.approx(10.0)


def test_nominal_instance_has_no_band(square5: ProblemData) -> None:
    """Without uncertainty the promised start is the nominal one: no ε band is drawn."""
    ax = plot_schedule(square5.replace(epsilon=0.0, budget=0), PLAN)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert not any(t.startswith("ε band") for t in legend)
    assert sum(len(c) for c in ax.containers) == 5


def test_late_customers_are_marked(square5: ProblemData) -> None:
    """A promised start after the due time is crossed in red and named in the legend."""
    late = square5.replace(due=[100, 50, 50, 50, 50, 3])  # customer 5 is 7.07 (+1) away
    ax = plot_schedule(late, PLAN)
    (cross,) = _labelled(ax, "late (after due time)")
    assert len(cross.get_offsets()) == 1  # type: ignore[arg-type]


def test_result_and_many_routes(rc_207_4: ProblemData) -> None:
    """A Result's plan is drawn; with more routes than the legend names, one entry stands for the windows."""
    result = solve(rc_207_4, "enumerate")
    assert result.evaluation is not None
    ax = plot_schedule(rc_207_4, result)
    assert sum(len(c) for c in ax.containers) == rc_207_4.num_customers
    singles = [[c] for c in rc_207_4.customers] * 2  # ten routes, customers visited twice
    crowded = plot_schedule(rc_207_4.replace(vehicles=10), singles)
    assert sum(len(c) for c in crowded.containers) == 10
    legend = [t.get_text() for t in crowded.get_legend().get_texts()]
    assert "time windows (colour: route)" in legend and not any(t.startswith("route ") for t in legend)


def test_bad_plans(square5: ProblemData) -> None:
    """A plan not of the instance is an InputError, as for plot_solution."""
    with pytest.raises(InputError, match="node index 0 is not a customer"):
        plot_schedule(square5, [[0, 1]])
    with pytest.raises(InputError, match="no route to plot"):
        plot_schedule(square5, [])
