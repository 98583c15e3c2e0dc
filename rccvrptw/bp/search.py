"""The branch-and-price tree: column generation per node, branching, incumbents, the bound.

Nodes are explored best bound first. A node's bound is its LP value at convergence of the
column generation, raised during it by the Lagrangian bound ``LP + K·min(0, min reduced cost)``
whenever an exact pricing run completes. A node whose pricing stopped at the label limit keeps
its parent's bound, and is never counted as proven: when such a node is closed by an integral
LP, its bound stays in the global bound (``BranchAndPrice.unproven_bound``), so the run
cannot be reported optimal unless the incumbent meets that bound within the gap.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import resource
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from rccvrptw.bp.costs import plan_upper_bound
from rccvrptw.bp.cuts import separate_capacity_cuts
from rccvrptw.bp.master import MAX_SUBSET_ROWS, REDUCED_COST_TOL, Master, PoolMip
from rccvrptw.bp.params import BpParams
from rccvrptw.bp.pricing import STATUS_COMPLETE
from rccvrptw.bp.subset_row import separate_subset_row_cuts
from rccvrptw.errors import EvaluationMismatchError
from rccvrptw.evaluate import Solution, evaluate
from rccvrptw.methods import PlanSearch
from rccvrptw.problem import ProblemData
from rccvrptw.progress import ProgressTable
from rccvrptw.schedule import IMPROVEMENT, TOLERANCE

__all__ = ["BranchAndPrice", "SearchStatus"]

log = logging.getLogger("rccvrptw.bp")

#: LP values closer than this to an integer are integral (route counts, arc flows).
INTEGRALITY_TOL = 1e-6
#: Absolute floor of the pruning gap (a node is pruned when it cannot improve by more).
ABSOLUTE_GAP = 1e-9
#: Least bound gain credited to a strong-branching child, and the cap of one gain.
_MIN_GAIN, _MAX_GAIN = 1e-6, 1e12
#: Cuts added per separation round at most, and in all at most this factor times ``n``.
MAX_CUTS_PER_ROUND, MAX_CUTS_FACTOR = 20, 5
#: Subset-row cuts per separation round at most, and in all at most this factor times ``n``
#: (and :data:`~rccvrptw.bp.master.MAX_SUBSET_ROWS`).
MAX_SUBSET_ROWS_PER_ROUND, MAX_SUBSET_ROWS_FACTOR = 20, 2
#: A node stops separating subset-row cuts once a round of them raised its LP value by at
#: most this fraction (of ``max(1, |value|)``): the bound has tailed off.
SUBSET_ROW_TAILING = 1e-6
#: Arc fixing is tried when the incumbent is within this fraction of the root LP, with at most
#: this share of the time left (or these seconds without a time limit).
FIXING_GAP, FIXING_SHARE, FIXING_SECONDS = 0.02, 0.1, 60.0
#: Route enumeration is tried when the incumbent is within this fraction of the root LP (and
#: the gap has halved since the last attempt); it lists at most this many routes, in at most
#: this share of the time left, and their MIP gets at most the second share.
ENUMERATION_GAP, ENUMERATION_ROUTES = 0.01, 100_000
ENUMERATION_SHARE, POOL_SHARE, ENUMERATION_SECONDS = 0.1, 0.5, 60.0
#: A dive at the root takes at most this share of the time left (these seconds without a limit).
DIVING_SHARE, DIVING_SECONDS = 0.1, 60.0
#: The plan search (``BpParams.plan_search``) first runs once the search has taken this many
#: seconds, then each time the elapsed time has doubled, for this share of the time spent so
#: far (at most :data:`PLAN_SEARCH_LEFT` of the time left); runs shorter than
#: :data:`PLAN_SEARCH_LEAST` seconds are skipped. Searches that end sooner never pay for it.
PLAN_SEARCH_AFTER, PLAN_SEARCH_SHARE, PLAN_SEARCH_LEFT, PLAN_SEARCH_LEAST = 10.0, 0.2, 0.5, 0.5
#: Seconds between progress lines.
_PROGRESS_EVERY = 5.0

SearchStatus = Literal["optimal", "feasible", "infeasible", "no_solution"]


@dataclass(order=True)
class _Node:
    bound: float
    ident: int
    forbidden: frozenset[tuple[int, int]] = field(compare=False)
    count_lo: int = field(compare=False)
    count_hi: int = field(compare=False)
    depth: int = field(compare=False, default=0)

    def child(
        self, forbidden: frozenset[tuple[int, int]] | None = None, lo: int | None = None, hi: int | None = None
    ) -> _Node:
        """A child with the given decisions replaced (bound and identity set when queued)."""
        return _Node(
            self.bound,
            0,
            self.forbidden if forbidden is None else forbidden,
            self.count_lo if lo is None else lo,
            self.count_hi if hi is None else hi,
            self.depth + 1,
        )


@dataclass
class _NodeOutcome:
    bound: float  # valid lower bound of the node (LP value at convergence, or parent's)
    solved: bool  # column generation converged (bound is the node's LP bound)
    values: np.ndarray | None = None  # λ of the route columns at the final LP
    artificial: float = 0.0  # total artificial value in the final LP
    count_artificial: float = 0.0  # the count artificial's share of the route count row (term limits)
    exact: bool = True  # False when the pricing hit its label limit: ``bound`` is the parent's


class BranchAndPrice:
    """Best-bound branch-and-price over :class:`~rccvrptw.bp.master.Master`.

    Parameters
    ----------
    data
        A nominal or box instance.
    params
        The options.
    deadline
        ``time.perf_counter()`` value at which to stop (``inf``: none).
    start
        A plan used as the first incumbent and as columns.
    table
        Where to print progress rows (``display``); without one, progress goes to the
        debug log.
    plan_search
        A heuristic re-run from the incumbent as the search's time grows
        (``BpParams.plan_search``, :meth:`search_plans`).
    """

    def __init__(
        self,
        data: ProblemData,
        params: BpParams,
        deadline: float,
        start: Solution | None,
        *,
        table: ProgressTable | None = None,
        plan_search: PlanSearch | None = None,
    ) -> None:
        self.data = data
        self.params = params
        self.t0 = time.perf_counter()
        self.deadline = deadline
        self.table = table
        self.master = Master(data, params)
        if data.latency_only:
            # every plan costs at most Σ u_i (each start within its window, up to the tolerance)
            slack = (data.num_customers + 1) * TOLERANCE
            self.plan_bound = float(np.sum(data.due[1:])) + slack
        else:
            self.plan_bound = plan_upper_bound(data)
        self.incumbent: Solution | None = None
        self.incumbent_cost = math.inf
        self.lower = -math.inf
        self.history: list[tuple[float, float, float]] = []
        self.nodes = 0
        self.root_bound: float | None = None
        self.root_time: float | None = None
        # least bound of nodes closed without a proven LP bound (pricing label limit)
        self.unproven_bound = math.inf
        self.stop_reason = "optimal"
        self.arcs_fixed = 0  # arcs removed by reduced-cost fixing
        self.root_duals: tuple[float, np.ndarray, np.ndarray] | None = None  # the converged root's LP
        self.fixed_at_gap = math.inf  # the gap of the last fixing attempt
        self.enumerated_at_gap = math.inf  # the gap of the last enumeration attempt
        self.routes_enumerated = 0  # routes of the last complete enumeration
        self.closed = False  # the route enumeration's MIP proved the incumbent optimal
        self.diving = False  # a dive's column generation is running (its LPs are not the tree's)
        self.lp_failure = ""  # HiGHS's status when a restricted master LP was not solved
        self.plan_search = plan_search if params.plan_search else None
        self.next_plan_search = PLAN_SEARCH_AFTER  # elapsed seconds of the next plan search
        self.plan_searches = 0
        self.plan_search_time = 0.0
        self.plan_search_improvements = 0
        self.master.add_routes([(i,) for i in range(1, data.num_customers + 1)])
        if start is not None:
            self.offer(start)
            self.master.add_routes([tuple(r) for r in start.routes])

    # ------------------------------------------------------------------ incumbent and bound
    def offer(self, solution: Solution) -> bool:
        """Make ``solution`` the incumbent when it is feasible and cheaper."""
        ev = evaluate(self.data, solution)
        if ev.feasible and ev.objective < self.incumbent_cost - IMPROVEMENT:
            self.incumbent = ev.solution
            self.incumbent_cost = ev.objective
            log.debug("bp: incumbent %.4f at %.2f s", self.incumbent_cost, self.elapsed())
            self.progress(0, force=True)
            self._record()
            return True
        return False

    def master_cost(self, solution: Solution) -> float:
        """Cost of ``solution`` as the master prices its columns (``inf`` if a route is infeasible)."""
        costs = [self.master.route_cost(tuple(r)) for r in solution.routes if r]
        return math.inf if None in costs else float(sum(c for c in costs if c is not None))

    def elapsed(self) -> float:
        """Seconds since the search started."""
        return time.perf_counter() - self.t0

    def _record(self) -> None:
        self.history.append((self.elapsed(), min(self.lower, self.incumbent_cost), self.incumbent_cost))

    def _raise_lower(self, bound: float) -> None:
        bound = min(bound, self.unproven_bound)
        if bound > self.lower:
            self.lower = bound
            self._record()

    def prunes(self, bound: float) -> bool:
        """True when a node of this bound cannot improve the incumbent beyond the gap."""
        if not math.isfinite(self.incumbent_cost):
            return bound > self.plan_bound
        return bound >= self.incumbent_cost - max(self.params.gap * abs(self.incumbent_cost), ABSOLUTE_GAP)

    # ------------------------------------------------------------------ column generation
    def column_generation(self, node: _Node) -> _NodeOutcome:
        """Solve ``node``'s LP by column generation (heuristic pricing first, then exact)."""
        m = self.master
        allowed = m.set_node(node.forbidden, node.count_lo, node.count_hi)
        bound = node.bound
        k_node = min(node.count_hi, m.K)
        before_cuts = -math.inf  # the converged LP value when subset-row cuts were last added here
        while True:
            if not self.diving:
                self.search_plans(node)
            if time.perf_counter() >= self.deadline or self.prunes(bound):
                return _NodeOutcome(bound, False)
            ok, value, primal, duals = m.solve_lp()
            if not ok:
                # with the artificial columns the master is always feasible; treat as a failure
                self.lp_failure = str(m.h.getModelStatus())
                log.warning("bp: restricted master LP not solved to optimality (%s)", self.lp_failure)
                return _NodeOutcome(bound, False)
            quick = m.price(duals, allowed, False, self.deadline)
            if quick.routes and m.add_routes(quick.routes, quick.costs):
                continue
            exact = m.price(duals, allowed, True, self.deadline)
            if exact.status == STATUS_COMPLETE:
                bound = max(bound, value + k_node * min(0.0, exact.min_reduced_cost))
                if self.prunes(bound):
                    return _NodeOutcome(bound, False)
            if exact.routes and m.add_routes(exact.routes, exact.costs):
                continue
            if exact.status == STATUS_COMPLETE and self._add_capacity_cuts(primal):
                continue  # robust cuts first
            if exact.status == STATUS_COMPLETE and value > before_cuts + self._tail(value):  # noqa: SIM102
                if self._add_subset_row_cuts(primal):
                    before_cuts = value
                    continue
            at_root = self.nodes == 1 and not self.diving
            if exact.status == STATUS_COMPLETE and at_root and exact.min_reduced_cost >= -REDUCED_COST_TOL:
                self.root_duals = (value, duals.copy(), allowed.copy())
            n = m.artificials
            art = float(np.sum(primal[:n]))
            extra = float(primal[m.n]) if n > m.n else 0.0
            if exact.status != STATUS_COMPLETE:
                if time.perf_counter() >= self.deadline:
                    return _NodeOutcome(bound, False)
                log.warning("bp: pricing stopped at %d labels; node bound not proven", self.params.max_labels)
                return _NodeOutcome(bound, True, primal[n:], art, exact=False, count_artificial=extra)
            return _NodeOutcome(bound, True, primal[n:], art, count_artificial=extra)

    @staticmethod
    def _tail(value: float) -> float:
        """Least LP gain of a round of subset-row cuts for the node to separate more."""
        return SUBSET_ROW_TAILING * max(1.0, abs(value))

    def _add_subset_row_cuts(self, primal: np.ndarray) -> bool:
        """Separate subset-row cuts on the LP solution ``primal``; whether any was added.

        Called once a node's column generation has converged and no capacity cut is violated,
        and again only while each round raises the node's LP value by more than
        :data:`SUBSET_ROW_TAILING` (relative). As for the capacity cuts, the tree looks for
        them only when the root found some.
        """
        m = self.master
        most = min(MAX_SUBSET_ROWS, MAX_SUBSET_ROWS_FACTOR * m.n) - len(m.subset_rows)
        if not self.params.subset_row_cuts or most <= 0 or (self.nodes > 1 and not m.subset_rows):
            return False
        known = frozenset(c.customers for c in m.subset_rows)
        values = primal[m.artificials :]
        cuts = separate_subset_row_cuts(
            m.routes, values, m.n, max_cuts=min(MAX_SUBSET_ROWS_PER_ROUND, most), known=known
        )
        m.add_subset_row_cuts(cuts)
        if cuts:
            total = len(m.subset_rows)
            log.debug("bp: %d subset-row cuts added (%d in all) at %.2f s", len(cuts), total, self.elapsed())
        return bool(cuts)

    def _add_capacity_cuts(self, primal: np.ndarray) -> bool:
        """Separate rounded capacity cuts on the LP solution ``primal``; whether any was added.

        Every node separates once the root has found a cut; when the root's LPs violated none,
        the rest of the tree does not look (on the 30 RC2 instances none is found, and the
        separation at every node cost about 15 % of the time).
        """
        m = self.master
        if not self.params.capacity_cuts or len(m.cuts) >= MAX_CUTS_FACTOR * m.n:
            return False
        if self.nodes > 1 and not m.cuts:
            return False  # the root's LPs violated none: the tree does not look for them either
        flows = m.arc_flows(primal[m.artificials :])
        known = frozenset(c.customers for c in m.cuts)
        cuts = separate_capacity_cuts(flows, m.tab.demand, float(max(m.caps)), max_cuts=MAX_CUTS_PER_ROUND, known=known)
        m.add_cuts(cuts)
        return bool(cuts)

    def fix_arcs(self) -> None:
        """Reduced-cost arc fixing on the converged root's duals, when the incumbent's gap to the
        root LP is small (:data:`FIXING_GAP`) and has at least halved since the last attempt.

        Valid for the whole tree: every route has a reduced cost ``≥ 0`` on those duals, so a
        plan costs at least the root LP plus the reduced cost of each of its routes. One
        attempt takes at most :data:`FIXING_SHARE` of the time left.
        """
        gap = self._root_gap(FIXING_GAP, self.fixed_at_gap)
        if not self.params.arc_fixing or gap <= 0.0:
            return
        assert self.root_duals is not None
        _value, duals, allowed = self.root_duals
        self.fixed_at_gap = gap
        now = time.perf_counter()
        deadline = self._share(FIXING_SHARE, FIXING_SECONDS)
        removed = self.master.fix_arcs(duals, allowed & self.master.base_allowed, gap, deadline)
        self.arcs_fixed += removed
        log.debug("bp: %d arcs fixed (gap %.4f) in %.2f s", removed, gap, time.perf_counter() - now)

    def _root_gap(self, share: float, last: float) -> float:
        """``incumbent − root LP`` less the pruning tolerance when it is below ``share`` of the
        root LP and at most half ``last``; else 0 (also without a converged root or an incumbent)."""
        if self.root_duals is None or not math.isfinite(self.incumbent_cost):
            return 0.0
        value = self.root_duals[0]
        inc = self.incumbent_cost
        gap = inc - value - max(self.params.gap * abs(inc), ABSOLUTE_GAP)
        return gap if 0.0 < gap <= share * abs(value) and gap <= 0.5 * last else 0.0

    def _share(self, share: float, seconds: float) -> float:
        """The deadline of a step that may take ``share`` of the time left (``seconds`` without a limit)."""
        now = time.perf_counter()
        if math.isfinite(self.deadline):
            return min(self.deadline, now + share * max(0.0, self.deadline - now))
        return now + seconds

    def enumerate_routes(self) -> None:
        """List every route whose reduced cost on the root's duals is below ``incumbent − root
        LP`` (:mod:`rccvrptw.bp.route_enumeration`) and solve the set-partitioning MIP over them.

        A plan cheaper than the incumbent uses only such routes, so when the list is complete
        and HiGHS proves the MIP, its plan or the incumbent is optimal and the search is
        :attr:`closed`. Tried when the gap is within :data:`ENUMERATION_GAP` of the root LP and
        has halved since the last attempt; for the seed's objective with completion bounds.
        """
        m = self.master
        gap = self._root_gap(ENUMERATION_GAP, self.enumerated_at_gap)
        if not self.params.route_enumeration or gap <= 0.0 or m.longest == 0 or m.limits:
            return
        assert self.root_duals is not None
        self.enumerated_at_gap = gap
        _value, duals, allowed = self.root_duals
        t0, labels = time.perf_counter(), m.labels
        tolerance = m.K * REDUCED_COST_TOL  # every other route of the plan may be this far below 0
        status, routes, costs, reduced = m.enumerate_routes(
            duals, allowed & m.base_allowed, gap + tolerance, ENUMERATION_ROUTES,
            self._share(ENUMERATION_SHARE, ENUMERATION_SECONDS),
        )  # fmt: skip
        log.debug(
            "bp: %d routes enumerated (status %d, gap %.4f, %d labels) in %.2f s",
            len(routes), status, gap, m.labels - labels, time.perf_counter() - t0,
        )  # fmt: skip
        if status != STATUS_COMPLETE:
            return
        self.routes_enumerated = len(routes)
        seconds = self._share(POOL_SHARE, ENUMERATION_SECONDS) - time.perf_counter()
        # a plan below the incumbent also has its routes' reduced costs sum below the gap
        budget = (reduced, gap + tolerance)
        pool = m.solve_pool(routes, costs, seconds, self.params.gap, budget) if routes else PoolMip(None, True)
        if pool.routes is not None:
            self.offer(Solution(pool.routes))
        if pool.proven:
            # every plan cheaper than the incumbent by more than the gap was in the MIP
            self.closed = True
            self.unproven_bound = math.inf

    # ------------------------------------------------------------------ heuristics
    def mip_heuristic(self, seconds: float) -> None:
        """Solve the master as a MIP over the generated columns; offer its plan."""
        seconds = min(seconds, self.deadline - time.perf_counter())
        if seconds <= 0.05 or not self.master.routes:
            return
        routes = self.master.solve_as_mip(seconds, self.params.gap)
        if routes is not None:
            self.offer(Solution(routes))

    def search_plans(self, node: _Node) -> None:
        """Run the plan search from the incumbent when the elapsed time has reached its next
        checkpoint (:data:`PLAN_SEARCH_AFTER`, then doubling); offer what it finds and add
        its routes as columns (fixed at 0 where they use an arc ``node`` forbids).

        Called between the LPs of a node's column generation, so that a long root gets it too."""
        now = self.elapsed()
        if self.plan_search is None or self.incumbent is None or now < self.next_plan_search:
            return
        self.next_plan_search = 2.0 * now
        seconds = PLAN_SEARCH_SHARE * now
        if math.isfinite(self.deadline):
            seconds = min(seconds, PLAN_SEARCH_LEFT * (self.deadline - time.perf_counter()))
        if seconds < PLAN_SEARCH_LEAST:
            return
        t0 = time.perf_counter()
        self.plan_searches += 1
        found = self.plan_search(self.incumbent, seconds, self.plan_searches)
        self.plan_search_time += time.perf_counter() - t0
        if found is not None and self.offer(found):
            self.plan_search_improvements += 1
            if self.master.add_routes([tuple(r) for r in found.routes]):
                self.master.set_node(node.forbidden, node.count_lo, node.count_hi)
        log.debug("bp: plan search of %.2f s, incumbent %.4f", time.perf_counter() - t0, self.incumbent_cost)

    def dive(self, node: _Node, values: np.ndarray) -> None:
        """Fix the route of the largest fractional λ (all its arcs forced), re-run the column
        generation, repeat until the LP is integral (a plan offered) or dearer than the incumbent.

        Takes at most :data:`DIVING_SHARE` of the time left; the dive's nodes are not part of
        the tree, and their LPs raise no bound.
        """
        m = self.master
        saved, self.diving = self.deadline, True
        self.deadline = self._share(DIVING_SHARE, DIVING_SECONDS)
        try:
            for _ in range(m.n):
                fractional = np.flatnonzero((values > INTEGRALITY_TOL) & (values < 1.0 - INTEGRALITY_TOL))
                if fractional.size == 0:
                    if values.size and not np.any(values > 1.0 + INTEGRALITY_TOL):
                        self.offer(self.integral_solution(values))
                    return
                route = m.routes[int(fractional[np.argmax(values[fractional])])]
                node = node.child(forbidden=self._forced(node, route))
                out = self.column_generation(node)
                if not out.solved or out.values is None or out.artificial > INTEGRALITY_TOL:
                    return
                values = out.values
        finally:
            self.deadline, self.diving = saved, False
            self.lp_failure = ""

    def _forced(self, node: _Node, route: tuple[int, ...]) -> frozenset[tuple[int, int]]:
        """``node``'s forbidden arcs and those that forcing every arc of ``route`` forbids."""
        force = set(node.forbidden)
        for i, j in itertools.pairwise((0, *route, 0)):
            force |= self._arc_children(node, i, j)[1].forbidden
        return frozenset(force)

    # ------------------------------------------------------------------ branching
    def branch(self, node: _Node, values: np.ndarray, count_artificial: float = 0.0) -> list[_Node] | None:
        """Children of ``node``, or ``None`` when its LP solution is integral.

        First on the number of routes when fractional, then on the arc flow closest to ½
        (the best of ``strong_branching`` candidates by their children's LP gains).
        """
        m = self.master
        count = float(values.sum()) + count_artificial  # the count row's activity (its bounds are the node's)
        if abs(count - round(count)) > INTEGRALITY_TOL:
            return [node.child(hi=math.floor(count)), node.child(lo=math.ceil(count))]
        flows = m.arc_flows(values)
        frac = np.abs(flows - np.round(flows))
        if frac.max() <= INTEGRALITY_TOL:
            return None
        score = np.where(frac > INTEGRALITY_TOL, np.abs(flows - 0.5), np.inf).ravel()
        width = max(1, self.params.strong_branching)
        arcs = [
            divmod(int(a), m.n + 1)
            for a in np.flatnonzero(np.isfinite(score))[np.argsort(score[np.isfinite(score)], kind="stable")]
        ]
        # An arc already forced (or forbidden) does not split the node: its flow is fractional
        # only because artificial columns cover part of its customers. When no arc splits, the
        # node holds no plan of real routes (the artificials are big-M): close it.
        splits = [(i, j) for i, j in arcs if all(c.forbidden != node.forbidden for c in self._arc_children(node, i, j))]
        if not splits:
            log.debug("bp: node of depth %d is fractional only in artificial columns; closed", node.depth)
            return []
        candidates = splits[:width]
        best: list[_Node] | None = None
        best_score = -math.inf
        for i, j in candidates:
            children = self._arc_children(node, i, j)
            if len(candidates) == 1 or time.perf_counter() >= self.deadline:
                return children
            gains = [max(self._estimate(child) - node.bound, _MIN_GAIN) for child in children]
            value_score = min(gains[0], _MAX_GAIN) * min(gains[1], _MAX_GAIN)
            if value_score > best_score:
                best, best_score = children, value_score
        assert best is not None
        return best

    def _estimate(self, child: _Node) -> float:
        """Restricted-master LP value of ``child`` (no pricing): an estimate, not a bound."""
        m = self.master
        m.set_node(child.forbidden, child.count_lo, child.count_hi)
        if self.params.strong_branching_iterations > 0:
            return m.estimate_lp(self.params.strong_branching_iterations)
        ok, value, _, _ = m.solve_lp()
        return value if ok else math.inf

    def _arc_children(self, node: _Node, i: int, j: int) -> list[_Node]:
        """Forbid arc ``i → j``; force it (forbid every other arc out of ``i`` and into ``j``)."""
        n1 = self.master.n + 1
        force = set(node.forbidden)
        if i != 0:
            force.update((i, k) for k in range(n1) if k != j and k != i)
        if j != 0:
            force.update((k, j) for k in range(n1) if k != i and k != j)
        return [node.child(forbidden=node.forbidden | {(i, j)}), node.child(forbidden=frozenset(force))]

    def integral_solution(self, values: np.ndarray) -> Solution:
        """The plan of an integral LP solution (every chosen column is a route)."""
        m = self.master
        return Solution([m.routes[c] for c in np.flatnonzero(values > 0.5)])

    # ------------------------------------------------------------------ search
    def run(self) -> tuple[SearchStatus, float]:
        """Search; returns (status, global bound)."""
        counter = itertools.count()
        heap: list[_Node] = [_Node(-math.inf, next(counter), frozenset(), 0, self.master.K)]
        completed = True
        last_progress = time.perf_counter()
        while heap:
            if self.closed or self.prunes(heap[0].bound):
                heap.clear()
                break
            if time.perf_counter() >= self.deadline:
                self.stop_reason = "time limit"
                completed = False
                break
            if self._over_memory():
                self.stop_reason = "memory limit"
                completed = False
                break
            node = heapq.heappop(heap)
            if self.prunes(node.bound):
                continue
            self._raise_lower(node.bound)
            self.nodes += 1
            if time.perf_counter() - last_progress >= _PROGRESS_EVERY:
                last_progress = time.perf_counter()
                log.debug(
                    "bp: %d nodes, %d open, bound %.4f, incumbent %.4f, %.1f s",
                    self.nodes,
                    len(heap),
                    self.lower,
                    self.incumbent_cost,
                    self.elapsed(),
                )
            self.progress(len(heap))
            out = self.column_generation(node)
            if self.nodes == 1 and (out.solved or math.isfinite(out.bound)):
                self._root_solved(out.bound)
            if not out.solved:
                if self.prunes(out.bound):
                    continue
                # unfinished (time, or an LP HiGHS did not solve): keep the node open with its bound
                heapq.heappush(heap, _Node(out.bound, node.ident, node.forbidden, node.count_lo, node.count_hi))
                self.stop_reason = "master LP not solved" if self.lp_failure else "time limit"
                completed = False
                break
            for child in self._settle(node, out):
                child.bound = out.bound
                child.ident = next(counter)
                heapq.heappush(heap, child)
        return self._conclude(heap, completed)

    def _over_memory(self) -> bool:
        """Whether the process's resident memory exceeds ``params.memory_limit`` (megabytes)."""
        limit = self.params.memory_limit
        return limit is not None and resident_memory_mb() > limit

    def _root_solved(self, bound: float) -> None:
        self.root_bound = bound
        self.root_time = self.elapsed()
        log.debug("bp: root bound %.4f in %.2f s, %d columns", bound, self.root_time, len(self.master.routes))
        self.progress(0, force=True)

    def progress(self, open_nodes: int, *, force: bool = False) -> None:
        """A row of the progress table (when displaying): nodes, columns, bound, incumbent, gap."""
        if self.table is None or not (force or self.table.due()):
            return
        inc, low = self.incumbent_cost, self.lower
        gap = (inc - low) / abs(inc) if math.isfinite(inc) and math.isfinite(low) and inc != 0 else math.nan
        row = (self.nodes, open_nodes, len(self.master.routes), low, inc, max(gap, 0.0), self.elapsed())
        self.table.row(row, force=force)

    def _settle(self, node: _Node, out: _NodeOutcome) -> list[_Node]:
        """What a solved node leaves to explore: its children, or none (pruned or integral)."""
        node.bound = out.bound
        if self.prunes(out.bound):
            return []
        assert out.values is not None
        children = self.branch(node, out.values, out.count_artificial) if out.values.size else None
        if children is None:
            if out.artificial > INTEGRALITY_TOL:
                # artificial columns in an integral route solution: cost above any plan
                return []
            self._accept_integral(node, out)
            return []
        params = self.params
        if params.mip_heuristic_time > 0 and (self.nodes == 1 or self.nodes % params.mip_heuristic_every == 0):
            self.mip_heuristic(params.mip_heuristic_time)
            if self.prunes(out.bound):
                return []
        if params.diving and self.nodes == 1:
            self.dive(node, out.values)
            if self.prunes(out.bound):
                return []
        self.fix_arcs()
        self.enumerate_routes()
        return [] if self.closed else children

    def _accept_integral(self, node: _Node, out: _NodeOutcome) -> None:
        assert out.values is not None
        plan = self.integral_solution(out.values)
        ev = evaluate(self.data, plan)
        if not ev.feasible:
            raise EvaluationMismatchError(
                f"bp: an integral master solution is not a feasible plan: {'; '.join(ev.reasons)}"
            )
        self.offer(plan)
        if not out.exact:
            # the LP was not proven optimal: the node is closed but its bound is the parent's
            self.unproven_bound = min(self.unproven_bound, node.bound)

    def _conclude(self, heap: list[_Node], completed: bool) -> tuple[SearchStatus, float]:
        bound = min(nd.bound for nd in heap) if heap else self.incumbent_cost
        bound = min(bound, self.incumbent_cost, self.unproven_bound)
        if math.isfinite(bound) and bound > self.lower:
            self.lower = bound
            self._record()
        # every closed node proven (``unproven_bound`` may be −inf: an unproven root)
        if not heap and completed and self.unproven_bound == math.inf:
            return ("optimal" if self.incumbent is not None else "infeasible"), bound
        inc = self.incumbent_cost
        if self.incumbent is not None and inc > 0 and (inc - bound) / abs(inc) <= self.params.gap:
            self.stop_reason = "optimal"
            return "optimal", bound
        if not heap and completed:  # closed, but not every node's bound is proven
            self.stop_reason = "label limit"
        return ("feasible" if self.incumbent is not None else "no_solution"), bound


def resident_memory_mb() -> float:
    """The process's resident memory in megabytes (Linux ``/proc``; elsewhere its peak so far)."""
    try:
        with open("/proc/self/statm", "rb") as fh:
            pages = int(fh.read().split()[1])
        return pages * resource.getpagesize() / 2**20
    except (OSError, ValueError, IndexError):
        return peak_memory_mb()


def peak_memory_mb() -> float:
    """The process's peak resident memory in megabytes (``ru_maxrss``, kilobytes on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
