"""``plot_simulation``: the latency histogram with promised and nominal lines, on-time bars per customer."""

from __future__ import annotations

import numpy as np
import pytest

from rccvrptw import InputError, Nominal, ProblemData, evaluate, simulate, solve
from rccvrptw.plotting import SIMULATION_KINDS, plot_simulation
from rccvrptw.simulate import SimulationResult

PLAN = [[1, 2], [3, 4], [5]]


@pytest.fixture(scope="module")
def sim(square5: ProblemData) -> SimulationResult:
    """A plan due exactly at its nominal starts, executed in a box ε = 1: customers are late about half the time."""
    nominal = evaluate(square5.replace(uncertainty=Nominal()), PLAN).nominal_service_start
    tight = square5.replace(due=[100.0, *nominal[1:]])
    return simulate(tight, PLAN, 500, seed=1)


def test_latency_histogram(sim: SimulationResult) -> None:
    """A histogram of every execution's total latency, with promised, nominal and mean as vertical lines."""
    ax = plot_simulation(sim)
    assert sum(p.get_height() for p in ax.patches) == 500
    lines = {line.get_label(): line.get_xdata()[0] for line in ax.get_lines()}
    assert lines["promised (worst case)"] == pytest.approx(sim.summary["worst_case_latency"])
    assert lines["nominal"] == pytest.approx(sim.summary["nominal_latency"])
    assert lines["realised mean"] == pytest.approx(sim.mean_latency)
    assert "total latency" in ax.get_xlabel() and ax.get_ylabel() == "executions"
    assert "500 executions" in ax.get_title()


def test_on_time_bars(sim: SimulationResult) -> None:
    """One bar per visited customer at its on-time rate, ticks naming the customers in route order."""
    ax = plot_simulation(sim, kind="on_time")
    bars = ax.patches
    assert len(bars) == len(sim.customers) == 5
    assert np.allclose([b.get_height() for b in bars], sim.customers["on_time_rate"])
    assert [t.get_text() for t in ax.get_xticklabels()] == [str(c) for c in sim.customers["customer"]]
    assert ax.get_ylabel() == "on-time rate" and "On-time rate" in ax.get_title()
    rates = sim.customers.set_index("customer")["on_time_rate"]
    assert rates[2] == 1.0 and 0.2 < rates[4] < 0.8  # customer 2 waits for its window; 4 is late about half the time


def test_given_axes_and_constant_latency(rc_207_4: ProblemData) -> None:
    """A nominal simulation (every execution alike) still draws, on the axes given."""
    import matplotlib.pyplot as plt

    plan = solve(rc_207_4, "enumerate").solution
    assert plan is not None
    flat = simulate(rc_207_4, plan, 50)
    _, ax = plt.subplots()
    assert plot_simulation(flat, ax) is ax
    assert sum(p.get_height() for p in ax.patches) == 50


def test_bad_kind_and_input(sim: SimulationResult) -> None:
    """An unknown kind or something that is not a SimulationResult is an InputError."""
    assert SIMULATION_KINDS == ("latency", "on_time")
    with pytest.raises(InputError, match="kind: expected one of"):
        plot_simulation(sim, kind="lateness")
    with pytest.raises(InputError, match="expected a SimulationResult"):
        plot_simulation(sim.per_sample)  # type: ignore[arg-type]
