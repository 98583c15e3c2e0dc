r"""Route costs of branch-and-price for any objective of :class:`~rccvrptw.objective.Objective`.

A column's cost is the evaluator's route objective at departure 0
(:func:`rccvrptw.evaluate.route_objective`); the labelling (:mod:`rccvrptw.bp.pricing`) and
:func:`route_cost` compute it with the same floats, in the same order. With the seed's
objective (``data.latency_only``) it is the worst-case latency of
:func:`rccvrptw.schedule.route_latency`, unchanged. Otherwise, for a route
``0 → v_1 → … → v_m`` with worst-case starts ``W_k`` (the top layer of the ``"worst"``
tables: ``d̄``, a box's ``d̄ + ε``, or a budget's layered recursion) and nominal starts
``N_k`` on ``d̄`` (both leaving the depot at 0, the nominal schedule being the evaluator's
layer 0, and a budget's layer 0 in the ``"worst"`` view too)::

    cost = Σ_k [ w_lat·p_k·W_k + w_idle·(N_k − a_k) + w_dist·d̄(v_{k−1}, v_k) ]      (per stop)
         + w_dist·b + w_dur·(N_m + s_m + b)                                        (closing)

``a_k = N_{k−1} + s_{k−1} + d̄(v_{k−1}, v_k)`` the nominal arrival, ``s`` the service times,
``b = d̄(v_m, 0)`` with ``return_to_depot`` and 0 without (the return is then neither driven
nor part of the duration). Every term but the closing one is a sum over stops, so a label
carries it as it goes; the closing term depends only on the last stop and the nominal time.

References
----------
Desaulniers, Desrosiers & Solomon (eds., 2005), *Column Generation*: resource extension
functions of the elementary shortest path problem with resource constraints.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from rccvrptw.objective import TERMS
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import TOLERANCE, Tables, depart, extend, leg, return_lateness, route_latency

__all__ = ["RouteCosts", "closing_cost", "plan_upper_bound", "route_cost", "route_costs", "term_costs", "with_prices"]

FloatArray = NDArray[np.float64]


class RouteCosts(NamedTuple):
    """The objective's weights as the labelling reads them (one value for compiled code).

    Attributes
    ----------
    weighted
        ``False`` for the seed's objective (``data.latency_only``): the cost is the worst-case
        latency alone, accumulated exactly as before; the other fields are then unused.
    latency
        ``w_lat · priority[i]`` per node (depot 0).
    idle, distance, duration
        The weights of those terms.
    nominal
        ``d̄``, the nominal travel times (the idle, distance and duration terms are nominal).
    """

    weighted: bool
    latency: FloatArray
    idle: float
    distance: float
    duration: float
    nominal: FloatArray


def route_costs(data: ProblemData) -> RouteCosts:
    """The :class:`RouteCosts` of ``data``'s objective and priorities (delays of departure excluded)."""
    obj = data.objective
    return RouteCosts(
        weighted=not data.latency_only,
        latency=_frozen(obj.latency * np.asarray(data.priority, dtype=np.float64)),
        idle=float(obj.idle),
        distance=float(obj.distance),
        duration=float(obj.duration),
        nominal=_frozen(data.travel_time),
    )


def _frozen(a: FloatArray) -> FloatArray:
    out = np.ascontiguousarray(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def term_costs(data: ProblemData, name: str) -> RouteCosts:
    """The :class:`RouteCosts` of term ``name`` alone at weight 1: a route's value of that term.

    The coefficients of a term limit's row in the master (``Objective.limits``).
    """
    unit = {term: float(term == name) for term in TERMS}
    costs = route_costs(data)
    return costs._replace(
        weighted=True,
        latency=_frozen(unit["latency"] * np.asarray(data.priority, dtype=np.float64)),
        idle=unit["idle"],
        distance=unit["distance"],
        duration=unit["duration"],
    )


def with_prices(costs: RouteCosts, data: ProblemData, prices: dict[str, float]) -> RouteCosts:
    """``costs`` with ``prices[term] ≥ 0`` added to each term's weight (the weighted labelling).

    A term limit's row ``Σ_r term_r λ_r ≤ limit`` has a dual ``μ ≤ 0``, so a route's reduced
    cost carries ``−μ · term_r``: the labelling prices the term at its weight plus ``−μ``.
    """
    latency = costs.latency
    if prices.get("latency", 0.0) > 0:
        latency = _frozen(latency + prices["latency"] * np.asarray(data.priority, dtype=np.float64))
    return costs._replace(
        weighted=True,
        latency=latency,
        idle=costs.idle + prices.get("idle", 0.0),
        distance=costs.distance + prices.get("distance", 0.0),
        duration=costs.duration + prices.get("duration", 0.0),
    )


def closing_cost(tab: Tables, costs: RouteCosts, last: int, nominal_leave: float) -> float:
    """The closing term ``w_dist·b + w_dur·(end)`` of a route ending at ``last`` (weighted objectives).

    ``nominal_leave`` is the nominal departure from ``last`` (its start plus its service).
    The labelling writes the same arithmetic out inline.
    """
    back = float(costs.nominal[last, 0]) if tab.return_to_depot else 0.0
    return costs.distance * back + costs.duration * (nominal_leave + back)


def route_cost(tab: Tables, costs: RouteCosts, route: Sequence[int], capacity: float = math.inf) -> float:
    """A route's cost as a column (``inf`` when it misses a window, the return or ``capacity``).

    ``tab`` is the ``"worst"`` view: one layer (nominal, or a box on ``d̄ + ε``) or a budget's
    ``G + 1`` layers, the worst-case starts being the top layer's. With ``costs.weighted``
    false, exactly :func:`rccvrptw.schedule.route_latency`; otherwise the weighted sum of the
    module's docstring, with the floats of the labelling (equal to
    :func:`rccvrptw.evaluate.route_objective` at departure 0 up to rounding).
    """
    if not costs.weighted:
        return route_latency(tab, route, capacity)
    base, ready, due, service, demand = tab.base, tab.ready, tab.due, tab.service, tab.demand
    nominal = costs.nominal
    layered = tab.layers > 0
    layers = depart(tab)  # a budget's departure layers (unused on one layer)
    leave = float(service[0])
    nominal_leave = leave
    prev = 0
    total = 0.0
    load = 0.0
    for v in route:
        if layered:
            _, starts, layers, _late = extend(tab, layers, prev, v)
            start = starts[-1]
        else:
            _, start = leg(leave, float(base[prev, v]), float(ready[v]))
            leave = start + float(service[v])
        if start > due[v] + TOLERANCE:
            return math.inf
        arrival, nominal_start = leg(nominal_leave, float(nominal[prev, v]), float(ready[v]))
        step = (
            float(costs.latency[v]) * start
            + costs.idle * (nominal_start - arrival)
            + costs.distance * float(nominal[prev, v])
        )
        total += step
        load += float(demand[v])
        nominal_leave = nominal_start + float(service[v])
        prev = v
    if load > capacity + TOLERANCE:
        return math.inf
    if not route:
        return total
    if layered:
        late = return_lateness(tab, layers, prev)[1] > TOLERANCE
    else:
        late = tab.return_to_depot and leave + float(base[prev, 0]) > tab.horizon + TOLERANCE
    if late:
        return math.inf
    return total + closing_cost(tab, costs, prev, nominal_leave)


def plan_upper_bound(data: ProblemData) -> float:
    """More than the objective of any feasible plan, whatever the weights (an artificial column's scale).

    A feasible plan starts every customer by its due time (up to the tolerance), so its
    latency is at most ``Σ p_i (u_i + tol)``. Each route's nominal end is at most its
    worst-case end (``d̄ ≤ d̄ + ε``): the horizon with ``return_to_depot``, else
    ``max_i (u_i + s_i)`` (plus the tolerance); and idle time, distance driven and duration
    are each at most that end (the nominal end is the depot's service plus the route's
    travel, waiting and service). At most ``min(K, n)`` routes are used.
    """
    obj = data.objective
    customers = slice(1, None)
    latency = float(np.sum(data.priority[customers] * (data.due[customers] + TOLERANCE)))
    if data.return_to_depot:
        end = float(data.due[0])
    else:
        end = float(np.max(data.due[customers] + data.service_time[customers]))
    routes = min(data.num_vehicles, data.num_customers)
    per_route = max(end, 0.0) + TOLERANCE
    return obj.latency * latency + (obj.idle + obj.distance + obj.duration) * routes * per_route
