r"""The strong two-index formulation (``formulation="strong"``, the default).

Compared with the seed's three-index model (one copy of every arc per vehicle, one big M):

* **vehicle types** — vehicles that differ only in capacity are what matters, so arcs are
  indexed by *type* ``t`` (distinct capacity, ``m_t`` vehicles); a homogeneous fleet gives
  a plain two-index model without vehicle symmetry;
* **customers-still-to-serve flow** ``g[i,j]`` — conservation ``−1`` at every customer,
  ``x ≤ g ≤ (N_t − [i≠0]) x`` — which eliminates subtours and gives the valid latency
  bound ``Σ_j l_j ≥ Σ_(i,j) (srv_i + d_ij) g_ij`` (exact for the CCVRP without waiting);
* a **load flow** for capacity when demands are not all equal (otherwise the count flow
  ``g`` already is the load);
* **per-arc big-M** ``M_ij = max(0, u_i + srv_i + d_ij − r_j)`` instead of one global ``M``;
* a **time flow** ``y[i,j] = l_i · x_ij`` (``Σ_j y_ij = l_i``, ``l_j ≥ Σ_i y_ij + (srv_i + d_ij)
  x_ij``), a big-M-free copy of the schedule that stays tight on fractional ``x``;
* **window tightening** of ready times through predecessors and **arc elimination**
  (``r_i + srv_i + d_ij > u_j``, ``q_i + q_j > c_t``);
* **budget uncertainty** by layered latencies ``l[j,γ]``, ``γ = 0..G``: the MILP form of the
  schedule algebra's recursion (``docs/architecture.md``, :mod:`rccvrptw.schedule`)
  ``l(j,γ) ≥ l(i,γ) + srv_i + base_ij`` and ``l(j,γ) ≥ l(i,γ−1) + srv_i + deviated_ij``; a box
  is one layer on ``d̄ + ε``.

Every constant (travel times per layer, ``srv + d`` terms, big-M values, the number of layers
``G``, the return horizon) is read from the worst view of the algebra,
:func:`rccvrptw.schedule.tables` with ``view="worst"``: nominal and box data have ``G = 0``
(on ``d̄``, resp. ``d̄ + ε``), a budget has ``G = min(Γ, n + 1)`` with layer 0 nominal (one
layer more than the customers need when the return is free; it repeats the one below).
A MIP start's latencies are the algebra's schedule of each route
(:func:`rccvrptw.schedule.schedule_route`, one column per layer).

Nodes are the depot ``0`` and the customers; a route ends with an arc ``(i, 0)`` whose
travel time plays no role unless ``return_to_depot`` is set.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.common.collections import ComponentMap

from rccvrptw.arcs import eliminate_arcs
from rccvrptw.errors import EvaluationMismatchError
from rccvrptw.evaluate import Solution, assign_vehicles, best_departure
from rccvrptw.milp.base import BuiltModel, choose_formulation, model_size
from rccvrptw.objective import TERMS, Objective
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import Tables, schedule_route, tables, within

__all__ = [
    "StrongOptions",
    "build_strong_bigm_model",
    "build_strong_model",
    "build_strong_plain_model",
    "build_strong_position_model",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StrongOptions:
    """Switches of the strong model, for measuring what each lever is worth.

    The model is a list of constraint families, each added by one builder of this module
    (in this order, which fixes the solver's rows and columns):

    ======================================  =========================================
    family (builder)                        switched by
    ======================================  =========================================
    variables ``x, g, l`` (arcs)            ``tighten`` (arc elimination, ready times)
    objective                               always
    degree / assignment                     always
    customers-still-to-serve flow ``g``     always (it eliminates subtours)
    load flow ``f``                         the data: unequal demands only
    time propagation, per-arc big-M         always
    budget layers                           the data: a budget Γ ≥ 1 only
    time flow ``y = l·x``                   ``time_flow``
    return to the depot                     the data: ``return_to_depot``
    position-split flow ``z``               ``positions``
    latency bound of the ``g`` flow         ``latency_flow``
    ======================================  =========================================

    The families marked "always" or "the data" are what makes the model exact; the
    switches are the levers whose value is measured.

    Parameters
    ----------
    latency_flow
        Add the customers-still-to-serve bound ``Σ l ≥ Σ (srv + d) g`` (the flow itself is
        always there: it eliminates subtours).
    tighten
        Tighten ready times and eliminate arcs that no feasible plan can use.
    time_flow
        Add time-flow variables ``y[i,j] = l_i x_ij`` (``l_j ≥ Σ_i y_ij + (srv_i+d_ij) x_ij``),
        a big-M-free propagation of the schedule (on by default: it halves the median
        time of Study A's loose instances and removes its slowest cases).
    positions
        Split the count flow by position from the end of the route: continuous
        ``z[i,j,k]`` (arc ``i → j`` with ``k`` customers left from ``j`` on), ``x = Σ_k z``,
        ``g = Σ_k k z``, conservation level by level. The time-dependent bound of the
        minimum latency problem: much stronger when windows are wide, larger always.
    """

    latency_flow: bool = True
    tighten: bool = True
    time_flow: bool = True
    positions: bool = False


_Arc = tuple[int, int]


@dataclass(frozen=True)
class _Network:
    """Index sets and constants every constraint family of the strong model reads.

    Attributes
    ----------
    tab
        The worst view of the schedule algebra (travel times per layer, windows, service).
    customers
        Customer nodes ``1..n``.
    layers
        Latency layers ``γ = 0..G`` (``[0]`` nominal / box).
    ready
        Ready times, tightened through predecessors when :attr:`StrongOptions.tighten` is set.
    capacities, fleet
        Capacity ``c_t`` and number of vehicles ``m_t`` of each vehicle type ``t``.
    most_customers
        ``N_t``: most customers a vehicle of type ``t`` can carry (at least 1).
    equal_demands
        All demands equal: the count flow is the load, no load flow is needed.
    xarcs, xarc_set
        Binary arc variables ``(t, i, j)`` kept by elimination and capacity (list and set).
    arcs, customer_arcs
        Arcs ``(i, j)`` with some vehicle type, and those into a customer (``j ≠ 0``).
    types_on
        Vehicle types of each arc.
    into, out_of
        Arcs into and out of every node (depot included).
    removed
        Customer-to-customer arcs eliminated by preprocessing.
    """

    tab: Tables
    customers: list[int]
    layers: list[int]
    ready: np.ndarray
    capacities: list[float]
    fleet: dict[int, int]
    most_customers: dict[int, int]
    equal_demands: bool
    xarcs: list[tuple[int, int, int]]
    xarc_set: frozenset[tuple[int, int, int]]
    arcs: list[_Arc]
    customer_arcs: list[_Arc]
    types_on: dict[_Arc, list[int]]
    into: dict[int, list[_Arc]]
    out_of: dict[int, list[_Arc]]
    removed: int

    @property
    def type_ids(self) -> list[int]:
        """Vehicle types ``t = 0..T−1``, largest capacity first."""
        return list(range(len(self.capacities)))

    @property
    def longest(self) -> int:
        """Most customers any vehicle can carry (the count flow's upper bound)."""
        return max(self.most_customers.values())


def _max_customers(demands: list[float], capacity: float) -> int:
    """Most customers a vehicle of ``capacity`` can carry (smallest demands first)."""
    total, count = 0.0, 0
    for x in sorted(demands):
        if not within(total + x, capacity):
            break
        total += x
        count += 1
    return count


def build_strong_model(data: ProblemData, options: StrongOptions | None = None) -> BuiltModel:
    """Build the strong MILP of ``data`` (nominal, box or budget uncertainty, any fleet).

    The model is the list of its constraint families below, in declaration order (the order
    fixes the solver's rows and columns, so it is part of the model).

    Parameters
    ----------
    data
        The instance; its uncertainty set decides the latency layers (through the schedule
        algebra's worst view).
    options
        Which levers to switch on (default: all that pay off on the benchmarks).

    Returns
    -------
    BuiltModel
        The model, a route reader and a MIP-start encoder.

    References
    ----------
    Gavish, B. & Graves, S. C. (1978). The travelling salesman problem and related problems
    (single-commodity flow); Bertsimas, D. & Sim, M. (2004). The price of robustness;
    Ngueveu, S. U., Prins, C. & Wolfler Calvo, R. (2010). An effective memetic algorithm
    for the cumulative capacitated vehicle routing problem (CCVRP flow bounds).
    """
    choose_formulation(data, "strong")  # one trip per vehicle from the depot at time 0, or an InputError
    opts = options or StrongOptions()
    net = _network(data, tighten=opts.tighten)
    terms = None if data.latency_only else _objective_terms(data)
    m = pyo.ConcreteModel(name=f"strong[{data.name}]")
    _add_variables(m, net)
    if terms is None:
        _add_objective(m, net)
    else:
        _add_term_variables(m, net, terms)
        _add_weighted_objective(m, net, terms)
    _add_degree(m, net)
    _add_count_flow(m, net)
    if not net.equal_demands:
        _add_load_flow(m, net)
    _add_time_propagation(m, net)
    if net.tab.layers:
        _add_budget_layers(m, net)
    if opts.time_flow:
        _add_time_flow(m, net)
    if net.tab.return_to_depot:
        _add_return_to_depot(m, net)
    if opts.positions:
        _add_positions(m, net)
    if opts.latency_flow:
        _add_latency_bound(m, net)
    if terms is not None and terms.ends:
        _add_nominal_ends(m, net, terms)
    size = model_size(
        m,
        arcs=len(net.arcs),
        arcs_removed=net.removed,
        vehicle_types=len(net.capacities),
        latency_layers=len(net.layers),
    )
    return BuiltModel(
        model=m,
        routes=_route_reader(m, net),
        start=_start_encoder(data, m, net, opts, terms),
        name="strong",
        size=size,
    )


def _network(data: ProblemData, *, tighten: bool) -> _Network:
    """Vehicle types, the arcs each can use (after elimination) and the worst view's constants."""
    tab = tables(data, "worst")
    q = tab.demand
    arcset = eliminate_arcs(data, tighten=tighten)
    types = [c for c, _ in data.vehicle_types]
    tids = list(range(len(types)))
    dem = [float(x) for x in q[1:]]

    def type_ok(t: int, i: int, j: int) -> bool:
        load = (q[i] if i else 0.0) + (q[j] if j else 0.0)
        return within(load, types[t])

    xarcs = [(t, i, j) for t in tids for (i, j) in arcset.arcs if type_ok(t, i, j)]
    arcs = sorted({(i, j) for (_, i, j) in xarcs})
    types_on: dict[_Arc, list[int]] = {a: [] for a in arcs}
    for t, i, j in xarcs:
        types_on[(i, j)].append(t)
    cust = list(range(1, data.num_customers + 1))
    into: dict[int, list[_Arc]] = {j: [] for j in [0, *cust]}
    out_of: dict[int, list[_Arc]] = {i: [] for i in [0, *cust]}
    for i, j in arcs:
        into[j].append((i, j))
        out_of[i].append((i, j))
    return _Network(
        tab=tab,
        customers=cust,
        # Layer γ keeps an arc at ``base`` or, from layer γ − 1, takes ``deviated`` (equal for
        # nominal and box data, which have one layer); the worst view has no absorbing top layer.
        layers=list(range(tab.layers + 1)),
        ready=np.asarray(arcset.ready),
        capacities=types,
        fleet={t: k for t, (_, k) in enumerate(data.vehicle_types)},
        most_customers={t: max(1, _max_customers(dem, types[t])) for t in tids},
        equal_demands=bool(np.all(q[1:] == q[1])),
        xarcs=xarcs,
        xarc_set=frozenset(xarcs),
        arcs=arcs,
        customer_arcs=[(i, j) for (i, j) in arcs if j != 0],
        types_on=types_on,
        into=into,
        out_of=out_of,
        removed=arcset.removed,
    )


def _arc_used(m: pyo.ConcreteModel, net: _Network, i: int, j: int) -> Any:
    """``Σ_t x[t,i,j]``: whether some vehicle drives ``i → j``."""
    return sum(m.x[t, i, j] for t in net.types_on[(i, j)])


def _add_variables(m: pyo.ConcreteModel, net: _Network) -> None:
    """Arcs ``x[t,i,j]`` (binary), customers still to serve ``g[i,j]``, latencies ``l[j,γ]`` in their windows."""
    m.x = pyo.Var(net.xarcs, domain=pyo.Binary)
    m.g = pyo.Var(net.customer_arcs, bounds=(0, net.longest))
    ready, due = net.ready, net.tab.due

    def lat_bounds(_m: Any, j: int, g: int) -> tuple[float, float]:
        return float(ready[j]), float(due[j])

    m.l = pyo.Var(net.customers, net.layers, bounds=lat_bounds)


def _add_objective(m: pyo.ConcreteModel, net: _Network) -> None:
    """Minimise the total worst-case latency ``Σ_j l[j,G]`` (the top layer)."""
    top = net.tab.top
    m.obj = pyo.Objective(expr=sum(m.l[j, top] for j in net.customers), sense=pyo.minimize)


@dataclass(frozen=True)
class _Terms:
    """What an objective other than the seed's (:attr:`ProblemData.latency_only`) adds to the model.

    Attributes
    ----------
    objective
        The weights, and whether departures may be delayed.
    priority
        Weight of each customer's worst-case start in the latency term (index 0 the depot).
    nominal
        Nominal travel times ``d̄`` (distance, idle time and duration are nominal).
    ends
        Idle time or duration is weighted: each route's last nominal start is needed.
    departures
        Departures may be delayed and a weighted term rewards it (idle time, duration); with
        latency and distance alone the best departure is 0, so none is modelled.
    own_nominal
        The nominal starts are variables of their own (a box, whose worst view has no nominal
        layer); for nominal data and a budget they are the latencies' layer 0.
    """

    objective: Objective
    priority: np.ndarray
    nominal: np.ndarray
    ends: bool
    departures: bool
    own_nominal: bool


def _objective_terms(data: ProblemData) -> _Terms:
    """The objective of ``data`` as the strong model sees it (called when it is not the seed's)."""
    w = data.objective
    ends = w.idle > 0 or w.duration > 0 or "idle" in w.limits or "duration" in w.limits
    return _Terms(
        objective=w,
        priority=np.asarray(data.priority, dtype=np.float64),
        nominal=np.asarray(data.travel_time, dtype=np.float64),
        ends=ends,
        departures=ends and w.delayed_departure,
        own_nominal=not data.is_nominal and data.budget is None,
    )


def _departure(m: pyo.ConcreteModel, j: int) -> Any | None:
    """Departure of the route whose first customer is ``j`` (``None``: every route leaves at 0)."""
    departure = m.component("departure")
    return None if departure is None else departure[j]


def _nominal_start(m: pyo.ConcreteModel, terms: _Terms, j: int) -> Any:
    """The variable holding customer ``j``'s nominal service start."""
    return m.nominal_start[j] if terms.own_nominal else m.l[j, 0]


def _add_term_variables(m: pyo.ConcreteModel, net: _Network, terms: _Terms) -> None:
    """Departures ``t[j]``, nominal starts ``sn[j]`` (a box) and last nominal starts ``z[j]``, as the objective needs.

    ``t[j]`` is the departure of the route whose first customer is ``j`` (0 unless ``x_0j``;
    at most ``u_j − srv_0 − d_0j``, the latest departure that still serves ``j`` in time);
    ``sn[j] ∈ [r_j, u_j]`` (on the instance's own ready times: the tightened ones hold for the
    worst case); ``z[j] ∈ [0, u_j]`` stands for ``sn[j] · x_j0``.
    """
    tab, due = net.tab, net.tab.due
    if terms.departures:
        first = [j for j in net.customers if (0, j) in net.types_on]
        latest = {j: max(0.0, float(due[j] - tab.service[0] - tab.base[0, j])) for j in first}
        m.departure = pyo.Var(first, bounds=lambda _m, j: (0.0, latest[j]))
        m.departure_used = pyo.Constraint(
            first, rule=lambda _m, j: m.departure[j] <= latest[j] * _arc_used(m, net, 0, j)
        )
    if not terms.ends:
        return
    if terms.own_nominal:
        ready = tab.ready
        m.nominal_start = pyo.Var(net.customers, bounds=lambda _m, j: (float(ready[j]), float(due[j])))
    last = [j for j in net.customers if (j, 0) in net.types_on]
    m.last_start = pyo.Var(last, bounds=lambda _m, j: (0.0, float(due[j])))


def _add_weighted_objective(m: pyo.ConcreteModel, net: _Network, terms: _Terms) -> None:
    r"""Minimise the weighted sum of the terms (:class:`~rccvrptw.objective.Objective`), every one exact.

    With ``X_ij = Σ_t x[t,i,j]``, ``z_j`` the last nominal start of the route ending at ``j``
    and ``t_j`` the departure of the route starting at ``j``:

    * latency ``Σ_j priority_j · l[j,G]`` (the worst-case starts);
    * distance ``Σ_(i,j), j≠0 d̄_ij X_ij`` plus ``Σ_j d̄_j0 X_j0`` when ``return_to_depot``;
    * idle time, by telescoping: on a route ``0 → v1 → … → vm`` the nominal waiting sums to
      ``sn_vm − t − srv_0 − Σ_(k<m) srv_vk − Σ d̄`` over its arcs up to ``vm``, hence
      ``Σ_j z_j − Σ_j (srv_0 X_0j + t_j) − Σ_j srv_j + Σ_j srv_j X_j0 − Σ_(i,j), j≠0 d̄_ij X_ij``;
    * duration ``Σ_j z_j + Σ_j (srv_j + [return] d̄_j0) X_j0 − Σ_j t_j`` (end minus departure).

    **Why the optimum takes the true values.** For fixed arcs and departures every service
    start is only bounded from below (the recursion's constraints and the windows' ready
    times), so the true schedule — the earliest one, leaving at ``t`` — is feasible and lies
    below every feasible point, stop by stop; a plan cannot lower ``sn`` below it. ``z_j`` is
    only bounded by ``z_j ≥ sn_j − u_j (1 − X_j0)`` and ``z_j ≥ 0``: ``z_j ≥ sn_j`` at a route's last
    customer, nothing elsewhere (``sn_j ≤ u_j``). The objective's coefficients on ``z``,
    ``sn`` (through ``z``) and ``l`` are non-negative, so for fixed arcs and departures its
    least value is at the true schedule with ``z_j = sn_j X_j0``: exactly the evaluator's terms.
    Where a coefficient is 0 (a customer of priority 0, an unweighted term) the variable may
    sit above its true value, which changes nothing. The departure's coefficient is negative
    (idle time and duration fall as the route leaves later), but every start it delays is
    bounded by ``sn ≥ t + …``, and the model's least value over ``t`` is the least cost over
    the departures, :func:`rccvrptw.evaluate.best_departure`'s.

    **Term limits** (``Objective.limits``, never with delayed departures) are rows
    ``term ≤ limit`` on the same expressions. Every variable of a term's expression sits at or
    above its true value and the expression grows with it, so the row holds for some values of
    the variables exactly when it holds for the true schedule: the limit is exact too.
    """
    m.obj = pyo.Objective(expr=_weighted_terms(m, net, terms, terms.objective.weights), sense=pyo.minimize)
    limits = dict(terms.objective.limits)
    if limits:

        def limit(_m: Any, name: str) -> Any:
            expr = _weighted_terms(m, net, terms, {name: 1.0})
            if isinstance(expr, int | float):  # no variable in it (e.g. priorities 0): at most 0 <= limit
                return pyo.Constraint.Skip
            return expr <= limits[name]

        m.term_limit = pyo.Constraint(list(limits), rule=limit)


def _weighted_terms(m: pyo.ConcreteModel, net: _Network, terms: _Terms, weights: Mapping[str, float]) -> Any:
    """``Σ weights[term] · term`` as a linear expression (terms not in ``weights`` weigh 0).

    The objective uses the objective's weights; a term limit (``Objective.limits``) is
    the row ``term ≤ limit``, the expression of weight 1 on that term alone.
    """
    latency, idle, distance, duration = (float(weights.get(name, 0.0)) for name in TERMS)
    p, d = terms.priority, terms.nominal
    s, top, back = net.tab.service, net.tab.top, net.tab.return_to_depot
    ends = idle + duration
    arc_cost: dict[_Arc, float] = {}
    for i, j in net.arcs:
        if j != 0:
            cost = (distance - idle) * float(d[i, j])
        else:
            cost = ends * float(s[i]) + ((distance + duration) * float(d[i, 0]) if back else 0.0)
        if i == 0:
            cost -= idle * float(s[0])
        arc_cost[(i, j)] = cost
    expr: Any = -idle * float(s[1:].sum())
    if latency > 0:
        expr += sum(latency * float(p[j]) * m.l[j, top] for j in net.customers if p[j] > 0)
    expr += sum(cost * _arc_used(m, net, i, j) for (i, j), cost in arc_cost.items() if cost != 0.0)
    if terms.ends and ends > 0:
        expr += sum(ends * m.last_start[j] for j in m.last_start)
    if terms.departures and ends > 0:
        expr -= sum(ends * m.departure[j] for j in m.departure)
    return expr


def _add_nominal_ends(m: pyo.ConcreteModel, net: _Network, terms: _Terms) -> None:
    """The nominal schedule (a box: its own recursion on ``d̄``) and ``z_j ≥ sn_j − u_j (1 − x_j0)``.

    A box's nominal starts follow the model's worst-case propagation on ``d̄``:
    ``sn_j ≥ (srv_0 + d̄_0j) x_0j + t_j`` and ``sn_j ≥ sn_i + srv_i + d̄_ij − M_ij (1 − x_ij)``
    with ``M_ij = max(0, u_i + srv_i + d̄_ij − r_j)`` (skipped when ``M ≤ 0``). ``z_j`` is also
    at least ``r_j x_j0`` and, for nominal data with the time flow, ``y[j,0] = l[j,0] x_j0``
    (cuts that the true values meet; see :func:`_add_weighted_objective`).
    """
    tab, d = net.tab, terms.nominal
    s, due = tab.service, tab.due
    if terms.own_nominal:
        ready = tab.ready

        def nominal(_m: Any, i: int, j: int) -> Any:
            x = _arc_used(m, net, i, j)
            if i == 0:
                lead = float(s[0] + d[0, j])
                departure = _departure(m, j)
                if departure is not None:
                    return m.nominal_start[j] >= lead * x + departure
                if lead <= ready[j]:
                    return pyo.Constraint.Skip
                return m.nominal_start[j] >= lead * x
            bm = max(0.0, float(due[i] + s[i] + d[i, j]) - float(ready[j]))
            if bm <= 0.0:
                return pyo.Constraint.Skip
            return m.nominal_start[j] >= m.nominal_start[i] + float(s[i] + d[i, j]) - bm * (1 - x)

        m.nominal_prop = pyo.Constraint(net.customer_arcs, rule=nominal)
    low = {j: float(_nominal_start(m, terms, j).lb) for j in m.last_start}
    m.last_low = pyo.Constraint(
        list(m.last_start),
        rule=lambda _m, j: (
            m.last_start[j] >= _nominal_start(m, terms, j) - float(due[j]) * (1 - _arc_used(m, net, j, 0))
        ),
    )
    m.last_ready = pyo.Constraint(
        list(m.last_start), rule=lambda _m, j: m.last_start[j] >= low[j] * _arc_used(m, net, j, 0)
    )
    if tab.layers == 0 and not terms.own_nominal and m.component("y") is not None:
        m.last_flow = pyo.Constraint(list(m.last_start), rule=lambda _m, j: m.last_start[j] >= m.y[j, 0])


def _add_degree(m: pyo.ConcreteModel, net: _Network) -> None:
    """Every customer served once, at most ``m_t`` vehicles of type ``t``, flow conservation per type."""
    into, out_of, types_on = net.into, net.out_of, net.types_on
    m.serve = pyo.Constraint(net.customers, rule=lambda _m, j: sum(_arc_used(m, net, *a) for a in into[j]) == 1)
    m.fleet = pyo.Constraint(
        net.type_ids,
        rule=lambda _m, t: sum(m.x[t, 0, j] for (_, j) in out_of[0] if t in types_on[(0, j)]) <= net.fleet[t],
    )

    def conserve(_m: Any, t: int, h: int) -> Any:
        ins = [m.x[t, i, h] for (i, _) in into[h] if t in types_on[(i, h)]]
        outs = [m.x[t, h, j] for (_, j) in out_of[h] if t in types_on[(h, j)]]
        if not ins and not outs:
            return pyo.Constraint.Skip
        return sum(ins) == sum(outs)

    m.conserve = pyo.Constraint(net.type_ids, net.customers, rule=conserve)


def _add_count_flow(m: pyo.ConcreteModel, net: _Network) -> None:
    """Customers still to serve: ``−1`` at every customer, ``x ≤ g ≤ (N_t − [i≠0]) x`` (no subtours).

    Counted on arcs into customers only. With equal demands ``gup`` (per type) is the capacity.
    Its latency bound is :func:`_add_latency_bound`.
    """
    into, out_of, types_on, nmax = net.into, net.out_of, net.types_on, net.most_customers
    m.gflow = pyo.Constraint(
        net.customers,
        rule=lambda _m, h: sum(m.g[a] for a in into[h] if a[1] != 0) - sum(m.g[a] for a in out_of[h] if a[1] != 0) == 1,
    )
    m.glow = pyo.Constraint(net.customer_arcs, rule=lambda _m, i, j: m.g[i, j] >= _arc_used(m, net, i, j))
    m.gup = pyo.Constraint(
        net.customer_arcs,
        rule=lambda _m, i, j: m.g[i, j] <= sum((nmax[t] - (1 if i else 0)) * m.x[t, i, j] for t in types_on[(i, j)]),
    )


def _add_latency_bound(m: pyo.ConcreteModel, net: _Network) -> None:
    """``Σ_j l[j,0] ≥ Σ_(i,j) (srv_i + d̄_ij) g_ij``, the count flow's latency bound (every layer is above 0)."""
    s, base = net.tab.service, net.tab.base
    m.latency_bound = pyo.Constraint(
        expr=sum(m.l[j, 0] for j in net.customers)
        >= sum(float(s[i] + base[i, j]) * m.g[i, j] for (i, j) in net.customer_arcs)
    )


def _add_load_flow(m: pyo.ConcreteModel, net: _Network) -> None:
    """Load on board ``f[i,j]``: ``q_h`` delivered at every customer, ``q_j x ≤ f ≤ (c_t − q_i) x``."""
    into, out_of, types_on, types, q = net.into, net.out_of, net.types_on, net.capacities, net.tab.demand
    m.f = pyo.Var(net.customer_arcs, bounds=(0, max(types)))
    m.fflow = pyo.Constraint(
        net.customers,
        rule=lambda _m, h: (
            sum(m.f[a] for a in into[h] if a[1] != 0) - sum(m.f[a] for a in out_of[h] if a[1] != 0) == float(q[h])
        ),
    )
    m.flow_low = pyo.Constraint(
        net.customer_arcs, rule=lambda _m, i, j: m.f[i, j] >= float(q[j]) * _arc_used(m, net, i, j)
    )
    m.fup = pyo.Constraint(
        net.customer_arcs,
        rule=lambda _m, i, j: (
            m.f[i, j] <= sum((types[t] - (float(q[i]) if i else 0.0)) * m.x[t, i, j] for t in types_on[(i, j)])
        ),
    )


def _big_m(net: _Network, i: int, j: int, travel: np.ndarray) -> float:
    """``M_ij = max(0, u_i + srv_i + d_ij − r_j)`` for the arc's travel time ``travel[i,j]``."""
    tab = net.tab
    return max(0.0, float(tab.due[i] + tab.service[i] + travel[i, j]) - float(net.ready[j]))


def _add_time_propagation(m: pyo.ConcreteModel, net: _Network) -> None:
    """``l[j,γ] ≥ l[i,γ] + srv_i + d̄_ij − M_ij (1 − x_ij)`` on every layer, per-arc big-M (skipped when ``M ≤ 0``).

    The first arc leaves the depot at ``srv_0`` (plus the route's departure when departures
    may be delayed, :func:`_add_term_variables`); every layer above 0 may deviate on it.
    """
    base, dev, s, ready = net.tab.base, net.tab.deviated, net.tab.service, net.ready

    def prop(_m: Any, i: int, j: int, g: int) -> Any:
        x = _arc_used(m, net, i, j)
        if i == 0:
            lead = float(s[0] + (dev if g > 0 else base)[0, j])
            departure = _departure(m, j)
            if departure is not None:
                return m.l[j, g] >= lead * x + departure
            if lead <= ready[j]:
                return pyo.Constraint.Skip
            return m.l[j, g] >= lead * x
        bm = _big_m(net, i, j, base)
        if bm <= 0.0:
            return pyo.Constraint.Skip
        return m.l[j, g] >= m.l[i, g] + float(s[i] + base[i, j]) - bm * (1 - x)

    m.prop = pyo.Constraint(net.customer_arcs, net.layers, rule=prop)


def _add_budget_layers(m: pyo.ConcreteModel, net: _Network) -> None:
    """``l[j,γ] ≥ l[i,γ−1] + srv_i + deviated_ij − M_ij (1 − x_ij)`` and ``l[j,γ] ≥ l[j,γ−1]`` for ``γ ≥ 1``."""
    dev, s = net.tab.deviated, net.tab.service

    def deviate(_m: Any, i: int, j: int, g: int) -> Any:
        if i == 0:
            return pyo.Constraint.Skip
        bm = _big_m(net, i, j, dev)
        if bm <= 0.0:
            return pyo.Constraint.Skip
        return m.l[j, g] >= m.l[i, g - 1] + float(s[i] + dev[i, j]) - bm * (1 - _arc_used(m, net, i, j))

    m.dev = pyo.Constraint(net.customer_arcs, net.layers[1:], rule=deviate)
    m.mono = pyo.Constraint(net.customers, net.layers[1:], rule=lambda _m, j, g: m.l[j, g] >= m.l[j, g - 1])


def _latest_leave(tab: Tables, i: int, j: int) -> float:
    """Latest service start at ``i`` that still reaches ``j`` (or the depot) in time on ``d̄``."""
    due, s, base = tab.due, tab.service, tab.base
    if j == 0:
        if not tab.return_to_depot:
            return float(due[i])
        return min(float(due[i]), float(tab.horizon - s[i] - base[i, 0]))
    return min(float(due[i]), float(due[j] - s[i] - base[i, j]))


def _add_time_flow(m: pyo.ConcreteModel, net: _Network) -> None:
    """``y[i,j] = l[i,top] · x_ij``: a big-M-free copy of the propagation on the top layer.

    ``r_i x ≤ y ≤ latest_leave x``, ``Σ_j y_ij = l[i,top]``, ``l[j,top] ≥ Σ_i y_ij + (srv_i + d̄_ij) x_ij``.
    Without layers this is exact; with layers it keeps every customer arc at ``base`` (a
    relaxation of the deviation rule, valid because ``l[·,top] ≥ l[·,top−1]``), while the first
    arc may deviate on the top layer (and carries the route's departure when it may be delayed).
    """
    tab, into, out_of, ready = net.tab, net.into, net.out_of, net.ready
    base, dev, s, due, top = tab.base, tab.deviated, tab.service, tab.due, tab.top
    yarcs = [(i, j) for (i, j) in net.arcs if i != 0]
    m.y = pyo.Var(yarcs, bounds=lambda _m, i, j: (0.0, float(due[i])))
    m.ylo = pyo.Constraint(yarcs, rule=lambda _m, i, j: m.y[i, j] >= float(ready[i]) * _arc_used(m, net, i, j))
    m.yup = pyo.Constraint(yarcs, rule=lambda _m, i, j: m.y[i, j] <= _latest_leave(tab, i, j) * _arc_used(m, net, i, j))
    m.yout = pyo.Constraint(net.customers, rule=lambda _m, i: sum(m.y[a] for a in out_of[i]) == m.l[i, top])

    def arrive(_m: Any, j: int) -> Any:
        reach = sum(
            m.y[i, j] + float(s[i] + base[i, j]) * _arc_used(m, net, i, j) for (i, _) in into[j] if i != 0
        ) + sum(float(s[0] + dev[0, j]) * _arc_used(m, net, 0, j) for (i, _) in into[j] if i == 0)
        departure = _departure(m, j)
        return m.l[j, top] >= (reach if departure is None else reach + departure)

    m.yin = pyo.Constraint(net.customers, rule=arrive)


def _add_return_to_depot(m: pyo.ConcreteModel, net: _Network) -> None:
    """``l[i,γ] + srv_i + d_i0 ≤ horizon + M (1 − x_i0)``: on ``d̄`` every layer, on ``deviated`` from ``γ − 1``."""
    tab = net.tab
    due, s, horizon = tab.due, tab.service, tab.horizon

    def back_on(travel: np.ndarray) -> Any:
        def back(_m: Any, i: int, g: int) -> Any:
            if (i, 0) not in net.types_on:
                return pyo.Constraint.Skip
            bm = max(0.0, float(due[i] + s[i] + travel[i, 0]) - horizon)
            return m.l[i, g] + float(s[i] + travel[i, 0]) <= horizon + bm * (1 - _arc_used(m, net, i, 0))

        return back

    m.back = pyo.Constraint(net.customers, net.layers, rule=back_on(tab.base))
    if tab.layers:
        m.back_dev = pyo.Constraint(net.customers, net.layers[:-1], rule=back_on(tab.deviated))


def _add_positions(m: pyo.ConcreteModel, net: _Network) -> None:
    """Position-from-the-end flows ``z[i,j,k]`` (see :class:`StrongOptions`): ``x = Σ_k z``, ``g = Σ_k k z``."""
    into, out_of, carcs, gmax = net.into, net.out_of, net.customer_arcs, net.longest
    levels = list(range(1, gmax + 1))
    zidx = [(i, j, k) for (i, j) in carcs for k in levels if k <= gmax - (1 if i else 0)]
    zset = set(zidx)
    m.z = pyo.Var(zidx, bounds=(0, 1))
    m.zx = pyo.Constraint(
        carcs, rule=lambda _m, i, j: sum(m.z[i, j, k] for k in levels if (i, j, k) in zset) == _arc_used(m, net, i, j)
    )
    m.zg = pyo.Constraint(
        carcs, rule=lambda _m, i, j: sum(k * m.z[i, j, k] for k in levels if (i, j, k) in zset) == m.g[i, j]
    )

    def zflow(_m: Any, h: int, k: int) -> Any:
        ins = [m.z[i, h, k] for (i, _) in into[h] if i != h and (i, h, k) in zset]
        if k == 1:
            outs: list[Any] = [_arc_used(m, net, h, 0)] if (h, 0) in net.types_on else []
        else:
            outs = [m.z[h, j, k - 1] for (_, j) in out_of[h] if j != 0 and (h, j, k - 1) in zset]
        if not ins and not outs:
            return pyo.Constraint.Skip
        return sum(ins) == sum(outs)

    m.zflow = pyo.Constraint(net.customers, levels, rule=zflow)


def _route_reader(m: pyo.ConcreteModel, net: _Network) -> Callable[[], Solution]:
    """Read the routes of each vehicle type from the loaded ``x`` values."""
    n = len(net.customers)

    def routes() -> Solution:
        result: list[list[int]] = []
        for t in net.type_ids:
            succ: dict[int, int] = {}
            starts: list[int] = []
            for tt, i, j in net.xarcs:
                if tt != t or pyo.value(m.x[tt, i, j]) <= 0.5:
                    continue
                if i == 0:
                    starts.append(j)
                else:
                    succ[i] = j
            for j in starts:
                route = [j]
                node = succ.get(j, 0)
                guard = n + 1
                while node != 0 and guard > 0:
                    route.append(node)
                    node = succ.get(node, 0)
                    guard -= 1
                if guard <= 0:
                    raise EvaluationMismatchError(f"strong MILP solution has a cycle through {route}")
                result.append(route)
        return Solution(result)

    return routes


def _start_encoder(
    data: ProblemData, m: pyo.ConcreteModel, net: _Network, opts: StrongOptions, terms: _Terms | None = None
) -> Callable[[Solution], Mapping[Any, float]]:
    """Encode a feasible plan as a MIP start (empty when it uses an eliminated arc or finds no vehicle).

    With an objective other than the seed's, each route leaves at its best departure
    (:func:`rccvrptw.evaluate.best_departure`, when departures are modelled) and the nominal
    starts, last starts and departures are written too.
    """
    q = net.tab.demand

    def start(solution: Solution) -> Mapping[Any, float]:
        values = _zero_start(m, net, opts)
        if terms is not None:
            for name in ("departure", "last_start"):
                component = m.component(name)
                for key in component if component is not None else ():
                    values[component[key]] = 0.0
        plan = [list(r) for r in solution.routes if len(r)]
        vehicles = assign_vehicles(data, [float(sum(q[c] for c in r)) for r in plan])
        for route, k in zip(plan, vehicles):
            if k < 0:
                return {}
            t = net.capacities.index(float(data.capacity[k]))
            if terms is None:
                if not _write_route(values, m, net, opts, t, route):
                    return {}
                continue
            departure = best_departure(data, route) if terms.departures else 0.0
            if not _write_route(values, m, net, opts, t, route, departure):
                return {}
            _write_terms(values, data, m, terms, route, departure)
        return values

    return start


def _write_terms(
    values: Any, data: ProblemData, m: pyo.ConcreteModel, terms: _Terms, route: list[int], departure: float
) -> None:
    """Write one route's departure, nominal starts and last nominal start into ``values``."""
    if terms.departures:
        values[m.departure[route[0]]] = float(departure)
    if not terms.ends:
        return
    nominal = schedule_route(tables(data, "evaluate"), route, departure=departure).start[:, 0]
    if terms.own_nominal:
        for c, sn in zip(route, nominal):
            values[m.nominal_start[c]] = float(sn)
    for c in route:
        if c in m.last_start:
            values[m.last_start[c]] = float(nominal[-1]) if c == route[-1] else 0.0


def _zero_start(m: pyo.ConcreteModel, net: _Network, opts: StrongOptions) -> Any:
    """A start with every arc, flow, position and time-flow variable at 0 (keyed by component identity)."""
    # Pyomo variables are not hashable: key the start by component identity.
    values: Any = ComponentMap()
    for xa in net.xarcs:
        values[m.x[xa]] = 0.0
    for ca in net.customer_arcs:
        values[m.g[ca]] = 0.0
        if not net.equal_demands:
            values[m.f[ca]] = 0.0
    if opts.positions:
        for key in m.z:
            values[m.z[key]] = 0.0
    if opts.time_flow:
        for key in m.y:
            values[m.y[key]] = 0.0
    return values


def _write_route(
    values: Any,
    m: pyo.ConcreteModel,
    net: _Network,
    opts: StrongOptions,
    t: int,
    route: list[int],
    departure: float = 0.0,
) -> bool:
    """Write one route driven by a vehicle of type ``t``, leaving at ``departure``, into ``values``.

    ``False`` if it uses an eliminated arc.
    """
    q, top = net.tab.demand, net.tab.top
    times = schedule_route(net.tab, route, departure=departure).start  # one column per layer of the model
    remaining = len(route)
    load = float(sum(q[c] for c in route))
    for pos, (i, j) in enumerate(itertools.pairwise([0, *route, 0])):
        if (t, i, j) not in net.xarc_set:
            log.info("MIP start uses an eliminated arc %s -> %s; start not used", i, j)
            return False
        values[m.x[t, i, j]] = 1.0
        if j != 0:
            values[m.g[i, j]] = float(remaining)
            if opts.positions:
                values[m.z[i, j, remaining]] = 1.0
            if not net.equal_demands:
                values[m.f[i, j]] = load
            remaining -= 1
            load -= float(q[j])
        if opts.time_flow and i != 0:
            values[m.y[i, j]] = float(times[pos - 1, top])
    for c, row in zip(route, times):
        for g in net.layers:
            values[m.l[c, g]] = float(row[g])
    return True


def _variant(data: ProblemData, name: str, options: StrongOptions) -> BuiltModel:
    built = build_strong_model(data, options)
    return BuiltModel(model=built.model, routes=built.routes, start=built.start, name=name, size=built.size)


def build_strong_bigm_model(data: ProblemData) -> BuiltModel:
    """The strong model without the time flow, big-M propagation only (``formulation="strong-bigm"``)."""
    return _variant(data, "strong-bigm", StrongOptions(time_flow=False))


def build_strong_position_model(data: ProblemData) -> BuiltModel:
    """The strong model plus position-from-the-end flows (``formulation="strong-pos"``)."""
    return _variant(data, "strong-pos", StrongOptions(positions=True))


def build_strong_plain_model(data: ProblemData) -> BuiltModel:
    """Vehicle types, count flow and per-arc big-M only (``formulation="strong-plain"``), for ablation."""
    return _variant(data, "strong-plain", StrongOptions(latency_flow=False, tighten=False, time_flow=False))
