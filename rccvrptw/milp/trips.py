r"""The multi-trip formulation (``formulation="trips"``): tours of several trips, vehicles starting mid-shift.

A three-index model over **trip slots** ``s = (v, t)``: vehicle ``v``'s trip ``t = 0..T−1``
(``T = max_trips``). Slots rather than depot copies as reload nodes: a trip's departure, its
capacity, its origin (the depot, or the free start position of an away vehicle with parcels on
board) and whether its return is driven are all properties of one ``(v, t)`` pair, so each is a
row on that slot's own variables; a reload node would have to carry the same information on
its arcs, with a chain of copies per vehicle and the same number of binaries. The model:

* ``x[s,i,j]`` binary, ``i`` the slot's origin ``0`` or a customer, ``j`` a customer or the
  return ``0``; ``u[s]`` binary, the slot is used. Every customer is served once; a used slot
  leaves its origin once and returns once; flow is conserved per slot. Empty trips only at the
  end (``u[v,t+1] ≤ u[v,t]``) and vehicles that are alike in everything ordered by their number
  of trips (symmetry breaking).
* A slot may only visit the customers it can: the onboard customers of vehicle ``v`` only in
  its trip 0 (which forces them there), nothing else in trip 0 of a vehicle away from the
  depot with parcels on board (it serves exactly them), no customer above the vehicle's
  capacity; arcs that miss a window even from the earliest start are dropped.
* Capacity per trip ``Σ q_j x[s,i,j] ≤ c_v u[s]``; subtours are eliminated by the
  customers-still-to-serve flow ``g`` of the strong model (on arcs summed over slots, which is
  enough because every customer is in one slot), which also gives the latency bound
  ``Σ_j l[j,0] ≥ Σ_(i,j) (srv_i + d_ij) g_ij`` over arcs between customers.
* Worst-case service starts ``l[j,γ]`` on the layers of the schedule algebra's worst view
  (:func:`rccvrptw.schedule.tables`, ``view="worst"``: one layer on ``d̄`` or ``d̄ + ε`` for
  nominal and box data, ``Γ + 1`` layers for a budget, with the recursion
  ``l(j,γ) ≥ l(i,γ) + srv_i + base_ij``, ``l(j,γ) ≥ l(i,γ−1) + srv_i + deviated_ij``; each trip
  has its own budget, since it restarts from its departure on every layer), per-arc big-M.
* Departures ``D[s]``: trip 0 leaves at the constant :meth:`rccvrptw.schedule.Fleet.first_departure`
  (from the free position with its own rows ``Fleet.start_base`` /
  ``start_deviated`` and no depot service, or from the depot); trip ``t+1`` leaves at the
  worst-case return ``R[v,t]`` of trip ``t`` plus the reload time,
  ``D[v,t+1] ≥ R[v,t] + reload_v`` when used, ``D = 0`` when not. ``R[s]`` is at least the
  return of the slot's last customer on the top layer (``l[i,G] + srv_i + base_i0``, and
  ``l[i,G−1] + srv_i + deviated_i0`` for a budget) and at most the vehicle's horizon
  (:meth:`rccvrptw.problem.ProblemData.vehicle_horizon`) when another trip follows, or always
  with ``return_to_depot``.

**Objective** (every term of :mod:`rccvrptw.objective`, as the evaluator computes it): latency
``Σ_j priority_j l[j,G]``; distance the nominal arcs driven (the first arc from a free start on
its own nominal row), the return of a trip followed by another through ``rd[s] ≥ Σ_i d̄_i0
x[s,i,0] − M (1 − u[v,t+1])``, every return with ``return_to_depot``; idle time and duration by
the telescoping sums of the strong model per trip, ``z[s] − D[s] − …`` with ``z[s]`` the trip's
last nominal start (the nominal starts are layer 0 of ``l`` for nominal data and a budget,
variables ``sn`` of their own on ``d̄`` for a box), and the cut that every trip waits at least 0
(the telescoped expression is exact at integer points only). A trip also takes at least its
driving and service, ``R[s] ≥ D[s] + Σ (srv_i + d_ij) x[s,i,j]`` (a cut). Term limits are rows
on the same expressions.

**Exactness.** For fixed arcs every time variable is only bounded from below, and the true
schedule (the earliest one) is feasible and below every feasible point; latency, distance and
feasibility only grow with the times, so at an optimum the model's latency and distance are
the evaluator's. Idle time and duration *fall* as a trip leaves later, so with several trips a
model free to raise ``R`` (hence the next departure) would buy idle time the semantics do not
allow: then (idle time or duration weighted or limited, ``T > 1``) the schedule is pinned to
its true value by the upper half of every ``max`` of the recursion — binaries
``w[j,γ,k]`` choose which of the ready time, the arrival on layer ``γ`` or the deviated arrival
from layer ``γ − 1`` makes the start (``l ≤`` the chosen one), ``wr[s,k]`` which makes a budget
trip's return, and ``D[v,t+1] ≤ R[v,t] + reload_v`` — so the departures are exactly the
promised times. With the last nominal starts only bounded from below and weighted positively,
every term is then the evaluator's at an optimum, and every limit row holds exactly when it
holds for the true schedule.

Delayed departures (which only single-wave data allows) are refused: use ``formulation="strong"``.
Big-M rows leak ``M ×`` HiGHS's integrality tolerance, so the runner solves this formulation with
``mip_feasibility_tolerance`` at 1e-10 (``rccvrptw.milp.run``).
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.common.collections import ComponentMap

from rccvrptw.errors import EvaluationMismatchError, InputError
from rccvrptw.evaluate import Solution, assign_vehicles
from rccvrptw.milp.base import BuiltModel, model_size
from rccvrptw.objective import TERMS
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import Fleet, Tables, TripTimes, fleet, schedule_tour, tables, within

__all__ = ["build_trips_model", "trips_supports"]

log = logging.getLogger(__name__)

_Slot = tuple[int, int]
_XArc = tuple[int, int, int, int]  # (vehicle, trip, i, j)
_Arc = tuple[int, int]

#: Which value makes a service start (the binaries of the exact schedule).
_WAIT, _BASE, _DEV = 0, 1, 2


def trips_supports(data: ProblemData) -> str | None:
    """Why the trips formulation cannot represent ``data`` (``None``: it can).

    Every uncertainty set, fleet, trip limit, start, objective term and term limit is modelled;
    delayed departures (allowed by single-wave data only) are not.
    """
    if data.objective.delayed_departure:
        return (
            "formulation 'trips' schedules every trip from its fixed departure, not delayed departures "
            "(objective.delayed_departure=True); use formulation='strong'"
        )
    return None


@dataclass(frozen=True)
class _SlotData:
    """One trip slot ``(v, t)``: what it may visit and how it leaves.

    Attributes
    ----------
    customers
        Customers the slot may serve.
    from_depot
        The trip leaves the depot (not a free start position).
    capacity, most
        The vehicle's capacity and the most customers a trip of it can carry.
    departure
        The constant departure of trip 0, ``None`` for a later trip (a variable).
    depart_high
        Upper bound of the departure.
    lead, nominal_lead, first_distance
        Per customer ``j``: time from the departure to the start of service at ``j`` per layer
        (without waiting), its nominal value, and the nominal travel time of the first arc.
    horizon
        The vehicle's latest return to the depot.
    """

    customers: tuple[int, ...]
    from_depot: bool
    capacity: float
    most: int
    departure: float | None
    depart_high: float
    lead: dict[int, list[float]]
    nominal_lead: dict[int, float]
    first_distance: dict[int, float]
    horizon: float


@dataclass(frozen=True)
class _TripNetwork:
    """Index sets and constants of the trips model.

    Attributes
    ----------
    tab, fl
        The worst view of the schedule algebra and its per-vehicle tables.
    customers, layers, slots
        Customers ``1..n``, layers ``γ = 0..G``, slots ``(v, t)``.
    slot
        Per slot, its :class:`_SlotData`.
    xarcs, xarc_set
        Binary arcs ``(v, t, i, j)`` (list and set).
    arcs_of
        The binary arcs of each slot.
    arcs
        Arcs ``(i, j)`` into customers (``i = 0``: some slot's first arc), summed over slots.
    slots_on
        Slots of each arc ``(i, j)`` (returns included).
    returning
        Slots whose return time is a variable ``R``: a later trip may follow, or the return is
        constrained (``return_to_depot``).
    return_high
        Upper bound of every ``R``.
    exact
        The schedule is pinned to its true value (idle time or duration counts and ``T > 1``).
    own_nominal, ends, distance
        Nominal starts of their own (a box), last nominal starts needed (idle time, duration),
        return distances of trips followed by another needed (distance, duration).
    identical
        Pairs of consecutive vehicles that are alike in everything (symmetry breaking).
    """

    tab: Tables
    fl: Fleet
    customers: list[int]
    layers: list[int]
    slots: list[_Slot]
    slot: dict[_Slot, _SlotData]
    xarcs: list[_XArc]
    xarc_set: frozenset[_XArc]
    arcs_of: dict[_Slot, list[_XArc]]
    arcs: list[_Arc]
    slots_on: dict[_Arc, list[_Slot]]
    returning: list[_Slot]
    return_high: float
    exact: bool
    own_nominal: bool
    ends: bool
    distance: bool
    identical: list[tuple[int, int]]

    @property
    def top(self) -> int:
        """The worst-case layer ``G``."""
        return self.tab.top

    @property
    def trips(self) -> int:
        """``T``: trip slots per vehicle."""
        return self.fl.max_trips


def build_trips_model(data: ProblemData) -> BuiltModel:
    """Build the multi-trip MILP of ``data`` (any uncertainty set, trips, starts, objective and limits).

    Raises
    ------
    InputError
        For delayed departures (:func:`trips_supports`).
    """
    reason = trips_supports(data)
    if reason is not None:
        raise InputError(reason)
    net = _network(data)
    m = pyo.ConcreteModel(name=f"trips[{data.name}]")
    _add_variables(m, net)
    _add_routing(m, net)
    _add_count_flow(m, net)
    _add_schedule(m, net)
    _add_trip_times(m, net)
    _add_departures(m, net)
    if net.exact:
        _add_exact_schedule(m, net)
    if net.ends:
        _add_nominal_ends(m, data, net)
    if net.distance:
        _add_return_distances(m, data, net)
    _add_objective(m, data, net)
    size = model_size(m, arcs=len(net.xarcs), vehicle_types=None, latency_layers=len(net.layers))
    return BuiltModel(
        model=m, routes=_route_reader(m, data, net), start=_start_encoder(data, m, net), name="trips", size=size
    )


# ---------------------------------------------------------------------- the network


def _most_customers(demands: list[float], capacity: float) -> int:
    """Most customers a trip of ``capacity`` can carry (smallest demands first), at least 1."""
    total, count = 0.0, 0
    for q in sorted(demands):
        if not within(total + q, capacity):
            break
        total += q
        count += 1
    return max(1, count)


def _slot_data(data: ProblemData, tab: Tables, fl: Fleet, v: int, t: int) -> _SlotData:
    """What slot ``(v, t)`` may visit, when it leaves and its first legs."""
    q, s0 = tab.demand, float(tab.service[0])
    cap = float(data.capacity[v])
    origin = fl.origin(v, t)
    onboard = fl.onboard
    if origin is not None:
        allowed = [j for j in data.customers if onboard[j] == v]
    else:
        allowed = [j for j in data.customers if onboard[j] == -1 or (onboard[j] == v and t == 0)]
    allowed = [j for j in allowed if within(float(q[j]), cap)]
    horizon = float(fl.horizon[v])
    reload = float(fl.reload[v])
    first = fl.first_departure(v)
    departure = first if t == 0 else None
    earliest = first if t == 0 else first + reload
    nominal = np.asarray(data.travel_time, dtype=np.float64)
    layers = range(tab.layers + 1)
    if origin is not None:
        row = data.starts[v].travel_time
        assert row is not None
        lead = {j: [float((fl.start_base if g == 0 else fl.start_deviated)[v, j]) for g in layers] for j in allowed}
        nominal_lead = {j: float(row[j]) for j in allowed}
        first_distance = dict(nominal_lead)
    else:
        lead = {j: [s0 + float((tab.base if g == 0 else tab.deviated)[0, j]) for g in layers] for j in allowed}
        nominal_lead = {j: s0 + float(nominal[0, j]) for j in allowed}
        first_distance = {j: float(nominal[0, j]) for j in allowed}
    reachable = tuple(j for j in allowed if within(earliest + lead[j][-1], float(tab.due[j])))
    return _SlotData(
        customers=reachable,
        from_depot=origin is None,
        capacity=cap,
        most=_most_customers([float(q[j]) for j in allowed], cap),
        departure=departure,
        depart_high=max(earliest, horizon + reload),
        lead={j: lead[j] for j in reachable},
        nominal_lead={j: nominal_lead[j] for j in reachable},
        first_distance={j: first_distance[j] for j in reachable},
        horizon=horizon,
    )


def _network(data: ProblemData) -> _TripNetwork:
    """Slots, the arcs each may use and the worst view's constants."""
    tab = tables(data, "worst")
    fl = fleet(data, "worst")
    q, ready, due, s, base = tab.demand, tab.ready, tab.due, tab.service, tab.base
    trips = fl.max_trips
    slots = [(v, t) for v in range(data.num_vehicles) for t in range(trips)]
    slot = {(v, t): _slot_data(data, tab, fl, v, t) for (v, t) in slots}
    xarcs: list[_XArc] = []
    for v, t in slots:
        sd = slot[(v, t)]
        inside = sd.customers
        xarcs += [(v, t, 0, j) for j in inside]
        for i, j in itertools.permutations(inside, 2):
            if within(float(ready[i] + s[i] + base[i, j]), float(due[j])) and within(float(q[i] + q[j]), sd.capacity):
                xarcs.append((v, t, i, j))
        for i in inside:
            if not tab.return_to_depot or within(float(ready[i] + s[i] + base[i, 0]), sd.horizon):
                xarcs.append((v, t, i, 0))
    slots_on: dict[_Arc, list[_Slot]] = {}
    arcs_of: dict[_Slot, list[_XArc]] = {key: [] for key in slots}
    for v, t, i, j in xarcs:
        slots_on.setdefault((i, j), []).append((v, t))
        arcs_of[(v, t)].append((v, t, i, j))
    returning = [(v, t) for (v, t) in slots if tab.return_to_depot or t < trips - 1]
    w = data.objective
    ends = any(w.weights[name] > 0 or name in w.limits for name in ("idle", "duration"))
    distance = (
        not tab.return_to_depot
        and trips > 1
        and any(w.weights[name] > 0 or name in w.limits for name in ("distance", "duration"))
    )
    back = np.maximum(base[:, 0], tab.deviated[:, 0])
    return_high = max([0.0, *(float(due[i] + s[i] + back[i]) for i in data.customers)])
    return _TripNetwork(
        tab=tab,
        fl=fl,
        customers=list(data.customers),
        layers=list(range(tab.layers + 1)),
        slots=slots,
        slot=slot,
        xarcs=xarcs,
        xarc_set=frozenset(xarcs),
        arcs_of=arcs_of,
        arcs=sorted(a for a in slots_on if a[1] != 0),
        slots_on=slots_on,
        returning=returning,
        return_high=return_high,
        exact=ends and trips > 1,
        own_nominal=ends and not data.is_nominal and data.budget is None,
        ends=ends,
        distance=distance,
        identical=_identical_pairs(data),
    )


def _identical_pairs(data: ProblemData) -> list[tuple[int, int]]:
    """Consecutive vehicles alike in capacity, start, reload time and shift end (nothing on board)."""

    def key(v: int) -> tuple[object, ...]:
        st = data.starts[v]
        return (float(data.capacity[v]), st.key(), float(data.reload_time[v]), float(data.shift_end[v]))

    return [
        (v, v + 1)
        for v in range(data.num_vehicles - 1)
        if key(v) == key(v + 1) and not data.starts[v].onboard and not data.starts[v + 1].onboard
    ]


# ---------------------------------------------------------------------- the model


def _x_sum(m: pyo.ConcreteModel, net: _TripNetwork, i: int, j: int) -> Any:
    """``X_ij = Σ_s x[s,i,j]``: whether some trip drives ``i → j``."""
    return sum(m.x[v, t, i, j] for (v, t) in net.slots_on.get((i, j), []))


def _departure(m: pyo.ConcreteModel, net: _TripNetwork, v: int, t: int) -> Any:
    """The departure of slot ``(v, t)`` (``D[s]``; trip 0: its constant times ``u[s]``)."""
    dep = net.slot[(v, t)].departure
    return dep * m.u[v, t] if dep is not None else m.D[v, t]


def _add_variables(m: pyo.ConcreteModel, net: _TripNetwork) -> None:
    """Arcs ``x``, used slots ``u``, the count flow ``g``, starts ``l``, departures ``D``, returns ``R``."""
    tab = net.tab
    m.x = pyo.Var(net.xarcs, domain=pyo.Binary)
    m.u = pyo.Var(net.slots, domain=pyo.Binary)
    longest = max(sd.most for sd in net.slot.values())
    m.g = pyo.Var(net.arcs, bounds=(0, longest))
    m.l = pyo.Var(net.customers, net.layers, bounds=lambda _m, j, g: (float(tab.ready[j]), float(tab.due[j])))
    later = [(v, t) for (v, t) in net.slots if t > 0]
    m.D = pyo.Var(later, bounds=lambda _m, v, t: (0.0, net.slot[(v, t)].depart_high))
    m.R = pyo.Var(net.returning, bounds=(0.0, net.return_high))


def _add_routing(m: pyo.ConcreteModel, net: _TripNetwork) -> None:
    """Serve once, leave and return once per used slot, conservation, capacity, symmetry breaking."""
    q = net.tab.demand
    by_slot = net.arcs_of
    due = net.tab.due

    def serve(_m: Any, j: int) -> Any:
        into = [m.x[a] for a in net.xarcs if a[3] == j]
        if not into:  # no trip can reach j in time: the model is infeasible, as the instance
            return m.l[j, 0] >= float(due[j]) + 1.0
        return sum(into) == 1

    m.serve = pyo.Constraint(net.customers, rule=serve)
    m.leave = pyo.Constraint(
        net.slots, rule=lambda _m, v, t: sum(m.x[a] for a in by_slot[(v, t)] if a[2] == 0) == m.u[v, t]
    )
    m.back = pyo.Constraint(
        net.slots, rule=lambda _m, v, t: sum(m.x[a] for a in by_slot[(v, t)] if a[3] == 0) == m.u[v, t]
    )

    def conserve(_m: Any, v: int, t: int, h: int) -> Any:
        if h not in net.slot[(v, t)].customers:
            return pyo.Constraint.Skip
        arcs = by_slot[(v, t)]
        return sum(m.x[a] for a in arcs if a[3] == h) == sum(m.x[a] for a in arcs if a[2] == h)

    m.conserve = pyo.Constraint(net.slots, net.customers, rule=conserve)
    m.capacity = pyo.Constraint(
        net.slots,
        rule=lambda _m, v, t: (
            sum(float(q[a[3]]) * m.x[a] for a in by_slot[(v, t)] if a[3] != 0) <= net.slot[(v, t)].capacity * m.u[v, t]
        ),
    )
    later = [(v, t) for (v, t) in net.slots if t > 0]
    m.in_order = pyo.Constraint(later, rule=lambda _m, v, t: m.u[v, t] <= m.u[v, t - 1])
    trips = range(net.trips)
    m.alike = pyo.Constraint(
        net.identical, rule=lambda _m, v, w: sum(m.u[v, t] for t in trips) >= sum(m.u[w, t] for t in trips)
    )


def _add_count_flow(m: pyo.ConcreteModel, net: _TripNetwork) -> None:
    """Customers still to serve: ``−1`` at every customer, ``X ≤ g ≤ (N − [i≠0]) x``, and its latency bound."""
    into: dict[int, list[_Arc]] = {j: [] for j in net.customers}
    out_of: dict[int, list[_Arc]] = {j: [] for j in net.customers}
    for i, j in net.arcs:
        into[j].append((i, j))
        if i != 0:
            out_of[i].append((i, j))
    m.gflow = pyo.Constraint(
        [h for h in net.customers if into[h]],  # a customer no trip reaches makes ``serve`` infeasible
        rule=lambda _m, h: sum(m.g[a] for a in into[h]) - sum(m.g[a] for a in out_of[h]) == 1,
    )
    m.glow = pyo.Constraint(net.arcs, rule=lambda _m, i, j: m.g[i, j] >= _x_sum(m, net, i, j))
    m.gup = pyo.Constraint(
        net.arcs,
        rule=lambda _m, i, j: (
            m.g[i, j]
            <= sum((net.slot[(v, t)].most - (1 if i else 0)) * m.x[v, t, i, j] for (v, t) in net.slots_on[(i, j)])
        ),
    )
    s, base = net.tab.service, net.tab.base
    inner = [(i, j) for (i, j) in net.arcs if i != 0]
    if inner:
        m.latency_bound = pyo.Constraint(
            expr=sum(m.l[j, 0] for j in net.customers) >= sum(float(s[i] + base[i, j]) * m.g[i, j] for (i, j) in inner)
        )


def _lower_m(net: _TripNetwork, i: int, j: int, travel: np.ndarray) -> float:
    """``max(0, u_i + srv_i + d_ij − r_j)``: how far ``l_j ≥ l_i + srv_i + d_ij`` must be relaxed."""
    tab = net.tab
    return max(0.0, float(tab.due[i] + tab.service[i] + travel[i, j]) - float(tab.ready[j]))


def _add_schedule(m: pyo.ConcreteModel, net: _TripNetwork) -> None:
    """The recursion's lower half on every layer: first arcs from each slot's departure, arcs between customers."""
    tab = net.tab
    base, dev, s, ready = tab.base, tab.deviated, tab.service, tab.ready
    inner = [(i, j) for (i, j) in net.arcs if i != 0]

    def prop(_m: Any, i: int, j: int, g: int) -> Any:
        bm = _lower_m(net, i, j, base)
        if bm <= 0.0:
            return pyo.Constraint.Skip
        return m.l[j, g] >= m.l[i, g] + float(s[i] + base[i, j]) - bm * (1 - _x_sum(m, net, i, j))

    m.prop = pyo.Constraint(inner, net.layers, rule=prop)
    if net.tab.layers:

        def deviate(_m: Any, i: int, j: int, g: int) -> Any:
            bm = _lower_m(net, i, j, dev)
            if bm <= 0.0:
                return pyo.Constraint.Skip
            return m.l[j, g] >= m.l[i, g - 1] + float(s[i] + dev[i, j]) - bm * (1 - _x_sum(m, net, i, j))

        m.dev = pyo.Constraint(inner, net.layers[1:], rule=deviate)
        m.mono = pyo.Constraint(net.customers, net.layers[1:], rule=lambda _m, j, g: m.l[j, g] >= m.l[j, g - 1])
    firsts = [(v, t, j, g) for (v, t, i, j) in net.xarcs if i == 0 for g in net.layers]

    def first(_m: Any, v: int, t: int, j: int, g: int) -> Any:
        sd = net.slot[(v, t)]
        lead = sd.lead[j][g]
        if sd.departure is not None:
            if sd.departure + lead <= ready[j]:
                return pyo.Constraint.Skip
            return m.l[j, g] >= (sd.departure + lead) * m.x[v, t, 0, j]
        bm = max(0.0, sd.depart_high + lead - float(ready[j]))
        return m.l[j, g] >= m.D[v, t] + lead - bm * (1 - m.x[v, t, 0, j])

    m.first = pyo.Constraint(firsts, rule=first)
    returns = [(v, t, i) for (v, t, i, j) in net.xarcs if j == 0 and (v, t) in m.R]

    def ret_on(travel: np.ndarray, below: int) -> Callable[..., Any]:
        def ret(_m: Any, v: int, t: int, i: int) -> Any:
            bm = float(tab.due[i] + s[i] + travel[i, 0])
            return m.R[v, t] >= m.l[i, net.top - below] + float(s[i] + travel[i, 0]) - bm * (1 - m.x[v, t, i, 0])

        return ret

    m.ret = pyo.Constraint(returns, rule=ret_on(base, 0))
    if net.tab.layers:
        m.ret_dev = pyo.Constraint(returns, rule=ret_on(dev, 1))

    def in_time(_m: Any, v: int, t: int) -> Any:
        sd = net.slot[(v, t)]
        bm = net.return_high - sd.horizon
        if bm <= 0.0:
            return pyo.Constraint.Skip
        gate = m.u[v, t] if tab.return_to_depot else m.u[v, t + 1]
        return m.R[v, t] <= sd.horizon + bm * (1 - gate)

    m.in_time = pyo.Constraint(net.returning, rule=in_time)


def _add_trip_times(m: pyo.ConcreteModel, net: _TripNetwork) -> None:
    """``R[s] ≥ D[s] + Σ (srv_i + d_ij) x[s,i,j]``: a trip takes at least its driving and service (a cut)."""
    tab = net.tab
    s, base = tab.service, tab.base

    def cost(a: _XArc) -> float:
        v, t, i, j = a
        if i == 0:
            return net.slot[(v, t)].lead[j][0]
        return float(s[i] + base[i, j])

    m.trip_time = pyo.Constraint(
        net.returning,
        rule=lambda _m, v, t: (
            m.R[v, t] >= _departure(m, net, v, t) + sum(cost(a) * m.x[a] for a in net.arcs_of[(v, t)])
        ),
    )


def _add_departures(m: pyo.ConcreteModel, net: _TripNetwork) -> None:
    """``D[v,t] = R[v,t−1] + reload_v`` for a used trip ``t ≥ 1``, 0 unused.

    ``≥`` always; ``≤`` only in the exact schedule (elsewhere a later departure never pays).
    """
    fl = net.fl
    later = [(v, t) for (v, t) in net.slots if t > 0]
    m.depart_used = pyo.Constraint(later, rule=lambda _m, v, t: m.D[v, t] <= net.slot[(v, t)].depart_high * m.u[v, t])

    def after(_m: Any, v: int, t: int) -> Any:
        reload = float(fl.reload[v])
        return m.D[v, t] >= m.R[v, t - 1] + reload - (net.return_high + reload) * (1 - m.u[v, t])

    m.depart_after = pyo.Constraint(later, rule=after)
    if net.exact:
        m.depart_at = pyo.Constraint(later, rule=lambda _m, v, t: m.D[v, t] <= m.R[v, t - 1] + float(fl.reload[v]))


def _add_exact_schedule(m: pyo.ConcreteModel, net: _TripNetwork) -> None:
    """The recursion's upper half: every start is the ready time, the arrival or the deviated arrival it chose.

    ``w[j,γ,k]`` picks the value of ``max`` that makes ``l[j,γ]`` (one each), and
    ``l[j,γ] ≤ that value + M (2 − X − w)`` per arc; ``wr[s,k]`` does the same for the return of a
    budget trip that another may follow (one layer: its one candidate).
    """
    tab = net.tab
    base, dev, s, ready, due = tab.base, tab.deviated, tab.service, tab.ready, tab.due
    keys = [(j, g, k) for j in net.customers for g in net.layers for k in (_WAIT, _BASE, _DEV) if k != _DEV or g > 0]
    m.w = pyo.Var(keys, domain=pyo.Binary)
    m.pick = pyo.Constraint(
        net.customers,
        net.layers,
        rule=lambda _m, j, g: sum(m.w[j, g, k] for k in (_WAIT, _BASE, _DEV) if k != _DEV or g > 0) == 1,
    )
    m.at_ready = pyo.Constraint(
        net.customers,
        net.layers,
        rule=lambda _m, j, g: m.l[j, g] <= float(ready[j]) + float(due[j] - ready[j]) * (1 - m.w[j, g, _WAIT]),
    )
    kinds = [(g, k) for g in net.layers for k in (_BASE, _DEV) if k != _DEV or g > 0]
    inner = [(i, j, g, k) for (i, j) in net.arcs if i != 0 for (g, k) in kinds]

    def from_customer(_m: Any, i: int, j: int, g: int, k: int) -> Any:
        travel = base if k == _BASE else dev
        below = 0 if k == _BASE else 1
        c = float(s[i] + travel[i, j])
        bm = max(0.0, float(due[j] - ready[i]) - c)
        return m.l[j, g] <= m.l[i, g - below] + c + bm * (2 - _x_sum(m, net, i, j) - m.w[j, g, k])

    m.at_arrival = pyo.Constraint(inner, rule=from_customer)
    firsts = [(v, t, j, g, k) for (v, t, i, j) in net.xarcs if i == 0 for (g, k) in kinds]

    def from_origin(_m: Any, v: int, t: int, j: int, g: int, k: int) -> Any:
        sd = net.slot[(v, t)]
        lead = sd.lead[j][0] if k == _BASE else sd.lead[j][g]
        low = sd.departure if sd.departure is not None else 0.0
        bm = max(0.0, float(due[j]) - low - lead)
        dep = sd.departure if sd.departure is not None else m.D[v, t]
        return m.l[j, g] <= dep + lead + bm * (2 - m.x[v, t, 0, j] - m.w[j, g, k])

    m.at_first = pyo.Constraint(firsts, rule=from_origin)
    decide = [(v, t) for (v, t) in net.returning if t < net.trips - 1]
    returns = [(v, t, i) for (v, t, i, j) in net.xarcs if j == 0 and (v, t) in decide]
    if net.tab.layers:
        m.wr = pyo.Var(decide, [_BASE, _DEV], domain=pyo.Binary)
        m.pick_return = pyo.Constraint(decide, rule=lambda _m, v, t: m.wr[v, t, _BASE] + m.wr[v, t, _DEV] == 1)

    def returned(_m: Any, v: int, t: int, i: int, k: int) -> Any:
        travel = base if k == _BASE else dev
        below = 0 if k == _BASE else 1
        c = float(s[i] + travel[i, 0])
        bm = max(0.0, net.return_high - float(ready[i]) - c)
        if not net.tab.layers:
            return m.R[v, t] <= m.l[i, net.top] + c + bm * (1 - m.x[v, t, i, 0])
        return m.R[v, t] <= m.l[i, net.top - below] + c + bm * (2 - m.x[v, t, i, 0] - m.wr[v, t, k])

    which = [_BASE, _DEV] if net.tab.layers else [_BASE]
    m.at_return = pyo.Constraint([(v, t, i, k) for (v, t, i) in returns for k in which], rule=returned)


def _nominal_start(m: pyo.ConcreteModel, net: _TripNetwork, j: int) -> Any:
    """Customer ``j``'s nominal service start (``sn[j]`` for a box, layer 0 of ``l`` otherwise)."""
    return m.sn[j] if net.own_nominal else m.l[j, 0]


def _add_nominal_ends(m: pyo.ConcreteModel, data: ProblemData, net: _TripNetwork) -> None:
    """A box's nominal starts ``sn`` (their own recursion on ``d̄``) and each trip's last nominal start ``z[s]``.

    ``z[s] ≥ sn_j − u_j (1 − x[s,j,0])``, ``z[s] ≥ Σ_j r_j x[s,j,0]``: ``z[s]`` is the last nominal
    start of trip ``s`` (0 unused) at an optimum. Every trip's idle time is at least 0 (a cut: the
    telescoped expression is exact at integer points only).
    """
    tab = net.tab
    s, ready, due = tab.service, tab.ready, tab.due
    d = np.asarray(data.travel_time, dtype=np.float64)
    if net.own_nominal:
        m.sn = pyo.Var(net.customers, bounds=lambda _m, j: (float(ready[j]), float(due[j])))
        inner = [(i, j) for (i, j) in net.arcs if i != 0]

        def nominal(_m: Any, i: int, j: int) -> Any:
            bm = max(0.0, float(due[i] + s[i] + d[i, j] - ready[j]))
            if bm <= 0.0:
                return pyo.Constraint.Skip
            return m.sn[j] >= m.sn[i] + float(s[i] + d[i, j]) - bm * (1 - _x_sum(m, net, i, j))

        m.nominal_prop = pyo.Constraint(inner, rule=nominal)
        firsts = [(v, t, j) for (v, t, i, j) in net.xarcs if i == 0]

        def first(_m: Any, v: int, t: int, j: int) -> Any:
            sd = net.slot[(v, t)]
            lead = sd.nominal_lead[j]
            if sd.departure is not None:
                if sd.departure + lead <= ready[j]:
                    return pyo.Constraint.Skip
                return m.sn[j] >= (sd.departure + lead) * m.x[v, t, 0, j]
            bm = max(0.0, sd.depart_high + lead - float(ready[j]))
            return m.sn[j] >= m.D[v, t] + lead - bm * (1 - m.x[v, t, 0, j])

        m.nominal_first = pyo.Constraint(firsts, rule=first)
    returns = [(v, t, i) for (v, t, i, j) in net.xarcs if j == 0]
    high = {key: max([0.0, *(float(due[i]) for (_, _, i, j) in arcs if j == 0)]) for key, arcs in net.arcs_of.items()}
    m.last_start = pyo.Var(net.slots, bounds=lambda _m, v, t: (0.0, high[(v, t)]))
    m.last_low = pyo.Constraint(
        returns,
        rule=lambda _m, v, t, j: (
            m.last_start[v, t] >= _nominal_start(m, net, j) - float(due[j]) * (1 - m.x[v, t, j, 0])
        ),
    )
    m.last_ready = pyo.Constraint(
        net.slots,
        rule=lambda _m, v, t: (
            m.last_start[v, t] >= sum(float(ready[a[2]]) * m.x[a] for a in net.arcs_of[(v, t)] if a[3] == 0)
        ),
    )
    # every trip waits at least 0 (its idle time's expression is exact only at integer points)
    m.idle_low = pyo.Constraint(net.slots, rule=lambda _m, v, t: _trip_terms(m, data, net, v, t)["idle"] >= 0)


def _add_return_distances(m: pyo.ConcreteModel, data: ProblemData, net: _TripNetwork) -> None:
    """``rd[v,t] ≥ Σ_i d̄_i0 x[v,t,i,0] − M (1 − u[v,t+1])``: the return of a trip followed by another is driven."""
    d = data.travel_time
    followed = [(v, t) for (v, t) in net.slots if t < net.trips - 1]
    back = {
        (v, t): [(i, float(d[i, 0])) for (vv, tt, i, j) in net.xarcs if (vv, tt) == (v, t) and j == 0]
        for (v, t) in followed
    }
    high = {key: max([0.0, *(c for _, c in legs)]) for key, legs in back.items()}
    m.rd = pyo.Var(followed, bounds=lambda _m, v, t: (0.0, high[(v, t)]))
    m.rd_low = pyo.Constraint(
        followed,
        rule=lambda _m, v, t: (
            m.rd[v, t] >= sum(c * m.x[v, t, i, 0] for i, c in back[(v, t)]) - high[(v, t)] * (1 - m.u[v, t + 1])
        ),
    )


def _add_objective(m: pyo.ConcreteModel, data: ProblemData, net: _TripNetwork) -> None:
    """Minimise the instance's objective; a term limit is the row ``term ≤ limit`` on the same expression."""
    if data.latency_only:
        m.obj = pyo.Objective(expr=sum(m.l[j, net.top] for j in net.customers), sense=pyo.minimize)
        return
    w = data.objective
    m.obj = pyo.Objective(expr=_weighted_terms(m, data, net, w.weights), sense=pyo.minimize)
    limits = dict(w.limits)
    if limits:

        def limit(_m: Any, name: str) -> Any:
            expr = _weighted_terms(m, data, net, {name: 1.0})
            if isinstance(expr, int | float):
                return pyo.Constraint.Skip
            return expr <= limits[name]

        m.term_limit = pyo.Constraint(list(limits), rule=limit)


def _weighted_terms(m: pyo.ConcreteModel, data: ProblemData, net: _TripNetwork, weights: Mapping[str, float]) -> Any:
    """``Σ weights[term] · term`` as a linear expression (terms not in ``weights`` weigh 0): latency per
    customer, the other terms per trip (:func:`_trip_terms`)."""
    latency = float(weights.get("latency", 0.0))
    p = np.asarray(data.priority, dtype=np.float64)
    expr: Any = 0.0
    if latency > 0:
        expr += sum(latency * float(p[j]) * m.l[j, net.top] for j in net.customers if p[j] > 0)
    others = {name: float(weights.get(name, 0.0)) for name in TERMS if name != "latency"}
    for v, t in net.slots:
        terms = _trip_terms(m, data, net, v, t, [name for name, w in others.items() if w > 0])
        for name, term in terms.items():
            expr += others[name] * term
    return expr


def _trip_terms(
    m: pyo.ConcreteModel, data: ProblemData, net: _TripNetwork, v: int, t: int, names: Sequence[str] = ("idle",)
) -> dict[str, Any]:
    r"""Idle time, distance and duration (those in ``names``) of trip ``t`` of vehicle ``v`` as linear expressions.

    For a trip ``0 → v1 → … → vm`` leaving at ``D``: idle time ``sn_vm − D − [depot] srv_0 −
    Σ_(k<m) srv_vk − Σ d̄`` over its arcs up to ``vm`` (the first from the trip's origin, on its
    own row), by telescoping the nominal waits; duration ``sn_vm + srv_vm + [return driven] d̄_vm0
    − D``; distance the arcs driven. ``sn_vm`` is ``last_start[v,t]``; an unused trip's terms are 0.
    """
    d = np.asarray(data.travel_time, dtype=np.float64)
    s = net.tab.service
    sd = net.slot[(v, t)]
    arcs = net.arcs_of[(v, t)]
    rd = m.component("rd")
    driven: Any = 0.0  # nominal travel up to the last customer
    served: Any = 0.0  # service of every customer but the last
    returned: Any = 0.0  # the return, when it is driven
    last_service: Any = 0.0
    for a in arcs:
        _, _, i, j = a
        if j != 0:
            driven += (sd.first_distance[j] if i == 0 else float(d[i, j])) * m.x[a]
            served += float(s[j]) * m.x[a]
        else:
            served -= float(s[i]) * m.x[a]
            last_service += float(s[i]) * m.x[a]
            if net.tab.return_to_depot:
                returned += float(d[i, 0]) * m.x[a]
    if rd is not None and (v, t) in rd:
        returned += rd[v, t]
    out: dict[str, Any] = {}
    if "distance" in names:
        out["distance"] = driven + returned
    if "idle" in names or "duration" in names:
        start = _departure(m, net, v, t) + (float(s[0]) * m.u[v, t] if sd.from_depot else 0.0)
        if "idle" in names:
            out["idle"] = m.last_start[v, t] - start - served - driven
        if "duration" in names:
            out["duration"] = m.last_start[v, t] + last_service + returned - _departure(m, net, v, t)
    return out


# ---------------------------------------------------------------------- reading and writing plans


def _route_reader(m: pyo.ConcreteModel, data: ProblemData, net: _TripNetwork) -> Callable[[], Solution]:
    """Read every vehicle's trips, in order, from the loaded ``x`` values."""

    def routes() -> Solution:
        tours: list[list[list[int]]] = [[] for _ in range(data.num_vehicles)]
        for v, t in net.slots:
            succ = {i: j for (vv, tt, i, j) in net.xarcs if (vv, tt) == (v, t) and pyo.value(m.x[vv, tt, i, j]) > 0.5}
            trip: list[int] = []
            node = succ.get(0, 0)
            guard = len(net.customers) + 1
            while node != 0 and guard > 0:
                trip.append(node)
                node = succ.get(node, 0)
                guard -= 1
            if guard <= 0:
                raise EvaluationMismatchError(f"trips MILP solution has a cycle through {trip}")
            if trip:
                tours[v].append(trip)
        return Solution.from_tours(tours)

    return routes


def _tours_of(data: ProblemData, solution: Solution) -> list[list[tuple[int, ...]]] | None:
    """The trips of every vehicle (a plan without vehicles: one trip each, matched by load)."""
    if solution.vehicles is not None:
        return solution.tours(data.num_vehicles)
    owners = assign_vehicles(data, [float(data.demand[list(r)].sum()) for r in solution.routes])
    if any(k < 0 for k in owners):
        return None
    tours: list[list[tuple[int, ...]]] = [[] for _ in range(data.num_vehicles)]
    for route, k in zip(solution.routes, owners):
        tours[k].append(route)
    return tours


def _start_encoder(
    data: ProblemData, m: pyo.ConcreteModel, net: _TripNetwork
) -> Callable[[Solution], Mapping[Any, float]]:
    """Encode a feasible plan as a MIP start (empty when it uses an eliminated arc or too many trips).

    The times are the schedule algebra's (:func:`rccvrptw.schedule.schedule_tour`): the worst view
    for ``l``, ``D``, ``R``, the evaluate view for the nominal starts.
    """
    nominal_tab = tables(data, "evaluate")
    nominal_fl = fleet(data, "evaluate")

    def start(solution: Solution) -> Mapping[Any, float]:
        tours = _tours_of(data, solution)
        if tours is None:
            return {}
        values: Any = ComponentMap((var, 0.0) for var in m.component_data_objects(pyo.Var, descend_into=True))
        wr = m.component("wr")
        for key in wr if wr is not None else ():
            values[wr[key]] = 1.0 if key[2] == _BASE else 0.0  # an unused trip's return: any one choice
        for v, trips in enumerate(tours):
            if len(trips) > net.trips:
                return {}
            worst = schedule_tour(net.tab, net.fl, v, trips)
            nominal = schedule_tour(nominal_tab, nominal_fl, v, trips)
            for t, (trip, times, nom) in enumerate(zip(trips, worst, nominal)):
                if not _write_trip(values, m, data, net, v, t, list(trip), times, nom, len(trips)):
                    return {}
        return values

    return start


def _write_trip(
    values: Any,
    m: pyo.ConcreteModel,
    data: ProblemData,
    net: _TripNetwork,
    v: int,
    t: int,
    trip: list[int],
    times: TripTimes,
    nominal: TripTimes,
    count: int,
) -> bool:
    """Write trip ``t`` of vehicle ``v`` into ``values``; ``False`` if it uses an eliminated arc."""
    path = [0, *trip, 0]
    for i, j in itertools.pairwise(path):
        if (v, t, i, j) not in net.xarc_set:
            log.info("MIP start uses an eliminated arc %s -> %s of vehicle %s, trip %s; start not used", i, j, v, t)
            return False
        values[m.x[v, t, i, j]] = 1.0
    values[m.u[v, t]] = 1.0
    for pos, (i, j) in enumerate(itertools.pairwise(path[:-1])):
        values[m.g[i, j]] = float(len(trip) - pos)
    start = times.times.start
    for c, row in zip(trip, start):
        for g in net.layers:
            values[m.l[c, g]] = float(row[g])
    if t > 0:
        values[m.D[v, t]] = float(times.departure)
    if (v, t) in m.R:
        values[m.R[v, t]] = float(times.times.back[-1])
    last = trip[-1]
    if net.ends:
        nominal_start = nominal.times.start[:, 0]
        if net.own_nominal:
            for c, sn in zip(trip, nominal_start):
                values[m.sn[c]] = float(sn)
        values[m.last_start[v, t]] = float(nominal_start[-1])
    if m.component("rd") is not None and (v, t) in m.rd and t + 1 < count:
        values[m.rd[v, t]] = float(data.travel_time[last, 0])
    if net.exact:
        _write_choices(values, m, net, v, t, trip, times)
    return True


def _write_choices(
    values: Any, m: pyo.ConcreteModel, net: _TripNetwork, v: int, t: int, trip: list[int], times: TripTimes
) -> None:
    """The binaries of the exact schedule: which value of each ``max`` makes every start and the return."""
    tab = net.tab
    s, base, dev, ready = tab.service, tab.base, tab.deviated, tab.ready
    sd = net.slot[(v, t)]
    start = times.times.start
    dep = float(times.departure)
    for pos, c in enumerate(trip):
        for g in net.layers:
            if pos == 0:
                cands = {_BASE: dep + sd.lead[c][0]}
                if g > 0:
                    cands[_DEV] = dep + sd.lead[c][g]
            else:
                i = trip[pos - 1]
                cands = {_BASE: float(start[pos - 1, g] + s[i] + base[i, c])}
                if g > 0:
                    cands[_DEV] = float(start[pos - 1, g - 1] + s[i] + dev[i, c])
            cands[_WAIT] = float(ready[c])
            pick = max(cands, key=lambda k: (cands[k], -k))
            values[m.w[c, g, pick]] = 1.0
    if net.tab.layers and (v, t, _BASE) in m.wr:
        i = trip[-1]
        top = net.top
        on_base = float(start[-1, top] + s[i] + base[i, 0])
        on_dev = float(start[-1, top - 1] + s[i] + dev[i, 0])
        values[m.wr[v, t, _BASE]] = 1.0 if on_base >= on_dev else 0.0
        values[m.wr[v, t, _DEV]] = 0.0 if on_base >= on_dev else 1.0
