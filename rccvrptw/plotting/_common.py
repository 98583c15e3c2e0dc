"""Helpers shared by the figures: new axes, route colours, the plan of a figure."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Evaluation, RouteSchedule, Solution, evaluate
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result

if TYPE_CHECKING:
    from matplotlib.typing import ColorType

__all__ = ["PlanLike", "evaluation_of", "new_axes", "route_colours", "route_name"]

#: What the plan figures accept: a :class:`~rccvrptw.Solution`, a :class:`~rccvrptw.Result`
#: or routes of internal customer indices ``1..n``.
PlanLike = Solution | Result | Iterable[Iterable[int]]


def new_axes(ax: Axes | None, size: tuple[float, float]) -> Axes:
    """``ax`` itself, or the axes of a new pyplot figure (shown inline in a notebook)."""
    if ax is not None:
        if not isinstance(ax, Axes):
            raise InputError(f"ax: expected a matplotlib Axes, got {type(ax).__name__}")
        return ax
    import matplotlib.pyplot as plt

    _, new = plt.subplots(figsize=size)
    return new


def route_colours(count: int) -> list[ColorType]:
    """One colour per route, the same in every figure of a plan."""
    cmap = matplotlib.colormaps["tab10" if count <= 10 else "tab20"]
    return [cmap(k % cmap.N) for k in range(count)]


def route_name(data: ProblemData, k: int, route: RouteSchedule) -> str:
    """``"route k"``, or ``"vehicle v, trip t"`` when vehicles make several trips or start mid-shift."""
    if data.is_single_wave or route.vehicle < 0:
        return f"route {k}"
    return f"vehicle {route.vehicle}, trip {route.trip}"


def evaluation_of(data: ProblemData, solution: PlanLike | Any) -> Evaluation:
    """The evaluator's report of ``solution`` on ``data``; a clear error when it is not a plan of ``data``.

    A :class:`~rccvrptw.Result` must come from an instance with the same name, nodes and
    nominal travel times as ``data`` (its uncertainty set, windows or fleet may differ, e.g.
    to draw a nominal plan's schedule under a box).
    """
    if not isinstance(data, ProblemData):
        raise InputError(f"data: expected a ProblemData instance, got {type(data).__name__}")
    if isinstance(solution, Result):
        if solution.solution is None:
            raise InputError(f"result: no plan to plot (status {solution.status!r}{_said(solution.message)})")
        other = solution.data
        if other is not data and not _same_network(other, data):
            raise InputError(
                f"result: the plan is for instance {other.name!r} ({other.num_customers} customers), "
                f"not for {data.name!r} ({data.num_customers} customers)"
            )
        solution = solution.solution
    if not isinstance(solution, Solution):
        try:
            solution = Solution(solution)
        except (TypeError, ValueError) as exc:
            raise InputError(
                "solution: expected a Solution, a Result or a list of routes of customer indices 1..n, "
                f"got {type(solution).__name__} ({exc})"
            ) from exc
    if not solution.routes:
        raise InputError("solution: the plan has no route to plot")
    return evaluate(data, solution)


def _same_network(a: ProblemData, b: ProblemData) -> bool:
    """Same name, nodes and nominal travel times (the uncertainty set, windows and fleet may differ)."""
    return (
        a.name == b.name
        and np.array_equal(a.node_ids, b.node_ids)
        and a.travel_time.shape == b.travel_time.shape
        and np.array_equal(a.travel_time, b.travel_time)
    )


def _said(message: str) -> str:
    return f": {message}" if message else ""
