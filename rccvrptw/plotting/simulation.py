"""What happened to a plan over sampled executions: :func:`plot_simulation`."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes

from rccvrptw.errors import InputError
from rccvrptw.plotting._common import new_axes, route_colours
from rccvrptw.simulate import SimulationResult

__all__ = ["SIMULATION_KINDS", "plot_simulation"]

#: The panels :func:`plot_simulation` draws.
SIMULATION_KINDS: tuple[str, ...] = ("latency", "on_time")

_MAX_BINS = 60


def plot_simulation(sim: SimulationResult, ax: Axes | None = None, *, kind: str = "latency") -> Axes:
    """Draw one panel of a Monte Carlo simulation (:func:`rccvrptw.simulate`).

    * ``kind="latency"``: a histogram of the realised total latency over the executions
      (``sim.per_sample["total_latency"]``), with the promised (worst-case) and the nominal
      total latency of the plan, and the realised mean, as vertical lines. A plan simulated
      inside its own uncertainty set never exceeds its promise.
    * ``kind="on_time"``: one bar per visited customer (in route order, coloured by route) of
      its on-time rate, the share of executions in which service started by the due time
      (``sim.customers["on_time_rate"]``).

    Parameters
    ----------
    sim
        The result of :func:`rccvrptw.simulate`.
    ax
        Axes to draw on (default: a new figure).
    kind
        ``"latency"`` (default) or ``"on_time"``.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Raises
    ------
    InputError
        If ``kind`` is unknown or ``sim`` is not a :class:`~rccvrptw.SimulationResult`.
    """
    if kind not in SIMULATION_KINDS:
        raise InputError(f"kind: expected one of {list(SIMULATION_KINDS)}, got {kind!r}")
    if not isinstance(sim, SimulationResult):
        raise InputError(f"sim: expected a SimulationResult (rccvrptw.simulate), got {type(sim).__name__}")
    if kind == "latency":
        return _latency(sim, new_axes(ax, (7.0, 4.0)))
    return _on_time(sim, new_axes(ax, (max(6.0, min(18.0, 0.22 * len(sim.customers) + 2)), 4.0)))


def _latency(sim: SimulationResult, ax: Axes) -> Axes:
    s: dict[str, Any] = sim.summary
    values = sim.per_sample["total_latency"].to_numpy(dtype=np.float64)
    edges = np.histogram_bin_edges(values, bins="auto")
    bins: int | list[float] = edges.tolist() if len(edges) <= _MAX_BINS + 1 else _MAX_BINS
    ax.hist(values, bins=bins, color="tab:blue", alpha=0.6, label=f"realised ({sim.samples} executions)")
    ax.axvline(float(s["worst_case_latency"]), color="tab:red", lw=1.6, label="promised (worst case)")
    ax.axvline(float(s["nominal_latency"]), color="black", lw=1.2, linestyle="--", label="nominal")
    ax.axvline(float(s["mean_latency"]), color="tab:blue", lw=1.2, linestyle=":", label="realised mean")
    ax.set_xlabel("total latency (sum of service starts)")
    ax.set_ylabel("executions")
    ax.set_title(f"Realised total latency, {sim.samples} executions ({sim.distribution})")
    ax.legend(fontsize="x-small")
    ax.grid(True, alpha=0.3)
    return ax


def _on_time(sim: SimulationResult, ax: Axes) -> Axes:
    table = sim.customers
    routes = table["route"].to_numpy(dtype=np.int64)
    colours = route_colours(int(routes.max()) + 1 if len(routes) else 0)
    x = np.arange(len(table))
    ax.bar(x, table["on_time_rate"].to_numpy(dtype=np.float64), color=[colours[r] for r in routes], width=0.8)
    ax.set_xticks(x, [str(c) for c in table["customer"]], rotation=90, fontsize="small" if len(x) <= 40 else "x-small")
    ax.set_ylim(0.0, 1.05)
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel("customer (by route, in visiting order)")
    ax.set_ylabel("on-time rate")
    ax.set_title(f"On-time rate per customer (all visits: {sim.on_time_rate:.2%})")
    ax.grid(True, axis="y", alpha=0.3)
    return ax
