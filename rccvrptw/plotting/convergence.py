"""The progress of a hybrid genetic search: :func:`plot_convergence`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes

from rccvrptw.errors import InputError
from rccvrptw.plotting._common import new_axes

if TYPE_CHECKING:
    from rccvrptw.hgs.statistics import Statistics

__all__ = ["plot_convergence"]

_COSTS = {"best_cost": "best feasible latency", "feasible_avg_cost": "feasible sub-population, average cost"}
_PENALTIES = {"penalty_time_warp": "time-warp penalty", "penalty_capacity": "capacity penalty"}
_X = {"runtime_s": "run time (s)", "iteration": "iteration"}


def _frame(statistics: Statistics | pd.DataFrame | Any) -> pd.DataFrame:
    if isinstance(statistics, pd.DataFrame):
        frame = statistics
    else:
        from rccvrptw.hgs.statistics import Statistics

        if not isinstance(statistics, Statistics):
            raise InputError(
                "statistics: expected the Statistics of an HGS run (Result.statistics) or its DataFrame, "
                f"got {type(statistics).__name__}"
            )
        frame = statistics.to_dataframe()
    if frame.empty:
        raise InputError("statistics: no iterations recorded, nothing to plot (did the search run?)")
    missing = [c for c in (*_X, *_COSTS, *_PENALTIES) if c not in frame.columns]
    if missing:
        raise InputError(f"statistics: the DataFrame lacks the column(s) {missing} of Statistics.to_dataframe()")
    return frame


def plot_convergence(statistics: Statistics | pd.DataFrame, ax: Axes | None = None, *, x: str = "runtime_s") -> Axes:
    """Draw the best and the average feasible cost of an HGS run, and its penalties, over time.

    The best feasible latency is drawn as a step line (it only improves), the feasible
    sub-population's average penalised cost as a thin line; the penalty weights of time warp
    and of capacity excess go on a second y axis (``ax.twinx()``, log scale), dashed.
    Iterations before the first feasible plan have no best cost and leave a gap.

    Parameters
    ----------
    statistics
        The :class:`~rccvrptw.hgs.Statistics` of a run (``Result.statistics`` of
        ``solve(..., method="hgs")``) or its :meth:`~rccvrptw.hgs.Statistics.to_dataframe`.
    ax
        Axes to draw on (default: a new figure).
    x
        ``"runtime_s"`` (default) or ``"iteration"``.

    Returns
    -------
    matplotlib.axes.Axes
        The axes of the costs (the penalties' twin shares its x axis).

    Raises
    ------
    InputError
        If no iteration was recorded, or ``statistics`` is not a run's statistics.
    """
    if x not in _X:
        raise InputError(f"x: expected one of {sorted(_X)}, got {x!r}")
    frame = _frame(statistics)
    xs = frame[x].to_numpy(dtype=np.float64)
    ax = new_axes(ax, (7.0, 4.0))
    best = frame["best_cost"].to_numpy(dtype=np.float64)
    average = frame["feasible_avg_cost"].to_numpy(dtype=np.float64)
    ax.step(
        xs, np.where(np.isfinite(best), best, np.nan), where="post", color="tab:blue", lw=1.8, label=_COSTS["best_cost"]
    )
    ax.plot(
        xs,
        np.where(np.isfinite(average), average, np.nan),
        color="tab:green",
        lw=0.8,
        alpha=0.8,
        label=_COSTS["feasible_avg_cost"],
    )
    ax.set_xlabel(_X[x])
    ax.set_ylabel("cost (total latency)")
    twin = ax.twinx()
    for (column, label), colour in zip(_PENALTIES.items(), ("tab:red", "tab:purple")):
        values = frame[column].to_numpy(dtype=np.float64)
        twin.plot(xs, np.where(values > 0, values, np.nan), color=colour, lw=1.0, linestyle="--", label=label)
    if np.any(frame[list(_PENALTIES)].to_numpy(dtype=np.float64) > 0):
        twin.set_yscale("log")
    twin.set_ylabel("penalty weight")
    lines, labels = ax.get_legend_handles_labels()
    more, more_labels = twin.get_legend_handles_labels()
    ax.legend(lines + more, labels + more_labels, fontsize="x-small", loc="upper right")
    final = best[np.isfinite(best)]
    tail = f", best {final[-1]:.6g}" if final.size else ", no feasible plan"
    ax.set_title(f"HGS convergence: {len(frame)} iterations{tail}")
    ax.grid(True, alpha=0.3)
    return ax
