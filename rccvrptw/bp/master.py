"""The restricted master LP of branch-and-price (highspy), its columns and the pricing call.

Columns are routes; a route's cost is its objective at departure 0
(:func:`rccvrptw.bp.costs.route_cost`: for the seed's objective the worst-case latency of
:func:`rccvrptw.schedule.route_latency` on the ``"worst"`` tables), the same float the
labelling (:mod:`rccvrptw.bp.pricing`) accumulates. See :mod:`rccvrptw.bp` for the model.
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from rccvrptw.arcs import eliminate_arcs
from rccvrptw.bp.costs import plan_upper_bound, route_cost, route_costs, term_costs, with_prices
from rccvrptw.bp.cuts import CapacityCut
from rccvrptw.bp.params import BpParams
from rccvrptw.bp.pricing import STATUS_COMPLETE, STATUS_LABEL_LIMIT, ng_neighbourhoods, price_routes
from rccvrptw.bp.route_enumeration import enumerate_routes
from rccvrptw.bp.subset_row import SubsetRowCut
from rccvrptw.highs import match_highs_threads
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import TOLERANCE, tables

__all__ = [
    "MAX_BOUND_STATES",
    "MAX_ROOM_STEPS",
    "MAX_SUBSET_ROWS",
    "REDUCED_COST_TOL",
    "Master",
    "PoolMip",
    "Pricing",
    "load_unit",
    "longest_route",
    "new_highs",
]

log = logging.getLogger(__name__)

#: A priced route enters the master when its reduced cost is below ``−REDUCED_COST_TOL``.
REDUCED_COST_TOL = 1e-6
#: Largest table of completion bounds (entries, 8 bytes each) the pricing computes.
MAX_BOUND_STATES = 4_000_000
#: ``useful`` argument of the labelling that records nothing.
_NOT_RECORDED = np.zeros((1, 1), dtype=np.bool_)
#: Capacity steps of the completion bounds at most (demands are rounded down to the step).
MAX_ROOM_STEPS = 64
#: Subset-row cuts the master holds at most (the labelling's state: two 64-bit words).
MAX_SUBSET_ROWS = 128
#: A subset-row cut whose price ``−σ`` is at most this is left out of the labelling.
_SRC_PRICE_TOL = 1e-9


def longest_route(demand: np.ndarray, capacity: float) -> int:
    """Most customers one route can serve (the smallest demands first), for the completion bounds.

    ``0`` (no bounds) when a demand is negative or not finite, or when the bound table of
    :func:`rccvrptw.bp.pricing.completion_bounds` would exceed :data:`MAX_BOUND_STATES` entries.
    """
    if demand.size == 0 or not np.all(np.isfinite(demand)) or np.any(demand < 0) or not math.isfinite(capacity):
        return 0
    fits = int(np.searchsorted(np.cumsum(np.sort(demand)), capacity + TOLERANCE, side="right"))
    longest = min(fits, demand.size)
    rooms = math.ceil(capacity / load_unit(demand, capacity) - TOLERANCE)
    states = (demand.size + 1) * (rooms + 1) * (longest + 1)
    return longest if states <= MAX_BOUND_STATES else 0


def load_unit(demand: np.ndarray, capacity: float) -> float:
    """The load step of the completion bounds: the demands' greatest common divisor when they are
    integers, coarsened to at most :data:`MAX_ROOM_STEPS` steps of capacity."""
    positive = demand[demand > 0]
    if positive.size == 0:
        return max(capacity, 1.0)
    gcd = float(np.gcd.reduce(positive.astype(np.int64))) if np.all(positive == np.round(positive)) else 0.0
    return max(gcd, capacity / MAX_ROOM_STEPS)


def new_highs(threads: int | None) -> Any:
    """A quiet ``highspy.Highs`` on ``threads`` threads (HiGHS's thread pool matched to them).

    Its constructor writes a banner to the C-level stdout, which is captured.
    """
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


@dataclass(frozen=True)
class PoolMip:
    """The set-partitioning MIP over a list of routes: its best plan (``None``: none found) and
    whether HiGHS proved it optimal over the list (or the list holds no plan)."""

    routes: list[tuple[int, ...]] | None
    proven: bool


@dataclass(frozen=True)
class Pricing:
    """One labelling run: its status, the routes of negative reduced cost and their column costs."""

    status: int
    routes: list[tuple[int, ...]]
    costs: list[float]
    min_reduced_cost: float


class Master:
    """The restricted master LP in highspy, its columns and the pricing around it."""

    def __init__(self, data: ProblemData, params: BpParams) -> None:
        import highspy

        self.highspy = highspy
        self.data = data
        self.params = params
        self.tab = tables(data, "worst")
        n = data.num_customers
        self.n = n
        types = data.vehicle_types
        self.caps = [c for c, _ in types]
        self.capacity = self.caps[0]
        self.fleet_rhs = list(itertools.accumulate(k for _, k in types))
        # thresholds[t]: a route needs a vehicle of capacity >= caps[t] when load > thresholds[t]
        self.thresholds = np.array([*self.caps[1:], -1.0], dtype=np.float64)
        self.K = data.num_vehicles
        #: Term limits (``Objective.limits``): one row ``Σ_r term_r λ_r ≤ limit`` each, after the fleet rows.
        self.limits = dict(data.objective.limits)
        self.limit_costs = [term_costs(data, name) for name in self.limits]
        self.num_rows = n + len(self.caps) + len(self.limits)
        #: Rounded capacity cuts (:mod:`rccvrptw.bp.cuts`), in rows :attr:`cut_rows` (after
        #: ``num_rows``, in the order the cuts of either kind were added).
        self.cuts: list[CapacityCut] = []
        self.cut_rows: list[int] = []
        self._cut_into = np.zeros((0, (n + 1) ** 2), dtype=np.bool_)  # per cut: which flat arcs enter its set
        #: Subset-row cuts (:mod:`rccvrptw.bp.subset_row`), in rows :attr:`subset_row_rows`.
        self.subset_rows: list[SubsetRowCut] = []
        self.subset_row_rows: list[int] = []
        self._src_in = np.zeros((0, n + 1), dtype=np.bool_)  # per cut: its three customers
        self._src_memory = np.zeros((0, n + 1), dtype=np.bool_)  # per cut: its memory
        self.total_rows = self.num_rows
        #: Artificial columns, first in the master: one per customer row, and one in the route
        #: count row (a node's least route count, from count branching, may need routes its
        #: forbidden arcs or a limited term rule out; the artificial keeps every restricted
        #: master feasible, found by hypothesis on an idle-time objective).
        self.artificials = n + 1
        self.count_row = n + len(self.caps) - 1
        self.base_allowed = self._base_arcs()
        self.ng_size = min(params.ng_size or n, n)
        self.ng = ng_neighbourhoods(self.tab.deviated, self.ng_size)
        self.route_costs = route_costs(data)
        #: Cost of an artificial column: above any plan's objective (for the seed's, Σ u_i).
        self.art_cost = (
            10.0 * float(np.sum(self.tab.due[1:])) + 1000.0
            if data.latency_only
            else 10.0 * plan_upper_bound(data) + 1000.0
        )
        self.max_cols = params.columns_per_iteration or max(20, 2 * n)
        #: Most customers on a route, for the pricing's completion bounds (0: none).
        self.longest = (
            longest_route(self.tab.demand[1:], float(self.capacity))
            if params.completion_bounds and not self.route_costs.weighted
            else 0
        )
        self.load_unit = load_unit(self.tab.demand[1:], float(self.capacity))
        self.h = self._empty_master(params.threads)
        self.routes: list[tuple[int, ...]] = []
        self.costs: list[float] = []
        self.route_set: set[tuple[int, ...]] = set()
        self.arc_ids: list[np.ndarray] = []
        self._arc_flat = np.zeros(0, dtype=np.int64)
        self._arc_col = np.zeros(0, dtype=np.int64)
        self._flat_dirty = False
        self.pricing_calls = 0
        self.pricing_time = 0.0
        self.labels = 0
        self.label_limit_hits = 0
        self.lp_solves = 0
        self.lp_time = 0.0

    # ------------------------------------------------------------------ data
    def _base_arcs(self) -> np.ndarray:
        n = self.n
        allowed = np.zeros((n + 1, n + 1), dtype=np.bool_)
        for i, j in eliminate_arcs(self.data).arcs:
            allowed[i, j] = True
        np.fill_diagonal(allowed, False)
        return allowed

    def _empty_master(self, threads: int | None) -> Any:
        """The master with its rows and its artificial columns (:attr:`artificials`)."""
        inf = self.highspy.kHighsInf
        n = self.n
        h = new_highs(threads)
        lower, upper = self.row_bounds()
        empty_i = np.array([], dtype=np.int32)
        h.addRows(self.num_rows, lower, upper, 0, empty_i, empty_i, np.array([], dtype=np.float64))
        idx = np.arange(n, dtype=np.int32)
        h.addCols(n, np.full(n, self.art_cost), np.zeros(n), np.full(n, inf), n, idx, idx, np.ones(n))
        if self.artificials > n:
            start, row = np.zeros(1, dtype=np.int32), np.array([self.count_row], dtype=np.int32)
            h.addCols(1, np.array([self.art_cost]), np.zeros(1), np.full(1, inf), 1, start, row, np.ones(1))
        return h

    def row_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the customer rows (``= 1``), the fleet rows (``≤ M_t``) and the term limits."""
        inf = self.highspy.kHighsInf
        lower = np.array([1.0] * self.n + [-inf] * (len(self.caps) + len(self.limits)))
        upper = np.array([1.0] * self.n + [float(m) for m in self.fleet_rhs] + list(self.limits.values()))
        return lower, upper

    def route_cost(self, route: tuple[int, ...]) -> float | None:
        """Objective of ``route`` at departure 0 (``None`` if it misses a window, the return or the capacity)."""
        cost = route_cost(self.tab, self.route_costs, route, self.capacity)
        return None if math.isinf(cost) else cost

    def fleet_coefficients(self, route: tuple[int, ...]) -> list[int]:
        """Fleet rows the route counts in: those whose capacity threshold its load exceeds."""
        load = float(self.tab.demand[list(route)].sum())
        return [t for t, thr in enumerate(self.thresholds) if load > thr + TOLERANCE]

    def column(self, route: tuple[int, ...]) -> tuple[list[int], list[float]]:
        """Row indices and coefficients of ``route``'s column (visits per customer, fleet rows, term limits)."""
        counts: dict[int, int] = {}
        for v in route:
            counts[v] = counts.get(v, 0) + 1
        index = [v - 1 for v in sorted(counts)]
        value = [float(counts[v]) for v in sorted(counts)]
        for t in self.fleet_coefficients(route):
            index.append(self.n + t)
            value.append(1.0)
        first = self.n + len(self.caps)
        for row, costs in enumerate(self.limit_costs):
            term = route_cost(self.tab, costs, route)
            if term != 0.0:
                index.append(first + row)
                value.append(term)
        return index, value

    # ------------------------------------------------------------------ columns
    def add_routes(self, routes: list[tuple[int, ...]], costs: list[float] | None = None) -> int:
        """Add new routes (duplicates and infeasible routes skipped); returns how many were added."""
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
            rows, coefs = self.column(route)
            path = (0, *route, 0)
            arcs = np.array([a * (n + 1) + b for a, b in itertools.pairwise(path)], dtype=np.int64)
            if self.cuts:  # the cuts' coefficients: arcs of the route into each cut's set
                entering = self._cut_into[:, arcs].sum(axis=1)
                for cut in np.flatnonzero(entering).tolist():
                    rows.append(self.cut_rows[cut])
                    coefs.append(float(entering[cut]))
            if self.subset_rows:  # only cuts with two visits or more of their customers can count
                for cut in np.flatnonzero(self._src_in[:, list(route)].sum(axis=1) >= 2).tolist():
                    coef = self.subset_rows[cut].coefficient(route)
                    if coef:
                        rows.append(self.subset_row_rows[cut])
                        coefs.append(float(coef))
            starts.append(len(index))
            index += rows
            value += coefs
            self.route_set.add(route)
            self.routes.append(route)
            self.costs.append(float(cost))
            self.arc_ids.append(arcs)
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

    def add_cuts(self, cuts: list[CapacityCut]) -> None:
        """Add ``cuts`` as rows over every column (an artificial counts once for its customer)."""
        n1 = self.n + 1
        flat, col = self._flat()
        starts: list[int] = []
        index: list[int] = []
        value: list[float] = []
        for cut in cuts:
            into = cut.arcs_into(n1)
            coef = np.bincount(col, weights=into[flat].astype(np.float64), minlength=len(self.routes))
            cols = np.flatnonzero(coef)
            starts.append(len(index))
            index += [c - 1 for c in sorted(cut.customers)]  # the customers' artificial columns
            index += (cols + self.artificials).tolist()
            value += [1.0] * len(cut.customers) + coef[cols].tolist()
            self.cuts.append(cut)
            self.cut_rows.append(self.total_rows)
            self.total_rows += 1
            self._cut_into = np.vstack([self._cut_into, into[None, :]])
        if cuts:
            inf = self.highspy.kHighsInf
            self.h.addRows(
                len(cuts),
                np.array([float(c.rhs) for c in cuts]),
                np.full(len(cuts), inf),
                len(index),
                np.array(starts, dtype=np.int32),
                np.array(index, dtype=np.int32),
                np.array(value, dtype=np.float64),
            )

    def add_subset_row_cuts(self, cuts: list[SubsetRowCut]) -> None:
        """Add subset-row ``cuts`` as ``≤ 1`` rows over every column (the artificials' coefficient is 0)."""
        n1 = self.n + 1
        flat, col = self._flat()
        heads = flat % n1  # the node each arc enters: the route's customers, then the depot
        starts: list[int] = []
        index: list[int] = []
        value: list[float] = []
        for cut in cuts:
            inside = np.zeros(n1, dtype=np.bool_)
            inside[list(cut.customers)] = True
            memory = np.zeros(n1, dtype=np.bool_)
            memory[list(cut.memory)] = True
            visits = np.bincount(col, weights=inside[heads].astype(np.float64), minlength=len(self.routes))
            starts.append(len(index))
            for c in np.flatnonzero(visits >= 2).tolist():  # fewer visits: coefficient 0
                coef = cut.coefficient(self.routes[c])
                if coef:
                    index.append(c + self.artificials)
                    value.append(float(coef))
            self.subset_rows.append(cut)
            self.subset_row_rows.append(self.total_rows)
            self.total_rows += 1
            self._src_in = np.vstack([self._src_in, inside[None, :]])
            self._src_memory = np.vstack([self._src_memory, memory[None, :]])
        if cuts:
            self.h.addRows(
                len(cuts),
                np.full(len(cuts), -self.highspy.kHighsInf),
                np.ones(len(cuts)),
                len(index),
                np.array(starts, dtype=np.int32),
                np.array(index, dtype=np.int32),
                np.array(value, dtype=np.float64),
            )

    def subset_row_state(self, duals: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The labelling's subset-row arguments on ``duals``: ``(visit, memory, price)``.

        Only the cuts of price ``−σ > 0`` are active (a cut added after these duals were
        computed was not in that LP: its dual is 0); none gives zero-width arrays.
        """
        n1 = self.n + 1
        rows = np.array(self.subset_row_rows, dtype=np.int64)
        known = rows < duals.shape[0]
        price = np.zeros(len(rows))
        price[known] = -duals[rows[known]]
        active = np.flatnonzero(price > _SRC_PRICE_TOL)
        words = -(-active.size // 64)
        visit = np.zeros((n1, words), dtype=np.uint64)
        memory = np.zeros((n1, words), dtype=np.uint64)
        for bit, cut in enumerate(active.tolist()):
            mask = np.uint64(1) << np.uint64(bit % 64)
            visit[self._src_in[cut], bit // 64] |= mask
            memory[self._src_memory[cut], bit // 64] |= mask
        out = np.zeros(64 * words)
        out[: active.size] = price[active]
        return visit, memory, out

    def arc_prices(self, duals: np.ndarray) -> np.ndarray:
        """``prices[i, j]``: the customer row's dual of ``j`` plus the duals of the cuts ``i → j`` enters."""
        n = self.n
        prices = np.zeros((n + 1, n + 1))
        prices[:, 1:] = duals[:n]
        # cuts added after these duals were computed were not in that LP: their dual is 0
        rows = np.array(self.cut_rows, dtype=np.int64)
        known = int(np.sum(rows < duals.shape[0]))  # rows grow with the cuts: a prefix is known
        if known:
            mu = np.maximum(duals[rows[:known]], 0.0)  # >= 0; round-off dropped
            prices += (mu @ self._cut_into[:known]).reshape(n + 1, n + 1)
        return prices

    def _flat(self) -> tuple[np.ndarray, np.ndarray]:
        if self._flat_dirty:
            self._arc_flat = np.concatenate(self.arc_ids) if self.arc_ids else np.zeros(0, dtype=np.int64)
            self._arc_col = np.repeat(np.arange(len(self.arc_ids), dtype=np.int64), [len(a) for a in self.arc_ids])
            self._flat_dirty = False
        return self._arc_flat, self._arc_col

    def column_allowed(self, forbidden_mask: np.ndarray) -> np.ndarray:
        """Per route column: uses no forbidden arc."""
        flat, col = self._flat()
        bad = np.bincount(col, weights=forbidden_mask.ravel()[flat].astype(np.float64), minlength=len(self.routes))
        return bad == 0

    def arc_flows(self, values: np.ndarray) -> np.ndarray:
        """``x_ij = Σ_r λ_r [i→j ∈ r]`` as an ``(n+1, n+1)`` matrix."""
        flat, col = self._flat()
        n1 = self.n + 1
        flows = np.bincount(flat, weights=values[col], minlength=n1 * n1)
        return flows.reshape(n1, n1)

    # ------------------------------------------------------------------ node setup and LP
    def set_node(self, forbidden_arcs: frozenset[tuple[int, int]], count_lo: int, count_hi: int) -> np.ndarray:
        """Apply a node's branching decisions to the master; returns the allowed-arc matrix.

        Columns using a forbidden arc are fixed at 0; the route count lies in
        ``[count_lo, count_hi]``.
        """
        n1 = self.n + 1
        forbidden = np.zeros((n1, n1), dtype=np.bool_)
        for i, j in forbidden_arcs:
            forbidden[i, j] = True
        ncols = len(self.routes)
        if ncols:
            ok = self.column_allowed(forbidden)
            inf = self.highspy.kHighsInf
            idx = np.arange(self.artificials, self.artificials + ncols, dtype=np.int32)
            self.h.changeColsBounds(ncols, idx, np.zeros(ncols), np.where(ok, inf, 0.0))
        lo = -self.highspy.kHighsInf if count_lo <= 0 else float(count_lo)
        self.h.changeRowBounds(self.count_row, lo, float(min(count_hi, self.fleet_rhs[-1])))
        return self.base_allowed & ~forbidden

    def solve_lp(self) -> tuple[bool, float, np.ndarray, np.ndarray]:
        """Solve the restricted master; returns (ok, value, primal values, row duals).

        When HiGHS ends without optimality from the previous basis (status ``kUnknown`` was
        seen on rc_202.1 with idle time weighed in, after hundreds of nodes), the LP is solved
        once more from scratch before the node is given up.
        """
        t0 = time.perf_counter()
        self.h.run()
        status = self.h.getModelStatus()
        if status != self.highspy.HighsModelStatus.kOptimal:
            log.debug("bp: master LP status %s; solving it again from scratch", status)
            self.h.clearSolver()
            self.h.run()
            status = self.h.getModelStatus()
        self.lp_time += time.perf_counter() - t0
        self.lp_solves += 1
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
            self.h.run()
        finally:
            self.h.setOptionValue("simplex_iteration_limit", hs.kHighsIInf)
        self.lp_time += time.perf_counter() - t0
        self.lp_solves += 1
        status = self.h.getModelStatus()
        if status in (hs.HighsModelStatus.kOptimal, hs.HighsModelStatus.kIterationLimit):
            return float(self.h.getInfo().objective_function_value)
        return math.inf

    def price(self, duals: np.ndarray, allowed: np.ndarray, exact: bool, deadline: float) -> Pricing:
        """Run the labelling on the master's duals (``exact``: dominance with the ng memory)."""
        return self._label(duals, allowed, exact, deadline, 0.0, _NOT_RECORDED)

    def fix_arcs(self, duals: np.ndarray, allowed: np.ndarray, gap: float, deadline: float) -> int:
        """Remove from every node's arcs those that no route of reduced cost below ``gap`` uses.

        Valid at the root once its column generation has converged (no column of negative
        reduced cost): a plan using such an arc costs at least the LP value plus ``gap``. Returns
        how many arcs were removed (0 when the labelling did not complete).
        """
        useful = np.zeros_like(allowed)
        out = self._label(duals, allowed, True, deadline, gap, useful)
        if out.status != STATUS_COMPLETE or out.min_reduced_cost < -REDUCED_COST_TOL:
            return 0
        removed = int(np.sum(self.base_allowed & ~useful))
        self.base_allowed &= useful
        return removed

    def _label(
        self, duals: np.ndarray, allowed: np.ndarray, exact: bool, deadline: float, threshold: float, useful: np.ndarray
    ) -> Pricing:
        n = self.n
        on_arcs = self.arc_prices(duals)
        penalties = -np.asarray(duals[n : n + len(self.caps)], dtype=np.float64)
        # duals of the capacity rows are <= 0; clip round-off so the load dominance holds
        penalties[:-1] = np.maximum(penalties[:-1], 0.0)
        costs = self.route_costs
        if self.limits:  # duals of the limit rows are <= 0: each prices its term at -dual
            first = n + len(self.caps)
            prices = {name: max(0.0, -float(duals[first + k])) for k, name in enumerate(self.limits)}
            costs = with_prices(costs, self.data, prices)
        src_visit, src_memory, src_price = self.subset_row_state(duals)
        t0 = time.perf_counter()
        status, routes, lengths, rcs, priced, min_rc, labels = price_routes(
            self.tab,
            costs,
            float(self.capacity),
            on_arcs,
            self.thresholds,
            penalties,
            allowed,
            self.ng,
            exact,
            int(self.max_cols),
            int(self.params.max_labels),
            float(deadline),
            int(self.longest),
            float(self.load_unit),
            float(threshold),
            useful,
            src_visit,
            src_memory,
            src_price,
        )
        self.pricing_time += time.perf_counter() - t0
        self.pricing_calls += 1
        self.labels += int(labels)
        self.label_limit_hits += int(status == STATUS_LABEL_LIMIT)
        keep = [r for r in range(routes.shape[0]) if rcs[r] < -REDUCED_COST_TOL]
        out = [tuple(int(v) for v in routes[r, : lengths[r]]) for r in keep]
        if self.limits:  # the labelling's costs include the limits' prices: a column's cost does not
            column_costs = [route_cost(self.tab, self.route_costs, route) for route in out]
        else:
            column_costs = [float(priced[r]) for r in keep]
        return Pricing(int(status), out, column_costs, float(min_rc))

    def solve_as_mip(self, seconds: float, gap: float) -> list[tuple[int, ...]] | None:
        """The master as a MIP over the elementary columns generated (no branching decisions).

        Returns the routes of the best plan HiGHS finds within ``seconds``, or ``None``.
        """
        cols = [c for c, r in enumerate(self.routes) if len(set(r)) == len(r)]
        pool = self.solve_pool([self.routes[c] for c in cols], [self.costs[c] for c in cols], seconds, gap)
        return pool.routes

    def enumerate_routes(
        self, duals: np.ndarray, allowed: np.ndarray, gap: float, max_routes: int, deadline: float
    ) -> tuple[int, list[tuple[int, ...]], list[float], list[float]]:
        """Every elementary route of reduced cost below ``gap`` on ``duals`` (the seed's objective),
        up to dominance (:mod:`rccvrptw.bp.route_enumeration`): ``(status, routes, costs,
        reduced costs)``, the list complete only with ``STATUS_COMPLETE``."""
        penalties = -np.asarray(duals[self.n : self.n + len(self.caps)], dtype=np.float64)
        penalties[:-1] = np.maximum(penalties[:-1], 0.0)
        t0 = time.perf_counter()
        status, routes, lengths, rcs, costs, labels = enumerate_routes(
            self.tab,
            float(self.capacity),
            self.arc_prices(duals),
            self.thresholds,
            penalties,
            allowed,
            float(gap),
            int(max_routes),
            int(self.params.max_labels),
            float(deadline),
            int(self.longest),
            float(self.load_unit),
        )
        self.pricing_time += time.perf_counter() - t0
        self.labels += int(labels)
        out = [tuple(int(v) for v in routes[r, : lengths[r]]) for r in range(routes.shape[0])]
        return int(status), out, [float(c) for c in costs], [float(r) for r in rcs]

    def solve_pool(
        self,
        routes: list[tuple[int, ...]],
        costs: list[float],
        seconds: float,
        gap: float,
        budget: tuple[list[float], float] | None = None,
    ) -> PoolMip:
        """The set-partitioning MIP over ``routes`` (the master's rows, no branching decisions).

        ``budget = (reduced costs, limit)`` adds the row ``Σ_r rc_r x_r ≤ limit`` and solves
        without HiGHS's presolve, which on 86 777 enumerated routes of rc_203.2 took 206 s
        past a time limit of 28 s (its presolve does not check the clock); without it, 7 s.
        """
        hs = self.highspy
        h = new_highs(self.params.threads)
        h.setOptionValue("time_limit", max(float(seconds), 0.0))
        h.setOptionValue("mip_rel_gap", float(gap))
        lower, upper = self.row_bounds()
        if budget is not None:
            h.setOptionValue("presolve", "off")
            lower = np.append(lower, -hs.kHighsInf)
            upper = np.append(upper, budget[1])
        starts: list[int] = []
        index: list[int] = []
        value: list[float] = []
        for r, route in enumerate(routes):
            rows, coefs = self.column(route)
            if budget is not None:
                rows.append(len(lower) - 1)
                coefs.append(budget[0][r])
            starts.append(len(index))
            index += rows
            value += coefs
        k = len(routes)
        empty_i = np.array([], dtype=np.int32)
        h.addRows(len(lower), lower, upper, 0, empty_i, empty_i, np.array([], dtype=np.float64))
        h.addCols(
            k,
            np.array(costs, dtype=np.float64),
            np.zeros(k),
            np.ones(k),
            len(index),
            np.array(starts, dtype=np.int32),
            np.array(index, dtype=np.int32),
            np.array(value, dtype=np.float64),
        )
        h.changeColsIntegrality(k, np.arange(k, dtype=np.int32), np.array([hs.HighsVarType.kInteger] * k))
        h.run()
        status = h.getModelStatus()
        proven = status in (hs.HighsModelStatus.kOptimal, hs.HighsModelStatus.kInfeasible)
        plan = None
        if h.getInfo().primal_solution_status == 2:  # kSolutionStatusFeasible
            x = np.asarray(h.getSolution().col_value)
            plan = [routes[c] for c in range(k) if x[c] > 0.5]
        return PoolMip(plan, proven)
