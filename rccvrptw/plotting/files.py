"""Figures written to files (``rccvrptw solve|simulate --plot FILE``), without any GUI backend.

The figures are :class:`matplotlib.figure.Figure` objects made directly, not through
:mod:`matplotlib.pyplot`, so writing them needs no display and leaves pyplot's state alone;
files are written atomically (:func:`rccvrptw.io.atomic.atomic_write_bytes`).
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import pandas as pd
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.figure import Figure

from rccvrptw.errors import InputError
from rccvrptw.io.atomic import atomic_write_bytes
from rccvrptw.plotting._common import PlanLike, evaluation_of
from rccvrptw.plotting.front import plot_front
from rccvrptw.plotting.schedule import plot_schedule
from rccvrptw.plotting.simulation import plot_simulation
from rccvrptw.plotting.solution import plot_solution
from rccvrptw.problem import ProblemData
from rccvrptw.simulate import SimulationResult

__all__ = [
    "figure_format",
    "front_figure",
    "save_figure",
    "save_front_figure",
    "save_simulation_figure",
    "save_solution_figure",
    "simulation_figure",
    "solution_figure",
]


def figure_format(path: str | os.PathLike[str]) -> str:
    """The image format named by the extension of ``path`` (``"png"``, ``"pdf"``, ``"svg"`` ...).

    Raises
    ------
    InputError
        If the extension is missing or not a format matplotlib can write.
    """
    supported = FigureCanvasBase.get_supported_filetypes()
    known = ", ".join(sorted(supported))
    suffix = Path(path).suffix.lower().lstrip(".")
    if not suffix:
        raise InputError(f"{os.fspath(path)}: no file extension; name a figure file such as plan.png ({known})")
    if suffix not in supported:
        raise InputError(f"{os.fspath(path)}: matplotlib cannot write .{suffix} files; use one of {known}")
    return suffix


def save_figure(figure: Figure, path: str | os.PathLike[str], *, dpi: int = 120) -> Path:
    """Render ``figure`` in the format of ``path``'s extension and write it atomically.

    Returns the path written; raises :class:`~rccvrptw.errors.InputError` for an extension
    matplotlib cannot write (see :func:`figure_format`).
    """
    fmt = figure_format(path)
    buf = io.BytesIO()
    figure.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight")
    return atomic_write_bytes(path, buf.getvalue())


def solution_figure(data: ProblemData, solution: PlanLike) -> Figure:
    """The routes (:func:`plot_solution`) and the schedule (:func:`plot_schedule`) side by side."""
    ev = evaluation_of(data, solution)
    rows = sum(len(r.customers) for r in ev.routes) + len(ev.routes)
    figure = Figure(figsize=(15.0, min(20.0, max(6.0, 1.5 + 0.28 * rows))), layout="constrained")
    left, right = figure.subplots(1, 2, width_ratios=(1.0, 1.25))
    plot_solution(data, ev.solution, ax=left)
    plot_schedule(data, ev.solution, ax=right)
    return figure


def simulation_figure(sim: SimulationResult) -> Figure:
    """The latency histogram and the per-customer on-time rates (:func:`plot_simulation`) side by side."""
    figure = Figure(figsize=(14.0, 4.5), layout="constrained")
    left, right = figure.subplots(1, 2)
    plot_simulation(sim, ax=left, kind="latency")
    plot_simulation(sim, ax=right, kind="on_time")
    return figure


def front_figure(front: pd.DataFrame, objectives: tuple[str, str]) -> Figure:
    """A Pareto front (:func:`plot_front`) on its own figure."""
    figure = Figure(figsize=(6.5, 4.8), layout="constrained")
    plot_front(front, ax=figure.subplots(), objectives=objectives)
    return figure


def save_front_figure(front: pd.DataFrame, objectives: tuple[str, str], path: str | os.PathLike[str]) -> Path:
    """Write :func:`front_figure` to ``path`` (format from the extension), atomically."""
    figure_format(path)
    return save_figure(front_figure(front, objectives), path)


def save_solution_figure(data: ProblemData, solution: PlanLike, path: str | os.PathLike[str]) -> Path:
    """Write :func:`solution_figure` to ``path`` (format from the extension), atomically."""
    figure_format(path)
    return save_figure(solution_figure(data, solution), path)


def save_simulation_figure(sim: SimulationResult, path: str | os.PathLike[str]) -> Path:
    """Write :func:`simulation_figure` to ``path`` (format from the extension), atomically."""
    figure_format(path)
    return save_figure(simulation_figure(sim), path)
