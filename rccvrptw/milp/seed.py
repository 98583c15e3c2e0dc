"""The seed paper's three-index RCCVRPTW model (``formulation="seed"``), kept faithful.

Nodes: depot ``0``, customers ``1..n`` and a dummy terminal ``n+1`` reached at no cost, so
the return trip is free. Variables ``x[k,i,j] = 1`` when vehicle ``k`` drives ``i → j``;
``l[i]`` is the service start (latency) at customer ``i``. With ``d = d̄ + ε`` (the box
worst case)::

    min  Σ_i l_i
    s.t. Σ_k Σ_i x[k,i,j] = 1                      every customer served once
         Σ_j x[k,0,j] = 1,  Σ_i x[k,i,n+1] = 1     each vehicle leaves and ends once
                                                   (0 → n+1 directly: vehicle unused)
         Σ_i x[k,i,h] = Σ_j x[k,h,j]               flow conservation
         Σ_{i,j} q_j x[k,i,j] ≤ c_k                capacity (sum of demands)
         l_j ≥ l_i + s_i + d_ij − M (1 − x[k,i,j]) MTZ latency propagation, one big M
         l_j ≥ s_0 + d_0j − M (1 − x[k,0,j])
         r_i ≤ l_i ≤ u_i

With ``return_to_depot`` also ``l_i + s_i + d_i0 ≤ u_0 + M (1 − x[k,i,n+1])``. The LP bound
of this model collapses to the window lower bounds; it is here for reproduction.

The constants ``d``, ``s_i + d_ij`` and ``M`` are read from the worst view of the schedule
algebra (:func:`rccvrptw.schedule.tables`), where a box is one layer on ``d̄ + ε``; a MIP
start's latencies are the algebra's schedule of each route (:func:`rccvrptw.schedule.schedule_route`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import pyomo.environ as pyo
from pyomo.common.collections import ComponentMap

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, assign_vehicles
from rccvrptw.milp.base import BuiltModel, follow_successors, model_size
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import Tables, schedule_route, tables
from rccvrptw.uncertainty import Budget

__all__ = ["build_seed_model", "seed_supports"]


def seed_supports(data: ProblemData) -> str | None:
    """Why the seed model cannot represent ``data`` (``None``: it can).

    The model is kept as published: one latency per customer on ``d̄ + ε``, so a budget Γ
    (which needs one latency per number of deviations used) is out of its reach, and so is
    any objective but the seed's (unweighted latency, every route leaving at 0).
    """
    if not data.is_single_wave:
        return (
            f"formulation 'seed' plans one trip per vehicle from the depot at time 0, and {data.name!r} has "
            "several trips or vehicles starting mid-shift; use formulation='trips' (the default for such data)"
        )
    if not data.latency_only:
        return (
            f"formulation 'seed' is kept as published and optimises unweighted latency only, not "
            f"{_objective_of(data)}; use formulation='strong' (the default), which honours every objective"
        )
    if isinstance(data.uncertainty, Budget) and not data.is_nominal:
        return (
            f"formulation 'seed' supports box uncertainty only, not {data.uncertainty.describe()}; "
            "use formulation='strong' (the default) for a budget Γ"
        )
    return None


def _objective_of(data: ProblemData) -> str:
    """``the objective latency=1,idle=0.5 with customer priorities`` (the parts that are not the seed's)."""
    text = f"the objective {data.objective.describe()}"
    if not bool((data.priority[1:] == 1.0).all()):
        text += " with customer priorities"
    return text


@dataclass(frozen=True)
class _SeedNetwork:
    """Nodes, arcs and constants of the seed model.

    Attributes
    ----------
    tab
        The worst view of the schedule algebra (one layer: travel times ``d̄ + ε``).
    customers, terminal, vehicles
        Customers ``1..n``, the dummy terminal ``n+1`` and the vehicles ``0..K−1``.
    arcs
        Every arc ``(i, j)``, ``i`` the depot or a customer, ``j`` a customer or the terminal.
    into, out_of
        Arcs into every customer and the terminal, out of the depot and every customer.
    big_m
        The one big M: ``max u + max (srv_i + d_ij)``.
    """

    tab: Tables
    customers: list[int]
    terminal: int
    vehicles: list[int]
    arcs: list[tuple[int, int]]
    into: dict[int, list[tuple[int, int]]]
    out_of: dict[int, list[tuple[int, int]]]
    big_m: float


def build_seed_model(data: ProblemData) -> BuiltModel:
    """Build the seed paper's MILP for ``data`` (box uncertainty or nominal only).

    Raises
    ------
    InputError
        For a budget uncertainty set or an objective other than the seed's (see
        :func:`seed_supports`).
    """
    reason = seed_supports(data)
    if reason is not None:
        raise InputError(reason)
    net = _seed_network(data)
    m = pyo.ConcreteModel(name=f"seed[{data.name}]")
    _add_variables(m, net)
    _add_routing(m, net)
    _add_capacity(m, net, data)
    _add_latency_propagation(m, net)
    if net.tab.return_to_depot:
        _add_return_to_depot(m, net)
    size = model_size(m, vehicle_types=None, latency_layers=1)
    return BuiltModel(model=m, routes=_route_reader(m, net), start=_start_encoder(data, m, net), name="seed", size=size)


def _seed_network(data: ProblemData) -> _SeedNetwork:
    """Nodes ``0, 1..n, n+1``, every arc between them and the one big M, on the worst view."""
    # The worst view of a box (or nominal data) is one layer: travel times d̄ + ε on every arc.
    tab = tables(data, "worst")
    assert tab.layers == 0, "the seed model has one latency layer"
    n = data.num_customers
    cust = list(range(1, n + 1))
    term = n + 1
    arcs = [(i, j) for i in [0, *cust] for j in [*cust, term] if i != j]
    into: dict[int, list[tuple[int, int]]] = {j: [] for j in [*cust, term]}
    out_of: dict[int, list[tuple[int, int]]] = {i: [] for i in [0, *cust]}
    for i, j in arcs:
        into[j].append((i, j))
        out_of[i].append((i, j))
    return _SeedNetwork(
        tab=tab,
        customers=cust,
        terminal=term,
        vehicles=list(range(data.num_vehicles)),
        arcs=arcs,
        into=into,
        out_of=out_of,
        big_m=float(tab.due.max() + (tab.service[:, None] + tab.base).max()),
    )


def _add_variables(m: pyo.ConcreteModel, net: _SeedNetwork) -> None:
    """Arcs ``x[k,i,j]`` per vehicle, latencies ``l_i`` in their windows, and ``min Σ_i l_i``."""
    tab = net.tab
    m.x = pyo.Var(net.vehicles, net.arcs, domain=pyo.Binary)
    m.l = pyo.Var(net.customers, bounds=lambda _m, i: (float(tab.ready[i]), float(tab.due[i])))
    m.obj = pyo.Objective(expr=sum(m.l[i] for i in net.customers), sense=pyo.minimize)


def _add_routing(m: pyo.ConcreteModel, net: _SeedNetwork) -> None:
    """Every customer served once; each vehicle leaves and ends once; flow conservation."""
    vehicles, into, out_of = net.vehicles, net.into, net.out_of
    m.serve = pyo.Constraint(net.customers, rule=lambda _m, j: sum(m.x[k, a] for k in vehicles for a in into[j]) == 1)
    m.leave = pyo.Constraint(vehicles, rule=lambda _m, k: sum(m.x[k, a] for a in out_of[0]) == 1)
    m.end = pyo.Constraint(vehicles, rule=lambda _m, k: sum(m.x[k, a] for a in into[net.terminal]) == 1)
    m.flow = pyo.Constraint(
        vehicles,
        net.customers,
        rule=lambda _m, k, h: sum(m.x[k, a] for a in into[h]) == sum(m.x[k, a] for a in out_of[h]),
    )


def _add_capacity(m: pyo.ConcreteModel, net: _SeedNetwork, data: ProblemData) -> None:
    """``Σ_(i,j) q_j x[k,i,j] ≤ c_k`` for every vehicle ``k``."""
    q, term = net.tab.demand, net.terminal
    m.capacity = pyo.Constraint(
        net.vehicles,
        rule=lambda _m, k: (
            sum(float(q[j]) * m.x[k, i, j] for (i, j) in net.arcs if j != term) <= float(data.capacity[k])
        ),
    )


def _add_latency_propagation(m: pyo.ConcreteModel, net: _SeedNetwork) -> None:
    """MTZ propagation with the one big M: ``l_j ≥ l_i + s_i + d_ij − M (1 − x[k,i,j])``, from the depot at ``s_0``."""
    s, d, big_m = net.tab.service, net.tab.base, net.big_m

    def mtz(_m: Any, k: int, i: int, j: int) -> Any:
        if i == 0:
            return m.l[j] >= float(s[0] + d[0, j]) - big_m * (1 - m.x[k, 0, j])
        return m.l[j] >= m.l[i] + float(s[i] + d[i, j]) - big_m * (1 - m.x[k, i, j])

    m.mtz = pyo.Constraint([(k, i, j) for k in net.vehicles for (i, j) in net.arcs if j != net.terminal], rule=mtz)


def _add_return_to_depot(m: pyo.ConcreteModel, net: _SeedNetwork) -> None:
    """``l_i + s_i + d_i0 ≤ u_0 + M (1 − x[k,i,n+1])``: back at the depot by the horizon."""
    tab, s, d, big_m, term = net.tab, net.tab.service, net.tab.base, net.big_m, net.terminal
    m.back = pyo.Constraint(
        net.vehicles,
        net.customers,
        rule=lambda _m, k, i: m.l[i] + float(s[i] + d[i, 0]) <= tab.horizon + big_m * (1 - m.x[k, i, term]),
    )


def _route_reader(m: pyo.ConcreteModel, net: _SeedNetwork) -> Callable[[], Solution]:
    """Read each vehicle's route ``0 → … → n+1`` from the loaded ``x`` values."""

    def routes() -> Solution:
        result = []
        for k in net.vehicles:
            succ = {i: j for (i, j) in net.arcs if pyo.value(m.x[k, i, j]) > 0.5}
            result.append(follow_successors(succ, 0, net.terminal))
        return Solution(result)

    return routes


def _start_encoder(
    data: ProblemData, m: pyo.ConcreteModel, net: _SeedNetwork
) -> Callable[[Solution], Mapping[Any, float]]:
    """Encode a feasible plan as a MIP start; unused vehicles drive ``0 → n+1`` (empty: no vehicle fits)."""
    tab, vehicles, term = net.tab, net.vehicles, net.terminal
    q = tab.demand

    def start(solution: Solution) -> Mapping[Any, float]:
        values: Any = ComponentMap((m.x[k, a], 0.0) for k in vehicles for a in net.arcs)
        routes_ = [list(r) for r in solution.routes if len(r)]
        veh = assign_vehicles(data, [float(sum(q[c] for c in r)) for r in routes_])
        used = set()
        for route, k in zip(routes_, veh):
            if k < 0:
                return {}
            used.add(k)
            for i, j in itertools.pairwise([0, *route, term]):
                values[m.x[k, i, j]] = 1.0
            for c, t in zip(route, schedule_route(tab, route).start[:, tab.top]):
                values[m.l[c]] = float(t)
        for k in vehicles:
            if k not in used:
                values[m.x[k, 0, term]] = 1.0
        return values

    return start
