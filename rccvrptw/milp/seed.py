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
from collections.abc import Mapping
from typing import Any

import pyomo.environ as pyo
from pyomo.common.collections import ComponentMap

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, assign_vehicles
from rccvrptw.milp.base import BuiltModel, follow_successors, model_size
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import schedule_route, tables
from rccvrptw.uncertainty import Budget

__all__ = ["build_seed_model", "seed_supports"]


def seed_supports(data: ProblemData) -> str | None:
    """Why the seed model cannot represent ``data`` (``None``: it can).

    The model is kept as published: one latency per customer on ``d̄ + ε``, so a budget Γ
    (which needs one latency per number of deviations used) is out of its reach.
    """
    if isinstance(data.uncertainty, Budget) and not data.is_nominal:
        return (
            f"formulation 'seed' supports box uncertainty only, not {data.uncertainty.describe()}; "
            "use formulation='strong' (the default) for a budget Γ"
        )
    return None


def build_seed_model(data: ProblemData) -> BuiltModel:
    """Build the seed paper's MILP for ``data`` (box uncertainty or nominal only).

    Raises
    ------
    InputError
        For a budget uncertainty set (see :func:`seed_supports`).
    """
    reason = seed_supports(data)
    if reason is not None:
        raise InputError(reason)
    # The worst view of a box (or nominal data) is one layer: travel times d̄ + ε on every arc.
    tab = tables(data, "worst")
    assert tab.layers == 0, "the seed model has one latency layer"
    n = data.num_customers
    cust = list(range(1, n + 1))
    term = n + 1
    vehicles = list(range(data.num_vehicles))
    d = tab.base
    s = tab.service
    q = tab.demand
    big_m = float(tab.due.max() + (s[:, None] + d).max())

    m = pyo.ConcreteModel(name=f"seed[{data.name}]")
    arcs = [(i, j) for i in [0, *cust] for j in [*cust, term] if i != j]
    m.x = pyo.Var(vehicles, arcs, domain=pyo.Binary)
    m.l = pyo.Var(cust, bounds=lambda _m, i: (float(tab.ready[i]), float(tab.due[i])))
    m.obj = pyo.Objective(expr=sum(m.l[i] for i in cust), sense=pyo.minimize)

    into: dict[int, list[tuple[int, int]]] = {j: [] for j in [*cust, term]}
    out_of: dict[int, list[tuple[int, int]]] = {i: [] for i in [0, *cust]}
    for i, j in arcs:
        into[j].append((i, j))
        out_of[i].append((i, j))

    m.serve = pyo.Constraint(cust, rule=lambda _m, j: sum(m.x[k, a] for k in vehicles for a in into[j]) == 1)
    m.leave = pyo.Constraint(vehicles, rule=lambda _m, k: sum(m.x[k, a] for a in out_of[0]) == 1)
    m.end = pyo.Constraint(vehicles, rule=lambda _m, k: sum(m.x[k, a] for a in into[term]) == 1)
    m.flow = pyo.Constraint(
        vehicles,
        cust,
        rule=lambda _m, k, h: sum(m.x[k, a] for a in into[h]) == sum(m.x[k, a] for a in out_of[h]),
    )
    m.capacity = pyo.Constraint(
        vehicles,
        rule=lambda _m, k: sum(float(q[j]) * m.x[k, i, j] for (i, j) in arcs if j != term) <= float(data.capacity[k]),
    )

    def mtz(_m: Any, k: int, i: int, j: int) -> Any:
        if i == 0:
            return m.l[j] >= float(s[0] + d[0, j]) - big_m * (1 - m.x[k, 0, j])
        return m.l[j] >= m.l[i] + float(s[i] + d[i, j]) - big_m * (1 - m.x[k, i, j])

    m.mtz = pyo.Constraint([(k, i, j) for k in vehicles for (i, j) in arcs if j != term], rule=mtz)
    if tab.return_to_depot:
        m.back = pyo.Constraint(
            vehicles,
            cust,
            rule=lambda _m, k, i: m.l[i] + float(s[i] + d[i, 0]) <= tab.horizon + big_m * (1 - m.x[k, i, term]),
        )

    def routes() -> Solution:
        result = []
        for k in vehicles:
            succ = {i: j for (i, j) in arcs if pyo.value(m.x[k, i, j]) > 0.5}
            result.append(follow_successors(succ, 0, term))
        return Solution(result)

    def start(solution: Solution) -> Mapping[Any, float]:
        values: Any = ComponentMap((m.x[k, a], 0.0) for k in vehicles for a in arcs)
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

    size = model_size(m, vehicle_types=None, latency_layers=1)
    return BuiltModel(model=m, routes=routes, start=start, name="seed", size=size)
