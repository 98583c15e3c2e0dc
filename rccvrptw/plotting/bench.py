"""Figures of the scalability study (``rccvrptw bench paper|rc2 --plot``).

The seed paper's figure: runtime and objective against the number of vehicles, and runtime
against the number of customers; one line (median, with the max as a band) per formulation
and ε.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from rccvrptw.plotting._common import new_axes
from rccvrptw.plotting.files import save_figure

__all__ = ["plot_objective_vs_vehicles", "plot_runtime_vs_customers", "plot_runtime_vs_vehicles", "save_bench_figures"]


def _num(value: Any) -> float | None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _series(rows: Sequence[dict[str, Any]], x: str, y: str) -> dict[str, tuple[list[float], list[float], list[float]]]:
    """Per (formulation, ε): sorted x values, median y and max y."""
    groups: dict[str, dict[float, list[float]]] = {}
    for r in rows:
        xv, yv = _num(r.get(x)), _num(r.get(y))
        if xv is None or yv is None:
            continue
        label = f"{r['formulation']}, ε={float(r['epsilon']):g}"
        groups.setdefault(label, {}).setdefault(xv, []).append(yv)
    out = {}
    for label, by_x in sorted(groups.items()):
        xs = sorted(by_x)
        out[label] = (xs, [statistics.median(by_x[v]) for v in xs], [max(by_x[v]) for v in xs])
    return out


def _plot(rows: Sequence[dict[str, Any]], x: str, y: str, ax: Axes | None, xlabel: str, ylabel: str) -> Axes:
    ax = new_axes(ax, (6.0, 4.0))
    for label, (xs, med, top) in _series(rows, x, y).items():
        (line,) = ax.plot(xs, med, marker="o", label=f"{label} (median)")
        ax.plot(xs, top, linestyle="--", color=line.get_color(), alpha=0.6)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")
    return ax


def plot_runtime_vs_vehicles(rows: Sequence[dict[str, Any]], ax: Axes | None = None) -> Axes:
    """Solve time (median solid, max dashed, log scale) against the number of vehicles."""
    ax = _plot(rows, "vehicles", "runtime_s", ax, "vehicles K", "runtime (s)")
    ax.set_yscale("log")
    return ax


def plot_objective_vs_vehicles(rows: Sequence[dict[str, Any]], ax: Axes | None = None) -> Axes:
    """Worst-case total latency (median solid, max dashed) against the number of vehicles."""
    return _plot(rows, "vehicles", "objective", ax, "vehicles K", "total latency")


def plot_runtime_vs_customers(rows: Sequence[dict[str, Any]], ax: Axes | None = None) -> Axes:
    """Solve time (median solid, max dashed, log scale) against the number of customers."""
    ax = _plot(rows, "n", "runtime_s", ax, "customers n", "runtime (s)")
    ax.set_yscale("log")
    return ax


def save_bench_figures(rows: Sequence[dict[str, Any]], directory: str | Path, *, prefix: str = "bench") -> list[Path]:
    """Write the three figures as PNG files into ``directory`` (atomically); returns their paths."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fn in (
        ("runtime_vs_vehicles", plot_runtime_vs_vehicles),
        ("objective_vs_vehicles", plot_objective_vs_vehicles),
        ("runtime_vs_customers", plot_runtime_vs_customers),
    ):
        figure = Figure(figsize=(6, 4), layout="constrained")
        ax = figure.subplots()
        fn(rows, ax=ax)
        ax.set_title(f"{prefix}: {name.replace('_', ' ')}")
        paths.append(save_figure(figure, out / f"{prefix}_{name}.png"))
    return paths
