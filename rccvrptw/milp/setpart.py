r"""Route-based set partitioning solved by branch-and-price (``formulation="setpart"``).

Master problem over routes ``r`` (columns), ``λ_r ≥ 0``, ``c_r`` the route's worst-case
latency (box: the schedule on ``d̄ + ε``)::

    min  Σ_r c_r λ_r
    s.t. Σ_r a_ir λ_r = 1                       i ∈ C        (serve once; π_i)
         Σ_{r: q_r > c_(t+1)} λ_r ≤ M_t           t            (fleet; μ_t ≤ 0)

Vehicle capacities sorted ``c_1 > c_2 > … > c_T`` with ``m_t`` vehicles each,
``M_t = m_1 + … + m_t``, ``c_(T+1) = −∞``: the route counts needing a vehicle of capacity
``≥ c_t`` (Hall's condition for the nested capacity sets), the last row being ``Σ λ ≤ K``.
Partitioning (``= 1``) rows, not covering: with windows, dropping a visit may make a route
later, not earlier. One artificial column per customer row (cost above any plan's latency)
keeps every restricted master feasible.

Pricing (:mod:`rccvrptw.milp.pricing`): routes of negative reduced cost
``c_r − Σ_{i∈r} π_i − Σ_t μ_t [q_r > c_(t+1)]`` by forward labelling with ng-route memory;
first with a heuristic dominance, then exact. The LP bound with ng-routes is valid; an
integer solution uses only elementary routes (a repeated customer would cover its row twice).

Branching: first on the number of routes ``Σ λ`` when fractional, then on the arc flow
``x_ij = Σ_r λ_r [i→j ∈ r]`` closest to ½ (depot arcs included): the "0" child forbids the
arc, the "1" child forbids every other arc out of ``i`` and into ``j``. Both are enforced in
the pricing (forbidden arcs) and in the master (columns using a forbidden arc are fixed at
0). Integral arc flows give an integral plan. Nodes are explored best bound first; the
incumbent comes from the warm start, integral node LPs, and the restricted master solved as a
MIP over the columns generated (HiGHS). The returned plan is re-checked by the evaluator.

References
----------
Desrochers, Desrosiers & Solomon (1992), a new optimization algorithm for the vehicle routing
problem with time windows. Baldacci, Mingozzi & Roberti (2011), ng-route relaxation.
Ngueveu, Prins & Wolfler Calvo (2010) and Lysgaard & Wøhlk (2014), the cumulative CVRP and its
branch-and-cut-and-price.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rccvrptw.errors import EvaluationMismatchError, InputError
from rccvrptw.evaluate import FEASIBILITY_TOL, Solution, evaluate
from rccvrptw.milp.pricing import STATUS_COMPLETE, ng_neighbourhoods, price_routes
from rccvrptw.highs import match_highs_threads
from rccvrptw.milp.solver import MilpOptions
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result, Status

__all__ = ["SetPartitioningOptions", "check_setpart_input", "solve_setpart"]

log = logging.getLogger(__name__)

_RC_TOL = 1e-6
_INT_TOL = 1e-6


def _new_highs(threads: int | None) -> Any:
    """A quiet ``highspy.Highs``: its constructor writes a banner to the C-level stdout."""
    import io

    import highspy
    from pyomo.common.tee import capture_output

    banner = io.StringIO()
    with capture_output(banner, capture_fd=True):
        h = highspy.Highs()
    if banner.getvalue():
        log.debug("highspy: %s", banner.getvalue().strip())
    h.setOptionValue("output_flag", False)
    if threads is not None:
        h.setOptionValue("threads", int(threads))
    match_highs_threads(threads)
    return h


def _run_highs(h: Any) -> None:
    """``h.run()``, once more after resetting HiGHS's thread pool if it refused to start.

    HiGHS keeps one global thread pool; a later model asking for another ``threads`` value
    fails with ``kError`` before solving (e.g. a default-threads solve, then ``threads=1``).
    """
    import highspy

    status = h.run()
    if status == highspy.HighsStatus.kError and h.getModelStatus() == highspy.HighsModelStatus.kNotset:
        highspy.Highs.resetGlobalScheduler(True)
        h.run()


@dataclass(frozen=True)
class SetPartitioningOptions:
    """Parameters of the branch-and-price.

    Parameters
    ----------
    ng_size
        ng-neighbourhood size (each customer and its nearest ``ng_size − 1``); ``0`` or
        ``≥ n`` gives elementary pricing.
    columns_per_iteration
        Routes added per pricing round at most (``0``: ``max(20, 2n)``).
    max_labels
        Label limit of one pricing call (beyond it the call is not exact).
    mip_heuristic_time
        Seconds for the restricted master solved as a MIP after the root (and every
        ``mip_heuristic_every`` nodes); ``0`` disables it.
    mip_heuristic_every
        Nodes between MIP-heuristic runs.
    strong_branching
        Candidate arcs (most fractional first) scored by the restricted-master LPs of their
        two children (product of the bound gains); ``0`` or ``1``: the most fractional arc.
    strong_branching_iterations
        Simplex iterations per strong-branching LP at most (``0``: solve them to optimality;
        a limit of 100 made rc_203.2 at ε = 5 far slower: 836 nodes unfinished in 120 s
        instead of 126 nodes in 15 s).
    """

    ng_size: int = 16
    columns_per_iteration: int = 0
    max_labels: int = 5_000_000
    mip_heuristic_time: float = 1.0
    mip_heuristic_every: int = 200
    strong_branching: int = 8
    strong_branching_iterations: int = 0

    def __post_init__(self) -> None:
        if self.ng_size < 0:
            raise InputError(f"ng_size: must be >= 0, got {self.ng_size!r}")
        if self.columns_per_iteration < 0:
            raise InputError(f"columns_per_iteration: must be >= 0, got {self.columns_per_iteration!r}")
        if self.max_labels < 1:
            raise InputError(f"max_labels: must be positive, got {self.max_labels!r}")
        if self.mip_heuristic_time < 0 or self.mip_heuristic_every < 1:
            raise InputError("mip_heuristic_time must be >= 0 and mip_heuristic_every >= 1")


@dataclass(order=True)
class _Node:
    bound: float
    ident: int
    forbidden: frozenset[tuple[int, int]] = field(compare=False)
    count_lo: int = field(compare=False)
    count_hi: int = field(compare=False)
    depth: int = field(compare=False, default=0)


@dataclass
class _NodeOutcome:
    bound: float  # valid lower bound of the node (LP value at convergence, or parent's)
    solved: bool  # column generation converged (bound is the node's LP bound)
    values: np.ndarray | None  # λ of the route columns at the final LP
    artificial: float  # total artificial value in the final LP
    exact: bool = True  # False when the pricing hit its label limit: ``bound`` is the parent's


class _Master:
    """The restricted master LP in highspy, its columns and the pricing around it."""

    def __init__(self, data: ProblemData, params: SetPartitioningOptions, threads: int | None) -> None:
        import highspy

        self.highspy = highspy
        self.data = data
        self.params = params
        n = data.num_customers
        self.n = n
        self.d = np.ascontiguousarray(data.travel_time, dtype=np.float64)
        eps = data.epsilon if data.budget is None else np.zeros_like(data.epsilon)
        self.eps = np.ascontiguousarray(eps, dtype=np.float64)
        self.srv = np.ascontiguousarray(data.service_time, dtype=np.float64)
        self.ready = np.ascontiguousarray(data.ready, dtype=np.float64)
        self.due = np.ascontiguousarray(data.due, dtype=np.float64)
        self.demand = np.ascontiguousarray(data.demand, dtype=np.float64)
        caps = sorted({float(c) for c in data.capacity}, reverse=True)
        self.caps = caps
        counts = [int(np.sum(np.isclose(data.capacity, c))) for c in caps]
        self.fleet_rhs = list(itertools.accumulate(counts))
        # thresholds[t]: a route needs a vehicle of capacity >= caps[t] when load > thresholds[t]
        self.thresholds = np.array([*caps[1:], -1.0], dtype=np.float64)
        self.K = data.num_vehicles
        self.num_rows = n + len(caps)
        self.count_row = n + len(caps) - 1
        self.base_allowed = self._base_arcs()
        size = params.ng_size if params.ng_size > 0 else n
        self.ng = ng_neighbourhoods(self.d + self.eps, min(size, n))
        self.art_cost = 10.0 * float(np.sum(self.due[1:])) + 1000.0
        self.max_cols = params.columns_per_iteration or max(20, 2 * n)

        h = _new_highs(threads)
        inf = highspy.kHighsInf
        lower = np.array([1.0] * n + [-inf] * len(caps))
        upper = np.array([1.0] * n + [float(m) for m in self.fleet_rhs])
        empty_i = np.array([], dtype=np.int32)
        h.addRows(self.num_rows, lower, upper, 0, empty_i, empty_i, np.array([], dtype=np.float64))
        idx = np.arange(n, dtype=np.int32)
        h.addCols(
            n,
            np.full(n, self.art_cost),
            np.zeros(n),
            np.full(n, inf),
            n,
            idx,
            idx,
            np.ones(n),
        )
        self.h = h
        self.routes: list[tuple[int, ...]] = []
        self.costs: list[float] = []
        self.route_set: set[tuple[int, ...]] = set()
        self.arc_ids: list[np.ndarray] = []
        self._arc_flat = np.zeros(0, dtype=np.int64)
        self._arc_col = np.zeros(0, dtype=np.int64)
        self._flat_dirty = False
        self.pricing_calls = 0
        self.pricing_time = 0.0
        self.lp_time = 0.0

    # ------------------------------------------------------------------ data
    def _base_arcs(self) -> np.ndarray:
        from rccvrptw.arcs import eliminate_arcs

        n = self.n
        allowed = np.zeros((n + 1, n + 1), dtype=np.bool_)
        for i, j in eliminate_arcs(self.data).arcs:
            allowed[i, j] = True
        np.fill_diagonal(allowed, False)
        return allowed

    def route_cost(self, route: tuple[int, ...]) -> float | None:
        """Latency of ``route`` as the pricing computes it (``None`` if infeasible)."""
        tol = FEASIBILITY_TOL
        leave = float(self.srv[0])
        prev = 0
        total = 0.0
        load = 0.0
        for v in route:
            arr = (leave + self.d[prev, v]) + self.eps[prev, v]
            start = max(arr, float(self.ready[v]))
            if start > self.due[v] + tol:
                return None
            total += start
            load += float(self.demand[v])
            leave = start + self.srv[v]
            prev = v
        if load > self.caps[0] + tol:
            return None
        if self.data.return_to_depot and route:
            back = (leave + self.d[prev, 0]) + self.eps[prev, 0]
            if back > self.data.due[0] + tol:
                return None
        return total

    def fleet_coefficients(self, route: tuple[int, ...]) -> list[int]:
        load = float(self.demand[list(route)].sum())
        return [t for t, thr in enumerate(self.thresholds) if load > thr + FEASIBILITY_TOL]

    # ------------------------------------------------------------------ columns
    def add_routes(self, routes: list[tuple[int, ...]], costs: list[float] | None = None) -> int:
        """Add new routes (duplicates skipped); returns how many were added."""
        n = self.n
        starts: list[int] = []
        index: list[int] = []
        value: list[float] = []
        new_costs: list[float] = []
        for k, route in enumerate(routes):
            if route in self.route_set or not route:
                continue
            cost = self.route_cost(route) if costs is None else costs[k]
            if cost is None:
                continue
            counts: dict[int, int] = {}
            for v in route:
                counts[v] = counts.get(v, 0) + 1
            starts.append(len(index))
            for v, c in sorted(counts.items()):
                index.append(v - 1)
                value.append(float(c))
            for t in self.fleet_coefficients(route):
                index.append(n + t)
                value.append(1.0)
            self.route_set.add(route)
            self.routes.append(route)
            self.costs.append(float(cost))
            path = (0, *route, 0)
            self.arc_ids.append(np.array([a * (n + 1) + b for a, b in itertools.pairwise(path)], dtype=np.int64))
            new_costs.append(float(cost))
        m = len(new_costs)
        if m:
            inf = self.highspy.kHighsInf
            self.h.addCols(
                m,
                np.array(new_costs),
                np.zeros(m),
                np.full(m, inf),
                len(index),
                np.array(starts, dtype=np.int32),
                np.array(index, dtype=np.int32),
                np.array(value, dtype=np.float64),
            )
            self._flat_dirty = True
        return m

    def _flat(self) -> tuple[np.ndarray, np.ndarray]:
        if self._flat_dirty:
            self._arc_flat = np.concatenate(self.arc_ids) if self.arc_ids else np.zeros(0, dtype=np.int64)
            self._arc_col = np.repeat(np.arange(len(self.arc_ids), dtype=np.int64), [len(a) for a in self.arc_ids])
            self._flat_dirty = False
        return self._arc_flat, self._arc_col

    def column_allowed(self, forbidden_mask: np.ndarray) -> np.ndarray:
        flat, col = self._flat()
        bad = np.bincount(col, weights=forbidden_mask.ravel()[flat].astype(np.float64), minlength=len(self.routes))
        return bad == 0

    def arc_flows(self, values: np.ndarray) -> np.ndarray:
        flat, col = self._flat()
        n1 = self.n + 1
        flows = np.bincount(flat, weights=values[col], minlength=n1 * n1)
        return flows.reshape(n1, n1)

    # ------------------------------------------------------------------ node setup and LP
    def set_node(self, node: _Node) -> np.ndarray:
        """Apply the node's branching decisions to the master; returns the allowed-arc matrix."""
        n1 = self.n + 1
        forbidden = np.zeros((n1, n1), dtype=np.bool_)
        for i, j in node.forbidden:
            forbidden[i, j] = True
        ncols = len(self.routes)
        if ncols:
            ok = self.column_allowed(forbidden)
            inf = self.highspy.kHighsInf
            idx = np.arange(self.n, self.n + ncols, dtype=np.int32)
            self.h.changeColsBounds(ncols, idx, np.zeros(ncols), np.where(ok, inf, 0.0))
        lo = -self.highspy.kHighsInf if node.count_lo <= 0 else float(node.count_lo)
        self.h.changeRowBounds(self.count_row, lo, float(min(node.count_hi, self.fleet_rhs[-1])))
        return self.base_allowed & ~forbidden

    def solve_lp(self) -> tuple[bool, float, np.ndarray, np.ndarray]:
        """Solve the restricted master; returns (ok, value, primal values, row duals)."""
        t0 = time.perf_counter()
        _run_highs(self.h)
        self.lp_time += time.perf_counter() - t0
        status = self.h.getModelStatus()
        if status != self.highspy.HighsModelStatus.kOptimal:
            return False, math.inf, np.zeros(0), np.zeros(0)
        sol = self.h.getSolution()
        value = float(self.h.getInfo().objective_function_value)
        return True, value, np.asarray(sol.col_value), np.asarray(sol.row_dual)

    def estimate_lp(self, iterations: int) -> float:
        """Objective after at most ``iterations`` simplex iterations (an estimate for branching)."""
        hs = self.highspy
        self.h.setOptionValue("simplex_iteration_limit", int(iterations))
        t0 = time.perf_counter()
        try:
            _run_highs(self.h)
        finally:
            self.h.setOptionValue("simplex_iteration_limit", hs.kHighsIInf)
        self.lp_time += time.perf_counter() - t0
        status = self.h.getModelStatus()
        if status in (hs.HighsModelStatus.kOptimal, hs.HighsModelStatus.kIterationLimit):
            return float(self.h.getInfo().objective_function_value)
        return math.inf

    def price(
        self, duals: np.ndarray, allowed: np.ndarray, exact: bool, deadline: float
    ) -> tuple[int, list[tuple[int, ...]], list[float], float]:
        """Run the labelling; returns (status, routes, latencies, min reduced cost)."""
        n = self.n
        pi = np.zeros(n + 1)
        pi[1:] = duals[:n]
        penalties = -np.asarray(duals[n : n + len(self.caps)], dtype=np.float64)
        # duals of the capacity rows are <= 0; clip round-off so the load dominance holds
        penalties[:-1] = np.maximum(penalties[:-1], 0.0)
        t0 = time.perf_counter()
        status, routes, lengths, _rcs, lats, min_rc, _labels = price_routes(
            self.d,
            self.eps,
            self.srv,
            self.ready,
            self.due,
            self.demand,
            float(self.caps[0]),
            pi,
            self.thresholds,
            penalties,
            allowed,
            self.ng,
            exact,
            bool(self.data.return_to_depot),
            float(self.data.due[0]),
            int(self.max_cols),
            int(self.params.max_labels),
            float(deadline),
            FEASIBILITY_TOL,
        )
        self.pricing_time += time.perf_counter() - t0
        self.pricing_calls += 1
        keep = [r for r in range(routes.shape[0]) if _rcs[r] < -_RC_TOL]
        out = [tuple(int(v) for v in routes[r, : lengths[r]]) for r in keep]
        return int(status), out, [float(lats[r]) for r in keep], float(min_rc)


class _BranchAndPrice:
    """Best-bound branch-and-price over :class:`_Master`."""

    def __init__(
        self, data: ProblemData, options: MilpOptions, params: SetPartitioningOptions, start: Solution | None
    ) -> None:
        self.data = data
        self.options = options
        self.params = params
        self.t0 = time.perf_counter()
        self.deadline = math.inf if options.time_limit is None else self.t0 + float(options.time_limit)
        self.master = _Master(data, params, options.threads)
        self.incumbent: Solution | None = None
        self.incumbent_cost = math.inf
        self.nodes = 0
        self.root_bound: float | None = None
        self.root_time: float | None = None
        self.lp_iterations = 0
        # least bound of nodes closed without a proven LP bound (pricing label limit)
        self.unproven_bound = math.inf
        n = data.num_customers
        self.master.add_routes([(i,) for i in range(1, n + 1)])
        if start is not None:
            self.offer(start)
            self.master.add_routes([tuple(r) for r in start.routes])

    # ------------------------------------------------------------------ incumbent
    def offer(self, solution: Solution) -> bool:
        ev = evaluate(self.data, solution)
        if ev.feasible and ev.total_latency < self.incumbent_cost - 1e-9:
            self.incumbent = ev.solution
            self.incumbent_cost = ev.total_latency
            log.info("setpart: incumbent %.4f at %.2f s", self.incumbent_cost, time.perf_counter() - self.t0)
            return True
        return False

    def prunes(self, bound: float) -> bool:
        """True when a node of this bound cannot improve the incumbent beyond the gap."""
        if not math.isfinite(self.incumbent_cost):
            # every plan costs at most Σ u_i (each start within its window, up to the tolerance)
            slack = (self.data.num_customers + 1) * FEASIBILITY_TOL
            return bound > float(np.sum(self.data.due[1:])) + slack
        return bound >= self.incumbent_cost - max(self.options.gap * abs(self.incumbent_cost), 1e-9)

    # ------------------------------------------------------------------ column generation
    def column_generation(self, node: _Node) -> _NodeOutcome:
        m = self.master
        allowed = m.set_node(node)
        bound = node.bound
        k_node = min(node.count_hi, m.K)
        while True:
            if time.perf_counter() >= self.deadline:
                return _NodeOutcome(bound, False, None, 0.0)
            ok, value, primal, duals = m.solve_lp()
            self.lp_iterations += 1
            if not ok:
                # with the artificial columns the master is always feasible; treat as a failure
                log.warning(
                    "setpart: restricted master LP not solved to optimality (%s)", self.master.h.getModelStatus()
                )
                return _NodeOutcome(bound, False, None, 0.0)
            status, routes, lats, _ = m.price(duals, allowed, False, self.deadline)
            if routes and m.add_routes(routes, lats):
                continue
            status, routes, lats, min_rc = m.price(duals, allowed, True, self.deadline)
            if status == STATUS_COMPLETE:
                lagrange = value + k_node * min(0.0, min_rc)
                bound = max(bound, lagrange)
                if self.prunes(bound):
                    return _NodeOutcome(bound, False, None, 0.0)
            added = m.add_routes(routes, lats) if routes else 0
            if added:
                continue
            n = m.n
            art = float(np.sum(primal[:n]))
            if status != STATUS_COMPLETE:
                if time.perf_counter() >= self.deadline:
                    return _NodeOutcome(bound, False, None, 0.0)
                log.warning("setpart: pricing stopped at %d labels; node bound not proven", self.params.max_labels)
                return _NodeOutcome(bound, True, primal[n:], art, exact=False)
            return _NodeOutcome(bound, True, primal[n:], art)

    # ------------------------------------------------------------------ heuristics
    def mip_heuristic(self, seconds: float) -> None:
        """Solve the master as a MIP over the generated columns (no branching constraints)."""
        remaining = self.deadline - time.perf_counter()
        seconds = min(seconds, remaining)
        if seconds <= 0.05 or not self.master.routes:
            return
        hs = self.master.highspy
        m = self.master
        h = _new_highs(self.options.threads)
        h.setOptionValue("time_limit", float(seconds))
        h.setOptionValue("mip_rel_gap", float(self.options.gap))
        n = m.n
        inf = hs.kHighsInf
        lower = np.array([1.0] * n + [-inf] * len(m.caps))
        upper = np.array([1.0] * n + [float(x) for x in m.fleet_rhs])
        starts: list[int] = []
        index: list[int] = []
        value: list[float] = []
        cols = [c for c, r in enumerate(m.routes) if len(set(r)) == len(r)]
        for c in cols:
            starts.append(len(index))
            for v in sorted(m.routes[c]):
                index.append(v - 1)
                value.append(1.0)
            for t in m.fleet_coefficients(m.routes[c]):
                index.append(n + t)
                value.append(1.0)
        k = len(cols)
        empty_i = np.array([], dtype=np.int32)
        h.addRows(len(lower), lower, upper, 0, empty_i, empty_i, np.array([], dtype=np.float64))
        h.addCols(
            k,
            np.array([m.costs[c] for c in cols]),
            np.zeros(k),
            np.ones(k),
            len(index),
            np.array(starts, dtype=np.int32),
            np.array(index, dtype=np.int32),
            np.array(value),
        )
        h.changeColsIntegrality(k, np.arange(k, dtype=np.int32), np.array([hs.HighsVarType.kInteger] * k))
        _run_highs(h)
        info = h.getInfo()
        if info.primal_solution_status == 2:  # kSolutionStatusFeasible
            x = np.asarray(h.getSolution().col_value)
            chosen = [m.routes[cols[c]] for c in range(k) if x[c] > 0.5]
            self.offer(Solution(chosen))

    # ------------------------------------------------------------------ search
    def branch(self, node: _Node, values: np.ndarray) -> list[_Node] | None:
        """Children of ``node``, or ``None`` when its LP solution is integral."""
        m = self.master
        count = float(values.sum())
        if abs(count - round(count)) > _INT_TOL:
            lo, hi = math.floor(count), math.ceil(count)
            return [
                _Node(node.bound, 0, node.forbidden, node.count_lo, lo, node.depth + 1),
                _Node(node.bound, 0, node.forbidden, hi, node.count_hi, node.depth + 1),
            ]
        flows = m.arc_flows(values)
        frac = np.abs(flows - np.round(flows))
        if frac.max() <= _INT_TOL:
            return None
        score = np.where(frac > _INT_TOL, np.abs(flows - 0.5), np.inf).ravel()
        width = max(1, self.params.strong_branching)
        order = np.argsort(score, kind="stable")[:width]
        candidates = [divmod(int(a), m.n + 1) for a in order if math.isfinite(score[a])]
        best: list[_Node] | None = None
        best_score = -math.inf
        for i, j in candidates:
            children = self._arc_children(node, i, j)
            if len(candidates) == 1 or time.perf_counter() >= self.deadline:
                return children
            # restricted-master LP of each child (no pricing): an estimate, not a bound
            gains = []
            for child in children:
                m.set_node(child)
                if self.params.strong_branching_iterations > 0:
                    value = m.estimate_lp(self.params.strong_branching_iterations)
                else:
                    ok, value, _, _ = m.solve_lp()
                    value = value if ok else math.inf
                gains.append(max(value - node.bound, 1e-6))
            value_score = min(gains[0], 1e12) * min(gains[1], 1e12)
            if value_score > best_score:
                best, best_score = children, value_score
        assert best is not None
        return best

    def _arc_children(self, node: _Node, i: int, j: int) -> list[_Node]:
        """Forbid arc ``i → j``; force it (forbid every other arc out of ``i`` and into ``j``)."""
        n1 = self.master.n + 1
        force = set(node.forbidden)
        if i != 0:
            force.update((i, k) for k in range(n1) if k != j and k != i)
        if j != 0:
            force.update((k, j) for k in range(n1) if k != i and k != j)
        return [
            _Node(node.bound, 0, node.forbidden | {(i, j)}, node.count_lo, node.count_hi, node.depth + 1),
            _Node(node.bound, 0, frozenset(force), node.count_lo, node.count_hi, node.depth + 1),
        ]

    def integral_solution(self, values: np.ndarray) -> Solution:
        m = self.master
        chosen = [m.routes[c] for c in np.flatnonzero(values > 0.5)]
        return Solution(chosen)

    def run(self) -> tuple[Status, float]:
        """Search; returns (status, global bound)."""
        counter = itertools.count()
        root = _Node(-math.inf, next(counter), frozenset(), 0, self.master.K)
        heap: list[_Node] = [root]
        params = self.params
        completed = True
        while heap:
            if self.prunes(heap[0].bound):
                heap.clear()
                break
            if time.perf_counter() >= self.deadline:
                completed = False
                break
            node = heapq.heappop(heap)
            if self.prunes(node.bound):
                continue
            self.nodes += 1
            out = self.column_generation(node)
            if self.nodes == 1 and (out.solved or math.isfinite(out.bound)):
                self.root_bound = out.bound
                self.root_time = time.perf_counter() - self.t0
                log.info(
                    "setpart: root bound %.4f in %.2f s, %d columns", out.bound, self.root_time, len(self.master.routes)
                )
            if not out.solved:
                if self.prunes(out.bound):
                    continue
                # unfinished (time): keep the node open with its bound
                heapq.heappush(heap, _Node(out.bound, node.ident, node.forbidden, node.count_lo, node.count_hi))
                completed = False
                break
            node.bound = out.bound
            if self.prunes(out.bound):
                continue
            assert out.values is not None
            if out.artificial <= _INT_TOL:
                children = self.branch(node, out.values)
            else:
                children = self.branch(node, out.values) if out.values.size else None
                if children is None:
                    # artificial columns in an integral route solution: cost above any plan
                    continue
            if children is None:
                plan = self.integral_solution(out.values)
                ev = evaluate(self.data, plan)
                if not ev.feasible:
                    raise EvaluationMismatchError(
                        f"setpart: an integral master solution is not a feasible plan: {'; '.join(ev.reasons)}"
                    )
                self.offer(plan)
                if not out.exact:
                    # the LP was not proven optimal: the node is closed but its bound is the parent's
                    self.unproven_bound = min(self.unproven_bound, node.bound)
                continue
            if params.mip_heuristic_time > 0 and (self.nodes == 1 or self.nodes % params.mip_heuristic_every == 0):
                self.mip_heuristic(params.mip_heuristic_time)
                if self.prunes(out.bound):
                    continue
            for child in children:
                child.bound = out.bound
                child.ident = next(counter)
                heapq.heappush(heap, child)
        bound = min(nd.bound for nd in heap) if heap else self.incumbent_cost
        bound = min(bound, self.incumbent_cost, self.unproven_bound)
        if not heap and completed and not math.isfinite(self.unproven_bound):
            return ("optimal" if self.incumbent is not None else "infeasible"), bound
        inc = self.incumbent_cost
        if self.incumbent is not None and inc > 0 and (inc - bound) / abs(inc) <= self.options.gap:
            return "optimal", bound
        return ("feasible" if self.incumbent is not None else "no_solution"), bound


def check_setpart_input(data: ProblemData, options: MilpOptions) -> None:
    """Raise :class:`InputError` for what the set-partitioning solver does not handle."""
    if data.budget is not None and not data.is_nominal:
        raise InputError(
            "formulation 'setpart' supports nominal and box uncertainty; use formulation='strong' for a budget"
        )
    if options.solver.lower() != "highs":
        raise InputError(
            f"formulation 'setpart' solves its LPs with highspy; solver {options.solver!r} is not supported "
            "(use solver='highs' or another formulation)"
        )


def solve_setpart(
    data: ProblemData,
    options: MilpOptions | None = None,
    *,
    initial_solution: Solution | None = None,
    params: SetPartitioningOptions | None = None,
) -> Result:
    """Solve ``data`` exactly by branch-and-price on the route-based set-partitioning model.

    Parameters
    ----------
    data
        The instance: nominal or box uncertainty (``budget=None``, or a budget that leaves
        it nominal), any fleet, with or without ``return_to_depot``.
    options
        Time limit, relative gap (``optimal`` means gap ≤ ``options.gap``) and threads;
        ``options.solver`` must be ``"highs"``.
    initial_solution
        A plan used as the first incumbent and as columns.
    params
        Branch-and-price parameters.

    Returns
    -------
    Result
        ``method="milp"``, ``formulation="setpart"``; the plan re-checked by the evaluator,
        ``bound`` the least bound of the open nodes.

    Raises
    ------
    InputError
        For a budget of uncertainty or a solver other than HiGHS.

    References
    ----------
    Desrochers, Desrosiers & Solomon (1992); Baldacci, Mingozzi & Roberti (2011).
    """
    options = options or MilpOptions()
    params = params or SetPartitioningOptions()
    check_setpart_input(data, options)
    t0 = time.perf_counter()
    common: dict[str, Any] = dict(data=data, method="milp", formulation="setpart", solver="highs")
    reasons = data.infeasibility_reasons()
    if reasons:
        return Result(status="infeasible", runtime_s=time.perf_counter() - t0, message="; ".join(reasons), **common)
    bp = _BranchAndPrice(data, options, params, initial_solution)
    status, bound = bp.run()
    runtime = time.perf_counter() - t0
    m = bp.master
    extra: dict[str, Any] = {
        "nodes": bp.nodes,
        "columns": len(m.routes),
        "root_bound": bp.root_bound,
        "root_time_s": bp.root_time,
        "pricing_calls": m.pricing_calls,
        "pricing_time_s": m.pricing_time,
        "lp_time_s": m.lp_time,
        "arcs": int(m.base_allowed.sum()),
        "ng_size": min(params.ng_size or m.n, m.n),
    }
    if bp.incumbent is None:
        msg = (
            "branch-and-price proved that no plan meets every window and capacity"
            if status == "infeasible"
            else "stopped without finding a feasible plan"
            + (f" (time limit {options.time_limit:g} s)" if options.time_limit else "")
        )
        finite = bound if math.isfinite(bound) else None
        return Result(
            status=status,
            bound=None if status == "infeasible" else finite,
            runtime_s=runtime,  # type: ignore[arg-type]
            message=msg,
            extra=extra,
            **common,
        )
    ev = evaluate(data, bp.incumbent)
    if not ev.feasible:
        raise EvaluationMismatchError(f"setpart returned a plan the evaluator rejects: {'; '.join(ev.reasons)}")
    objective = ev.total_latency
    bound = min(bound, objective)
    msg = "" if status == "optimal" else f"time limit {options.time_limit:g} s reached" if options.time_limit else ""
    return Result(
        status=status,  # type: ignore[arg-type]
        objective=objective,
        bound=bound,
        runtime_s=runtime,
        solution=ev.solution,
        evaluation=ev,
        message=msg,
        extra=extra,
        **common,
    )
