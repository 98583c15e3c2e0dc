"""``plot_solution``: one line per route, the depot, demand-sized customers, the embedding case, bad plans."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import PathCollection

from rccvrptw import InputError, ProblemData, Solution, evaluate, solve
from rccvrptw.plotting import plot_solution, travel_time_embedding

PLAN = [[1, 2], [3, 4], [5]]


def _route_lines(ax: Axes) -> list:
    return [line for line in ax.get_lines() if line.get_label().startswith("route ")]


def _collection(ax: Axes, label: str) -> PathCollection:
    hits = [c for c in ax.collections if c.get_label().startswith(label)]
    assert len(hits) == 1, [c.get_label() for c in ax.collections]
    return hits[0]  # type: ignore[return-value]


def test_one_line_per_route_through_the_coordinates(square5: ProblemData) -> None:
    """Each route is one line from the depot through its customers' coordinates, in visiting order."""
    ax = plot_solution(square5, Solution(PLAN))
    lines = _route_lines(ax)
    assert len(lines) == len(PLAN)
    for line, route in zip(lines, PLAN):
        path = [0, *route]
        assert np.allclose(line.get_xydata(), square5.coordinates[path])  # type: ignore[index]
    ev = evaluate(square5, PLAN)
    assert lines[0].get_label() == f"route 0: 2 customers, latency {ev.routes[0].latency:.6g}"
    assert lines[2].get_label().startswith("route 2: 1 customer,")
    colours = {line.get_color() for line in lines}
    assert len(colours) == len(PLAN)
    assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"
    assert "square5" in ax.get_title() and "3 routes" in ax.get_title()
    assert "embedding" not in ax.get_title()
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "depot" in legend and sum(t.startswith("route ") for t in legend) == 3


def test_depot_and_customers_sized_by_demand(square5: ProblemData) -> None:
    """The depot is one square marker at node 0; a customer's marker grows with its demand."""
    ax = plot_solution(square5, PLAN)
    depot = _collection(ax, "depot")
    assert np.allclose(depot.get_offsets(), [square5.coordinates[0]])  # type: ignore[index]
    sizes = {}
    for collection in ax.collections:
        if collection.get_label().startswith("_"):  # the customers of one route
            for xy, size in zip(collection.get_offsets(), collection.get_sizes()):  # type: ignore[union-attr]
                node = int(np.flatnonzero(np.all(np.isclose(square5.coordinates, xy), axis=1))[0])  # type: ignore[arg-type]
                sizes[node] = float(size)
    assert sorted(sizes) == [1, 2, 3, 4, 5]
    assert sizes[4] > sizes[2] > sizes[1] == sizes[3]  # demands 3 > 2 > 1 = 1


def test_return_trip_only_when_required(square5: ProblemData) -> None:
    """With return_to_depot the route line closes at the depot; without it, it ends at the last customer."""
    open_line = _route_lines(plot_solution(square5, PLAN))[0]
    closed = _route_lines(plot_solution(square5.replace(return_to_depot=True), PLAN))[0]
    assert len(open_line.get_xydata()) == 3 and len(closed.get_xydata()) == 4
    assert np.allclose(closed.get_xydata()[-1], [0.0, 0.0])


def test_result_routes_and_unvisited(square5: ProblemData) -> None:
    """A Result is drawn by its plan; customers a partial plan leaves out are drawn hollow and counted."""
    result = solve(square5, "enumerate")
    assert result.solution is not None
    ax = plot_solution(square5, result)
    assert len(_route_lines(ax)) == result.solution.num_routes
    partial = plot_solution(square5, [[1, 2]])
    hollow = _collection(partial, "not visited (3)")
    assert len(hollow.get_offsets()) == 3  # type: ignore[arg-type]
    assert "(infeasible)" in partial.get_title()


def test_draws_on_the_given_axes(square5: ProblemData) -> None:
    """The given axes are drawn on and returned."""
    import matplotlib.pyplot as plt

    _, ax = plt.subplots()
    assert plot_solution(square5, PLAN, ax=ax) is ax
    assert len(_route_lines(ax)) == 3


def test_matrix_only_instance_is_drawn_on_a_labelled_embedding(rc_207_4: ProblemData) -> None:
    """Without coordinates the routes go through the travel-time embedding, and the axes say so."""
    assert rc_207_4.coordinates is None
    plan = [[2, 4, 3, 5], [1]]
    ax = plot_solution(rc_207_4, plan)
    assert "embedding" in ax.get_xlabel() and "embedding" in ax.get_ylabel()
    assert "travel-time embedding" in ax.get_title()
    points = travel_time_embedding(rc_207_4.travel_time)
    lines = _route_lines(ax)
    assert len(lines) == 2
    assert np.allclose(lines[0].get_xydata(), points[[0, 2, 4, 3, 5]])


def test_embedding_reproduces_euclidean_distances(square5: ProblemData) -> None:
    """Classical MDS of Euclidean travel times gives back the distances, the depot at the origin, deterministically."""
    points = travel_time_embedding(square5.travel_time)
    distances = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
    assert np.allclose(distances, square5.travel_time, atol=1e-9)
    assert np.allclose(points[0], 0.0)
    assert np.array_equal(points, travel_time_embedding(square5.travel_time.copy()))


def test_embedding_of_an_asymmetric_matrix() -> None:
    """An asymmetric matrix is symmetrised first; a one-customer instance embeds on a line."""
    d = np.array([[0.0, 2.0, 5.0], [4.0, 0.0, 3.0], [5.0, 3.0, 0.0]])
    points = travel_time_embedding(d)
    sym = travel_time_embedding((d + d.T) / 2)
    assert np.allclose(points, sym)
    line = travel_time_embedding([[0.0, 7.0], [7.0, 0.0]])
    assert np.isclose(np.linalg.norm(line[1] - line[0]), 7.0)
    with pytest.raises(InputError, match="square matrix"):
        travel_time_embedding([[0.0, 1.0]])


@pytest.mark.parametrize(
    ("plan", "message"),
    [
        ([[1, 9]], "node index 9 is not a customer of 'square5'"),
        ([[]], "no route to plot"),
        ("abc", "expected a Solution, a Result or a list of routes"),
        (42, "expected a Solution, a Result or a list of routes"),
    ],
)
def test_plans_not_of_the_instance_are_errors(square5: ProblemData, plan: object, message: str) -> None:
    """A plan naming a node the instance lacks, an empty plan or something else entirely is an InputError."""
    with pytest.raises(InputError, match=message):
        plot_solution(square5, plan)  # type: ignore[arg-type]


def test_results_without_a_plan_or_of_another_instance(square5: ProblemData, rc_207_4: ProblemData) -> None:
    """A Result with no plan, or solved on an instance of another size, is an InputError."""
    none = solve(square5.replace(capacity=3.0, vehicles=1), "enumerate")
    assert none.solution is None
    with pytest.raises(InputError, match="no plan to plot"):
        plot_solution(square5, none)
    other = solve(rc_207_4, "enumerate")
    with pytest.raises(InputError, match=r"for instance 'rc_207\.4'"):
        plot_solution(square5, other)
    with pytest.raises(InputError, match="expected a ProblemData"):
        plot_solution("square5", PLAN)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="expected a matplotlib Axes"):
        plot_solution(square5, PLAN, ax="left")  # type: ignore[arg-type]
