"""A Pareto front of two objectives: :func:`plot_front`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes

from rccvrptw.errors import InputError
from rccvrptw.plotting._common import new_axes

__all__ = ["plot_front"]


def _table(front: pd.DataFrame | Sequence[Mapping[str, Any]] | Any) -> pd.DataFrame:
    if isinstance(front, pd.DataFrame):
        table = front
    elif (
        isinstance(front, Sequence)
        and not isinstance(front, str | bytes)
        and all(isinstance(row, Mapping) for row in front)
    ):
        table = pd.DataFrame(list(front))
    else:
        raise InputError(
            f"front: expected a DataFrame or a list of dicts, one column per objective, got {type(front).__name__}"
        )
    if table.empty:
        raise InputError("front: no points to plot")
    return table


def _is_number_column(table: pd.DataFrame, name: str) -> bool:
    return pd.api.types.is_numeric_dtype(table[name]) and not pd.api.types.is_bool_dtype(table[name])


def _objectives(table: pd.DataFrame, objectives: tuple[str, str] | None) -> tuple[str, str]:
    if objectives is None:
        numeric = [str(c) for c in table.columns if c != "proven" and _is_number_column(table, c)]
        if len(numeric) < 2:
            raise InputError(
                f"front: need two numeric objective columns, found {numeric} among {list(map(str, table.columns))}"
            )
        return numeric[0], numeric[1]
    if isinstance(objectives, str) or len(objectives) != 2:
        raise InputError(f"objectives: expected two column names (x, y), got {objectives!r}")
    for name in objectives:
        if name not in table.columns:
            raise InputError(f"objectives: no column {name!r} in the front (columns: {list(map(str, table.columns))})")
        if not _is_number_column(table, name):
            raise InputError(f"objectives: column {name!r} is not numeric ({table[name].dtype})")
    return objectives[0], objectives[1]


def _proven(table: pd.DataFrame) -> np.ndarray | None:
    if "proven" not in table.columns:
        return None
    column = table["proven"]
    if not (pd.api.types.is_bool_dtype(column) or all(isinstance(v, bool | np.bool_) for v in column)):
        raise InputError(f"front: column 'proven' must hold True/False, got values like {column.iloc[0]!r}")
    return column.to_numpy(dtype=bool)


def plot_front(
    front: pd.DataFrame | Sequence[Mapping[str, Any]],
    ax: Axes | None = None,
    *,
    objectives: tuple[str, str] | None = None,
) -> Axes:
    """Draw a Pareto front of two objectives, both minimised, as points joined by a staircase.

    The contract for a front: a :class:`pandas.DataFrame` (or a list of dicts, one per point)
    with one numeric column per objective and one row per non-dominated plan. Other columns
    are allowed and ignored, except ``proven``: when present it must be boolean, ``True``
    for a point proven Pareto-optimal and ``False`` for one only found by a heuristic or
    a time-limited solve; unproven points are drawn hollow. Points are sorted by the x
    objective and joined by a step line (``where="post"``), the boundary of the region the
    front dominates.

    Parameters
    ----------
    front
        The points, as above.
    ax
        Axes to draw on (default: a new figure).
    objectives
        ``(x, y)``: the names of the two columns to draw. Default: the first two numeric
        (non-boolean) columns.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on, the columns' names as axis labels.

    Raises
    ------
    InputError
        If the front is empty or not a table, names a missing or non-numeric column, holds
        a missing objective value, or has a ``proven`` column that is not boolean.
    """
    table = _table(front)
    x_name, y_name = _objectives(table, objectives)
    xs = table[x_name].to_numpy(dtype=np.float64)
    ys = table[y_name].to_numpy(dtype=np.float64)
    bad = ~(np.isfinite(xs) & np.isfinite(ys))
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InputError(f"front: point {row} has no finite value of {x_name!r} and {y_name!r}")
    proven = _proven(table)
    order = np.argsort(xs, kind="stable")
    xs, ys = xs[order], ys[order]
    ax = new_axes(ax, (6.0, 4.5))
    ax.step(xs, ys, where="post", color="tab:blue", lw=1.2, alpha=0.8, label="front")
    if proven is None:
        ax.scatter(xs, ys, color="tab:blue", zorder=3, label="points")
    else:
        proven = proven[order]
        if proven.any():
            ax.scatter(xs[proven], ys[proven], color="tab:blue", zorder=3, label="proven Pareto-optimal")
        if not proven.all():
            ax.scatter(
                xs[~proven],
                ys[~proven],
                facecolors="white",
                edgecolors="tab:blue",
                zorder=3,
                label="not proven",
            )
    ax.set_xlabel(x_name)
    ax.set_ylabel(y_name)
    ax.set_title(f"Pareto front: {len(xs)} points")
    ax.legend(fontsize="x-small")
    ax.grid(True, alpha=0.3)
    return ax
