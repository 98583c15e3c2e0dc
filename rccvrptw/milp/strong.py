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
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.common.collections import ComponentMap

from rccvrptw.arcs import eliminate_arcs
from rccvrptw.errors import EvaluationMismatchError
from rccvrptw.evaluate import Solution, assign_vehicles
from rccvrptw.milp.base import BuiltModel, model_size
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
    opts = options or StrongOptions()
    tab = tables(data, "worst")
    n = data.num_customers
    cust = list(range(1, n + 1))
    layers = tab.layers
    top = tab.top
    gam = list(range(layers + 1))
    # Layer γ keeps an arc at ``base`` or, from layer γ − 1, takes ``deviated`` (equal for nominal
    # and box data, which have one layer); the worst view never has an absorbing top layer.
    base, dev = tab.base, tab.deviated
    s, q, due = tab.service, tab.demand, tab.due
    arcset = eliminate_arcs(data, tighten=opts.tighten)
    ready = np.asarray(arcset.ready)

    types = [c for c, _ in data.vehicle_types]
    count = {t: k for t, (_, k) in enumerate(data.vehicle_types)}
    tids = list(range(len(types)))
    dem = [float(x) for x in q[1:]]
    nmax = {t: max(1, _max_customers(dem, types[t])) for t in tids}
    unit = bool(np.all(q[1:] == q[1]))

    def type_ok(t: int, i: int, j: int) -> bool:
        load = (q[i] if i else 0.0) + (q[j] if j else 0.0)
        return within(load, types[t])

    xarcs = [(t, i, j) for t in tids for (i, j) in arcset.arcs if type_ok(t, i, j)]
    xset = set(xarcs)
    arcs = sorted({(i, j) for (_, i, j) in xarcs})
    carcs = [(i, j) for (i, j) in arcs if j != 0]  # arcs into customers
    by_arc: dict[tuple[int, int], list[int]] = {a: [] for a in arcs}
    for t, i, j in xarcs:
        by_arc[(i, j)].append(t)

    m = pyo.ConcreteModel(name=f"strong[{data.name}]")
    m.x = pyo.Var(xarcs, domain=pyo.Binary)
    gmax = max(nmax.values())
    m.g = pyo.Var(carcs, bounds=(0, gmax))

    def lat_bounds(_m: Any, j: int, g: int) -> tuple[float, float]:
        return float(ready[j]), float(due[j])

    m.l = pyo.Var(cust, gam, bounds=lat_bounds)
    m.obj = pyo.Objective(expr=sum(m.l[j, top] for j in cust), sense=pyo.minimize)

    def arc_x(i: int, j: int) -> Any:
        return sum(m.x[t, i, j] for t in by_arc[(i, j)])

    into: dict[int, list[tuple[int, int]]] = {j: [] for j in [0, *cust]}
    out_of: dict[int, list[tuple[int, int]]] = {i: [] for i in [0, *cust]}
    for i, j in arcs:
        into[j].append((i, j))
        out_of[i].append((i, j))

    m.serve = pyo.Constraint(cust, rule=lambda _m, j: sum(arc_x(*a) for a in into[j]) == 1)
    m.fleet = pyo.Constraint(
        tids, rule=lambda _m, t: sum(m.x[t, 0, j] for (_, j) in out_of[0] if t in by_arc[(0, j)]) <= count[t]
    )

    def conserve(_m: Any, t: int, h: int) -> Any:
        ins = [m.x[t, i, h] for (i, _) in into[h] if t in by_arc[(i, h)]]
        outs = [m.x[t, h, j] for (_, j) in out_of[h] if t in by_arc[(h, j)]]
        if not ins and not outs:
            return pyo.Constraint.Skip
        return sum(ins) == sum(outs)

    m.conserve = pyo.Constraint(tids, cust, rule=conserve)
    # Customers still to serve: −1 at every customer; counted on arcs into customers only.
    m.gflow = pyo.Constraint(
        cust,
        rule=lambda _m, h: sum(m.g[a] for a in into[h] if a[1] != 0) - sum(m.g[a] for a in out_of[h] if a[1] != 0) == 1,
    )
    m.glow = pyo.Constraint(carcs, rule=lambda _m, i, j: m.g[i, j] >= arc_x(i, j))
    m.gup = pyo.Constraint(
        carcs,
        rule=lambda _m, i, j: m.g[i, j] <= sum((nmax[t] - (1 if i else 0)) * m.x[t, i, j] for t in by_arc[(i, j)]),
    )
    if not unit:
        m.f = pyo.Var(carcs, bounds=(0, max(types)))
        m.fflow = pyo.Constraint(
            cust,
            rule=lambda _m, h: (
                sum(m.f[a] for a in into[h] if a[1] != 0) - sum(m.f[a] for a in out_of[h] if a[1] != 0) == float(q[h])
            ),
        )
        m.flow_low = pyo.Constraint(carcs, rule=lambda _m, i, j: m.f[i, j] >= float(q[j]) * arc_x(i, j))
        m.fup = pyo.Constraint(
            carcs,
            rule=lambda _m, i, j: (
                m.f[i, j] <= sum((types[t] - (float(q[i]) if i else 0.0)) * m.x[t, i, j] for t in by_arc[(i, j)])
            ),
        )
    # Equal demands: the count flow is the load, and ``gup`` (per type) is the capacity.

    # Latency propagation with per-arc big-M, one copy per deviation layer.
    def big_m(i: int, j: int, travel: np.ndarray) -> float:
        return max(0.0, float(due[i] + s[i] + travel[i, j]) - float(ready[j]))

    def prop(_m: Any, i: int, j: int, g: int) -> Any:
        x = arc_x(i, j)
        if i == 0:
            # Leaving the depot at srv_0; every layer above 0 may deviate on this first arc.
            lead = float(s[0] + (dev if g > 0 else base)[0, j])
            if lead <= ready[j]:
                return pyo.Constraint.Skip
            return m.l[j, g] >= lead * x
        bm = big_m(i, j, base)
        if bm <= 0.0:
            return pyo.Constraint.Skip
        return m.l[j, g] >= m.l[i, g] + float(s[i] + base[i, j]) - bm * (1 - x)

    m.prop = pyo.Constraint(carcs, gam, rule=prop)
    if layers:

        def deviate(_m: Any, i: int, j: int, g: int) -> Any:
            if i == 0:
                return pyo.Constraint.Skip
            bm = big_m(i, j, dev)
            if bm <= 0.0:
                return pyo.Constraint.Skip
            return m.l[j, g] >= m.l[i, g - 1] + float(s[i] + dev[i, j]) - bm * (1 - arc_x(i, j))

        m.dev = pyo.Constraint(carcs, gam[1:], rule=deviate)
        m.mono = pyo.Constraint(cust, gam[1:], rule=lambda _m, j, g: m.l[j, g] >= m.l[j, g - 1])

    if opts.time_flow:
        _add_time_flow(m, tab, arcs, into, out_of, arc_x, ready)

    if tab.return_to_depot:
        horizon = tab.horizon

        def back(_m: Any, i: int, g: int) -> Any:
            if (i, 0) not in by_arc:
                return pyo.Constraint.Skip
            bm = max(0.0, float(due[i] + s[i] + base[i, 0]) - horizon)
            return m.l[i, g] + float(s[i] + base[i, 0]) <= horizon + bm * (1 - arc_x(i, 0))

        m.back = pyo.Constraint(cust, gam, rule=back)
        if layers:

            def back_deviating(_m: Any, i: int, g: int) -> Any:
                if (i, 0) not in by_arc:
                    return pyo.Constraint.Skip
                bm = max(0.0, float(due[i] + s[i] + dev[i, 0]) - horizon)
                return m.l[i, g] + float(s[i] + dev[i, 0]) <= horizon + bm * (1 - arc_x(i, 0))

            m.back_dev = pyo.Constraint(cust, gam[:-1], rule=back_deviating)

    if opts.positions:
        _add_positions(m, carcs, into, out_of, by_arc, arc_x, gmax)

    if opts.latency_flow:
        # Σ l ≥ Σ (srv_i + d̄_ij) g_ij on layer 0 (every layer is above it).
        m.latency_bound = pyo.Constraint(
            expr=sum(m.l[j, 0] for j in cust) >= sum(float(s[i] + base[i, j]) * m.g[i, j] for (i, j) in carcs)
        )

    def routes() -> Solution:
        result: list[list[int]] = []
        for t in tids:
            succ: dict[int, int] = {}
            starts: list[int] = []
            for tt, i, j in xarcs:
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

    def start(solution: Solution) -> Mapping[Any, float]:
        # Pyomo variables are not hashable: key the start by component identity.
        values: Any = ComponentMap()
        for xa in xarcs:
            values[m.x[xa]] = 0.0
        for ca in carcs:
            values[m.g[ca]] = 0.0
            if not unit:
                values[m.f[ca]] = 0.0
        if opts.positions:
            for key in m.z:
                values[m.z[key]] = 0.0
        if opts.time_flow:
            for key in m.y:
                values[m.y[key]] = 0.0
        plan = [list(r) for r in solution.routes if len(r)]
        vehicles = assign_vehicles(data, [float(sum(q[c] for c in r)) for r in plan])
        for route, k in zip(plan, vehicles):
            if k < 0:
                return {}
            t = types.index(float(data.capacity[k]))
            times = schedule_route(tab, route).start  # one column per layer of the model
            remaining = len(route)
            load = float(sum(q[c] for c in route))
            for pos, (i, j) in enumerate(itertools.pairwise([0, *route, 0])):
                if (t, i, j) not in xset:
                    log.info("MIP start uses an eliminated arc %s -> %s; start not used", i, j)
                    return {}
                values[m.x[t, i, j]] = 1.0
                if j != 0:
                    values[m.g[i, j]] = float(remaining)
                    if opts.positions:
                        values[m.z[i, j, remaining]] = 1.0
                    if not unit:
                        values[m.f[i, j]] = load
                    remaining -= 1
                    load -= float(q[j])
                if opts.time_flow and i != 0:
                    values[m.y[i, j]] = float(times[pos - 1, top])
            for c, row in zip(route, times):
                for g in gam:
                    values[m.l[c, g]] = float(row[g])
        return values

    size = model_size(
        m, arcs=len(arcs), arcs_removed=arcset.removed, vehicle_types=len(types), latency_layers=layers + 1
    )
    return BuiltModel(model=m, routes=routes, start=start, name="strong", size=size)


def _add_time_flow(
    m: pyo.ConcreteModel,
    tab: Tables,
    arcs: list[tuple[int, int]],
    into: dict[int, list[tuple[int, int]]],
    out_of: dict[int, list[tuple[int, int]]],
    arc_x: Any,
    ready: np.ndarray,
) -> None:
    """``y[i,j] = l[i,top] · x_ij``: a big-M-free copy of the propagation on the top layer."""
    base, dev, s, due, top = tab.base, tab.deviated, tab.service, tab.due, tab.top
    cust = [i for i in out_of if i != 0]
    yarcs = [(i, j) for (i, j) in arcs if i != 0]
    m.y = pyo.Var(yarcs, bounds=lambda _m, i, j: (0.0, float(due[i])))
    m.ylo = pyo.Constraint(yarcs, rule=lambda _m, i, j: m.y[i, j] >= float(ready[i]) * arc_x(i, j))

    def latest_leave(i: int, j: int) -> float:
        # Using i → j, service at i must start early enough to reach j (or the depot) in time.
        if j == 0:
            if not tab.return_to_depot:
                return float(due[i])
            return min(float(due[i]), float(tab.horizon - s[i] - base[i, 0]))
        return min(float(due[i]), float(due[j] - s[i] - base[i, j]))

    m.yup = pyo.Constraint(yarcs, rule=lambda _m, i, j: m.y[i, j] <= latest_leave(i, j) * arc_x(i, j))
    m.yout = pyo.Constraint(cust, rule=lambda _m, i: sum(m.y[a] for a in out_of[i]) == m.l[i, top])
    # Without layers this is exact; with layers it keeps every customer arc at ``base`` (a
    # relaxation of the deviation rule, valid because l[·,top] >= l[·,top-1]), while the first
    # arc may deviate on the top layer.
    m.yin = pyo.Constraint(
        cust,
        rule=lambda _m, j: (
            m.l[j, top]
            >= sum(m.y[i, j] + float(s[i] + base[i, j]) * arc_x(i, j) for (i, _) in into[j] if i != 0)
            + sum(float(s[0] + dev[0, j]) * arc_x(0, j) for (i, _) in into[j] if i == 0)
        ),
    )


def _add_positions(
    m: pyo.ConcreteModel,
    carcs: list[tuple[int, int]],
    into: dict[int, list[tuple[int, int]]],
    out_of: dict[int, list[tuple[int, int]]],
    by_arc: dict[tuple[int, int], list[int]],
    arc_x: Any,
    gmax: int,
) -> None:
    """Position-from-the-end flows ``z[i,j,k]`` (see :class:`StrongOptions`)."""
    cust = [h for h in into if h != 0]
    levels = list(range(1, gmax + 1))
    zidx = [(i, j, k) for (i, j) in carcs for k in levels if k <= gmax - (1 if i else 0)]
    zset = set(zidx)
    m.z = pyo.Var(zidx, bounds=(0, 1))
    m.zx = pyo.Constraint(
        carcs, rule=lambda _m, i, j: sum(m.z[i, j, k] for k in levels if (i, j, k) in zset) == arc_x(i, j)
    )
    m.zg = pyo.Constraint(
        carcs, rule=lambda _m, i, j: sum(k * m.z[i, j, k] for k in levels if (i, j, k) in zset) == m.g[i, j]
    )

    def zflow(_m: Any, h: int, k: int) -> Any:
        ins = [m.z[i, h, k] for (i, _) in into[h] if i != h and (i, h, k) in zset]
        if k == 1:
            outs: list[Any] = [arc_x(h, 0)] if (h, 0) in by_arc else []
        else:
            outs = [m.z[h, j, k - 1] for (_, j) in out_of[h] if j != 0 and (h, j, k - 1) in zset]
        if not ins and not outs:
            return pyo.Constraint.Skip
        return sum(ins) == sum(outs)

    m.zflow = pyo.Constraint(cust, levels, rule=zflow)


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
