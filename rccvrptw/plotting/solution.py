"""The routes of a plan on the plane: :func:`plot_solution`."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from numpy.typing import ArrayLike, NDArray

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Evaluation
from rccvrptw.plotting._common import PlanLike, evaluation_of, new_axes, route_colours, route_name
from rccvrptw.problem import ProblemData

__all__ = ["plot_solution", "travel_time_embedding"]

# Customers are labelled with their ids up to this many customers.
_LABELLED = 40
# The legend names each route up to this many routes.
_LEGEND_ROUTES = 12


def travel_time_embedding(travel_time: ArrayLike) -> NDArray[np.float64]:
    """Points in the plane whose distances approximate the travel times (classical MDS).

    The matrix is symmetrised (``(d + dᵀ) / 2``), double-centred, and the two leading
    eigenvectors, scaled by the square roots of their eigenvalues, are the coordinates.
    Euclidean travel times are reproduced exactly (up to a rotation). The result is
    deterministic: each axis is oriented so that its largest coordinate is positive, and the
    depot (node 0) is moved to the origin.

    Parameters
    ----------
    travel_time
        An ``(n+1, n+1)`` matrix of travel times, node 0 the depot.

    Returns
    -------
    numpy.ndarray
        ``(n+1, 2)`` coordinates.
    """
    d = np.asarray(travel_time, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1] or d.shape[0] < 2 or not np.all(np.isfinite(d)):
        raise InputError(f"travel_time: expected a finite square matrix of at least 2 nodes, got shape {d.shape}")
    sym = 0.5 * (d + d.T)
    size = sym.shape[0]
    centre = np.eye(size) - 1.0 / size
    gram = -0.5 * centre @ (sym**2) @ centre
    values, vectors = np.linalg.eigh(0.5 * (gram + gram.T))
    top = np.argsort(values, kind="stable")[::-1][:2]
    points = vectors[:, top] * np.sqrt(np.maximum(values[top], 0.0))
    for k in range(points.shape[1]):
        if points[np.argmax(np.abs(points[:, k])), k] < 0:
            points[:, k] = -points[:, k]
    points = points - points[0]
    return np.ascontiguousarray(points + 0.0)  # + 0.0 turns -0.0 into 0.0


def _marker_sizes(demand: NDArray[np.float64]) -> NDArray[np.float64]:
    """Scatter sizes (points²) growing with demand, 25 to 150."""
    top = float(demand[1:].max()) if demand.size > 1 else 0.0
    if top <= 0:
        return np.full(demand.shape, 40.0)
    return 25.0 + 125.0 * demand / top


def _customers(count: int) -> str:
    return f"{count} customer" if count == 1 else f"{count} customers"


def plot_solution(data: ProblemData, solution: PlanLike, ax: Axes | None = None) -> Axes:
    """Draw the routes of a plan on the plane: depot, customers sized by demand, one colour per route.

    Positions are the instance's ``coordinates``; a matrix-only instance (no coordinates) is
    drawn on :func:`travel_time_embedding` of its nominal travel times, and the axes say so.
    Each route is one line from the depot through its customers in visiting order (back to the
    depot only when the instance has ``return_to_depot``; in the cumulative problem the return
    trip is free), with an arrow on its first leg. Customers the plan does not visit are drawn
    hollow in grey. Customers are labelled with their ids on instances of up to 40 customers.

    Parameters
    ----------
    data
        The instance.
    solution
        A :class:`~rccvrptw.Solution`, a :class:`~rccvrptw.Result` (its plan) or a list of
        routes of internal customer indices ``1..n``.
    ax
        Axes to draw on (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on: one line per route, labelled ``"route k: … customers, latency …"``
        with its worst-case latency (the legend lists them for up to 12 routes).

    Raises
    ------
    InputError
        If ``solution`` is not a plan of ``data`` (e.g. it names a node the instance does not
        have) or has no route.
    """
    ev = evaluation_of(data, solution)
    embedded = data.coordinates is None
    points = travel_time_embedding(data.travel_time) if embedded else np.asarray(data.coordinates)
    ax = new_axes(ax, (6.5, 6.0))
    sizes = _marker_sizes(data.demand)
    visited = set(ev.solution.customers())
    unvisited = [c for c in data.customers if c not in visited]
    if unvisited:
        ax.scatter(
            points[unvisited, 0],
            points[unvisited, 1],
            s=sizes[unvisited],
            facecolors="none",
            edgecolors="0.5",
            label=f"not visited ({len(unvisited)})",
            zorder=3,
        )
    for k, (route, colour) in enumerate(zip(ev.routes, route_colours(len(ev.routes)))):
        stops = list(route.customers)
        returns = data.return_to_depot or route.trip < _trips_of(ev, route.vehicle) - 1
        # a first trip from a free position (no coordinates) starts at its first customer
        free = route.trip == 0 and route.vehicle >= 0 and not data.starts[route.vehicle].at_depot
        path = ([] if free else [0]) + stops + ([0] if returns else [])
        ax.plot(
            points[path, 0],
            points[path, 1],
            color=colour,
            lw=1.6,
            ls="-" if route.trip == 0 else "--",
            label=f"{route_name(data, k, route)}: {_customers(len(stops))}, latency {route.latency:.6g}",
            zorder=2,
        )
        if not free:
            ax.annotate(
                "",
                xy=tuple(points[stops[0]]),
                xytext=tuple(points[0]),
                arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.6, "shrinkA": 6, "shrinkB": 6},
                zorder=2,
            )
        ax.scatter(
            points[stops, 0], points[stops, 1], s=sizes[stops], color=colour, edgecolors="white", lw=0.5, zorder=3
        )
    ax.scatter(points[0, 0], points[0, 1], marker="s", s=140, color="black", label="depot", zorder=4)
    if data.num_customers <= _LABELLED:
        for c in data.customers:
            ax.annotate(
                str(data.label(c)),
                tuple(points[c]),
                textcoords="offset points",
                xytext=(4, 4),
                fontsize=7,
                color="0.25",
            )
    if embedded:
        ax.set_xlabel("embedding axis 1 (classical MDS of travel times)")
        ax.set_ylabel("embedding axis 2 (classical MDS of travel times)")
    else:
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    ax.set_aspect("equal", adjustable="datalim")
    where = ", travel-time embedding" if embedded else ""
    verdict = "" if ev.feasible else " (infeasible)"
    ax.set_title(
        f"{data.name}{where}: {len(ev.routes)} routes, worst-case total latency {ev.total_latency:.6g}{verdict}"
    )
    handles, labels = ax.get_legend_handles_labels()
    if len(ev.routes) > _LEGEND_ROUTES:  # too many to name: the legend keeps depot and unvisited
        kept = [(h, lab) for h, lab in zip(handles, labels) if not lab.startswith(("route ", "vehicle "))]
        handles, labels = [h for h, _ in kept], [lab for _, lab in kept]
    ax.legend(handles, labels, fontsize="x-small", ncol=1 if len(handles) <= 8 else 2, loc="best")
    ax.grid(True, alpha=0.2)
    return ax


def _trips_of(ev: Evaluation, vehicle: int) -> int:
    """How many trips ``vehicle`` makes in the plan."""
    return sum(1 for r in ev.routes if r.vehicle == vehicle)
