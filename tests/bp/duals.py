"""Random duals for the pricing tests: customer rows, fleet rows, and cuts priced on arcs."""

from __future__ import annotations

import math
from collections.abc import Iterator
from itertools import pairwise, permutations
from typing import NamedTuple

import numpy as np

from rccvrptw.evaluate import RouteSchedule, evaluate_route
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import TOLERANCE

#: The labelling's ``useful`` argument when no arcs are recorded.
NOT_RECORDED = np.zeros((1, 1), dtype=np.bool_)


class Duals(NamedTuple):
    """What the labelling is given: arc prices, the fleet rows' thresholds and penalties, the capacity."""

    prices: np.ndarray
    thresholds: np.ndarray
    penalties: np.ndarray
    capacity: float

    def reduced_cost(self, cost: float, route: tuple[int, ...], load: float) -> float:
        """``cost`` less the prices collected along ``0 → route``, plus the fleet rows' penalty."""
        rc = cost - sum(float(self.prices[a, b]) for a, b in pairwise((0, *route)))
        return rc + sum(p for t, p in zip(self.thresholds, self.penalties) if load > t + TOLERANCE)


def feasible_routes(
    data: ProblemData, capacity: float | None = None
) -> Iterator[tuple[tuple[int, ...], RouteSchedule]]:
    """Every elementary route within the windows, the return and ``capacity`` (default the
    largest vehicle's), with its schedule from the evaluator (leaving the depot at 0)."""
    cap = float(data.capacity.max()) if capacity is None else capacity
    n = data.num_customers
    for size in range(1, n + 1):
        for route in permutations(range(1, n + 1), size):
            sched = evaluate_route(data, route, capacity=cap, departure=0.0)
            if (
                sched.load <= cap + TOLERANCE
                and not np.any(sched.violation > TOLERANCE)
                and sched.return_violation <= TOLERANCE
            ):
                yield route, sched


def random_duals(data: ProblemData, seed: int, cuts: int = 2) -> Duals:
    """Customer duals in ``[0, 250)``, fleet penalties, and ``cuts`` random sets whose arcs in carry
    ``[0, 60)``; the prices scaled by 0.1, 0.4 or 1."""
    rng = np.random.default_rng(seed)
    n = data.num_customers
    scale = float(rng.choice([0.1, 0.4, 1.0]))  # small duals leave few negative routes
    prices = np.zeros((n + 1, n + 1))
    prices[:, 1:] = scale * rng.uniform(0, 250, size=n)
    for _ in range(cuts):
        inside = np.zeros(n + 1, dtype=np.bool_)
        inside[1:] = rng.random(n) < 0.5
        prices[np.ix_(~inside, inside)] += scale * rng.uniform(0, 60)
    caps = sorted({float(c) for c in data.capacity}, reverse=True)
    thresholds = np.array([*caps[1:], -1.0])
    penalties = rng.uniform(0, 40, size=len(caps))
    penalties[-1] = rng.uniform(-40, 40)  # the route-count row may have either sign
    return Duals(prices, thresholds, penalties, caps[0])


def price(
    data: ProblemData,
    duals: Duals,
    exact: bool = True,
    *,
    max_labels: int = 10_000_000,
    bounded: bool = False,
    threshold: float = 0.0,
    useful: np.ndarray = NOT_RECORDED,
    subset_rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple:  # type: ignore[type-arg]
    """The labelling on every arc with ``duals`` (full ng memory: elementary), up to 50 routes;
    ``bounded`` with the master's completion bounds; ``subset_rows`` the subset-row arguments
    ``(visit, memory, price)`` (none: zero-width)."""
    from rccvrptw.bp.costs import route_costs
    from rccvrptw.bp.master import load_unit, longest_route
    from rccvrptw.bp.pricing import ng_neighbourhoods, price_routes
    from rccvrptw.schedule import tables

    n = data.num_customers
    allowed = np.ones((n + 1, n + 1), dtype=np.bool_)
    np.fill_diagonal(allowed, False)
    tab = tables(data, "worst")
    longest = longest_route(data.demand[1:], duals.capacity) if bounded else 0
    if subset_rows is None:
        subset_rows = (np.zeros((n + 1, 0), dtype=np.uint64), np.zeros((n + 1, 0), dtype=np.uint64), np.zeros(0))
    return price_routes(  # type: ignore[no-any-return]
        tab, route_costs(data), duals.capacity, duals.prices, duals.thresholds, duals.penalties, allowed,
        ng_neighbourhoods(tab.deviated, n), exact, 50, max_labels, math.inf, longest,
        load_unit(data.demand[1:], duals.capacity), threshold, useful, *subset_rows,
    )  # fmt: skip
