"""Figures of plans, searches, simulations and studies; matplotlib is imported only here.

Every ``plot_*`` function draws on the :class:`~matplotlib.axes.Axes` it is given, or on a new
pyplot figure (shown inline in a notebook), and returns the axes. No module sets a
matplotlib backend; the files written by the command line are made with
:class:`matplotlib.figure.Figure` directly, so they need no display.

* :func:`plot_solution`: the routes on the plane (or on an embedding of the travel times);
* :func:`plot_schedule`: time windows, promised and nominal starts, waiting and the ε band;
* :func:`plot_convergence`: a hybrid genetic search's costs and penalties over time;
* :func:`plot_simulation`: realised latency and on-time rates of a Monte Carlo simulation;
* :func:`plot_front`: a Pareto front of two objectives;
* the scalability study's (:mod:`rccvrptw.plotting.bench`) and the robustness study's
  (:mod:`rccvrptw.plotting.robustness`) figures.
"""

from rccvrptw.plotting.bench import (
    plot_objective_vs_vehicles,
    plot_runtime_vs_customers,
    plot_runtime_vs_vehicles,
    save_bench_figures,
)
from rccvrptw.plotting.convergence import plot_convergence
from rccvrptw.plotting.files import (
    figure_format,
    front_figure,
    save_figure,
    save_front_figure,
    save_simulation_figure,
    save_solution_figure,
    simulation_figure,
    solution_figure,
)
from rccvrptw.plotting.front import plot_front
from rccvrptw.plotting.robustness import plot_price_of_robustness, save_robustness_figure
from rccvrptw.plotting.schedule import plot_schedule
from rccvrptw.plotting.simulation import SIMULATION_KINDS, plot_simulation
from rccvrptw.plotting.solution import plot_solution, travel_time_embedding

__all__ = [
    "SIMULATION_KINDS",
    "figure_format",
    "front_figure",
    "plot_convergence",
    "plot_front",
    "plot_objective_vs_vehicles",
    "plot_price_of_robustness",
    "plot_runtime_vs_customers",
    "plot_runtime_vs_vehicles",
    "plot_schedule",
    "plot_simulation",
    "plot_solution",
    "save_bench_figures",
    "save_figure",
    "save_front_figure",
    "save_robustness_figure",
    "save_simulation_figure",
    "save_solution_figure",
    "simulation_figure",
    "solution_figure",
    "travel_time_embedding",
]
