"""A plan's time windows and service starts per route: :func:`plot_schedule`."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from rccvrptw.plotting._common import PlanLike, evaluation_of, new_axes, route_colours, route_name
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import TOLERANCE

__all__ = ["plot_schedule"]

# The legend names each route's windows up to this many routes.
_LEGEND_ROUTES = 8


def plot_schedule(data: ProblemData, solution: PlanLike, ax: Axes | None = None) -> Axes:
    """Draw a time-window Gantt chart of a plan: one row per customer, grouped by route.

    Every time comes from :func:`rccvrptw.evaluate` (:class:`~rccvrptw.RouteSchedule`), the
    library's one evaluator. Each row shows

    * the customer's time window ``[ready, due]`` as a bar in its route's colour (the same
      colours as :func:`plot_solution`);
    * the promised service start (the worst case under the instance's uncertainty set, whose
      sum is the objective) as a black diamond, and the nominal start as a hollow circle;
    * the ε band between them, the time a start can slip when travel times deviate;
    * worst-case waiting, from the arrival to the opening of the window, as a dotted line;
    * a red cross where the promised start is after the due time (an infeasible plan).

    Routes run top to bottom, customers in visiting order. The x axis spans the whole
    windows; call ``ax.set_xlim`` to zoom on the service starts when windows are wide.

    Parameters
    ----------
    data
        The instance, with its uncertainty set.
    solution
        A :class:`~rccvrptw.Solution`, a :class:`~rccvrptw.Result` (its plan) or a list of
        routes of internal customer indices ``1..n``.
    ax
        Axes to draw on (default: a new figure, its height growing with the number of
        customers).

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on: one bar (in ``ax.containers``, one container per route) per
        visited customer.

    Raises
    ------
    InputError
        If ``solution`` is not a plan of ``data`` or has no route.
    """
    ev = evaluation_of(data, solution)
    visited = sum(len(r.customers) for r in ev.routes)
    ax = new_axes(ax, (8.0, min(20.0, max(3.5, 1.5 + 0.28 * (visited + len(ev.routes))))))
    ticks: list[float] = []
    tick_labels: list[str] = []
    shown: set[str] = set()

    def once(label: str) -> str:
        """The label the first time, so the legend names each kind of mark once."""
        if label in shown:
            return "_nolegend_"
        shown.add(label)
        return label

    row = 0
    for k, (route, colour) in enumerate(zip(ev.routes, route_colours(len(ev.routes)))):
        stops = list(route.customers)
        y = np.arange(row, row + len(stops), dtype=np.float64)
        row += len(stops) + 1  # a blank row between routes
        ready, due = data.ready[stops], data.due[stops]
        window = (
            f"{route_name(data, k, route)} windows"
            if len(ev.routes) <= _LEGEND_ROUTES
            else once("time windows (colour: route)")
        )
        ax.barh(y, due - ready, left=ready, height=0.6, color=colour, alpha=0.35, label=window)
        waits = route.waiting > TOLERANCE
        if waits.any():
            ax.hlines(
                y[waits],
                route.arrival[waits],
                route.service_start[waits],
                colors="0.35",
                linestyles="dotted",
                lw=1.2,
                label=once("waiting (worst case)"),
            )
        slips = route.service_start - route.nominal_service_start > TOLERANCE
        if slips.any():
            ax.hlines(
                y[slips],
                route.nominal_service_start[slips],
                route.service_start[slips],
                colors="tab:orange",
                lw=4,
                alpha=0.7,
                label=once("ε band (nominal to worst case)"),
            )
        ax.scatter(
            route.nominal_service_start,
            y,
            marker="o",
            s=28,
            facecolors="white",
            edgecolors="black",
            zorder=3,
            label=once("nominal start"),
        )
        ax.scatter(
            route.service_start,
            y,
            marker="D",
            s=22,
            color="black",
            zorder=4,
            label=once("promised (worst-case) start"),
        )
        late = route.violation > TOLERANCE
        if late.any():
            ax.scatter(
                route.service_start[late],
                y[late],
                marker="x",
                s=60,
                color="tab:red",
                zorder=5,
                label=once("late (after due time)"),
            )
        ticks.extend(y.tolist())
        tick_labels.extend(str(data.label(c)) for c in stops)
    ax.set_yticks(ticks, tick_labels, fontsize="small" if visited <= 40 else "x-small")
    ax.set_ylim(row - 0.5, -1.0)  # route 0 on top
    ax.set_xlabel("time")
    ax.set_ylabel("customer (by route, in visiting order)")
    ax.set_title(
        f"{data.name}: time windows and service starts, {data.uncertainty.describe()}, "
        f"worst-case total latency {ev.total_latency:.6g}"
    )
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize="x-small", loc="best")
    return ax
