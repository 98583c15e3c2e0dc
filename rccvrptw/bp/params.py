"""Options and result information of branch-and-price (``method="bp"``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rccvrptw.errors import InputError

__all__ = ["COMPONENTS", "BpInfo", "BpParams"]

#: The switchable components of the search (boolean fields of :class:`BpParams`).
COMPONENTS = (
    "capacity_cuts",
    "subset_row_cuts",
    "completion_bounds",
    "arc_fixing",
    "diving",
    "route_enumeration",
    "plan_search",
)


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


@dataclass(frozen=True)
class BpParams:
    """Parameters of the branch-and-price.

    Parameters
    ----------
    gap
        Relative optimality gap: ``optimal`` means ``(objective − bound) / objective ≤ gap``.
    threads
        HiGHS threads for the master LPs and the MIP heuristic (``None``: HiGHS's default).
    log
        Log the search's progress (root bound, incumbents, nodes) at INFO level on the
        ``rccvrptw.bp`` logger (DEBUG otherwise).
    ng_size
        ng-neighbourhood size (each customer and its nearest ``ng_size − 1``); ``0`` or
        ``≥ n`` gives elementary pricing.
    columns_per_iteration
        Routes added per pricing round at most (``0``: ``max(20, 2n)``).
    max_labels
        Label limit of one pricing call (beyond it the call is not exact, and the node's bound
        is not proven).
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
    capacity_cuts
        Separate rounded capacity cuts (:mod:`rccvrptw.bp.cuts`) whenever a node's column
        generation converges, and add them to the master for the rest of the search.
    subset_row_cuts
        Separate limited-memory subset-row cuts on three customers
        (:mod:`rccvrptw.bp.subset_row`) whenever a node's column generation converges and no
        capacity cut is violated; the labelling then carries a state per cut with a
        non-zero dual. On by default: the root bound was never lower with them, and they
        closed the root gaps of CMT1 and rc_204.1 and let Solomon RC101 finish in 120 s
        (``docs/formulations.md``); the root takes longer (R103's 3.5 times).
    completion_bounds
        Drop labels of the exact and heuristic pricing that no completion can make negative,
        by :func:`rccvrptw.bp.pricing.completion_bounds` (the seed's objective with integral
        demands; other objectives price without them).
    arc_fixing
        Once the root's column generation has converged, remove the arcs that only routes of
        reduced cost at least ``incumbent − root LP`` use (reduced-cost fixing, with the
        completion bounds); the rest of the search prices on the arcs left.
    diving
        After the root (and its MIP heuristic), dive for a plan: force the route of the
        largest fractional value, re-run the column generation, repeat until the LP is
        integral; at most a tenth of the time left.
    route_enumeration
        When the incumbent is within 1 % of the root LP, list every route whose reduced cost on
        the root's duals is below that gap and solve the set-partitioning MIP over them
        (:mod:`rccvrptw.bp.route_enumeration`); a proven MIP ends the search. The seed's
        objective with completion bounds only; retried each time the gap halves. Off by
        default: on the RC2 instances that branch, HiGHS's MIP over the 30 000–100 000 routes
        listed costs far more than the tree (docs/formulations.md).
    plan_search
        Re-run the plan search of the context (``Context.plan_search``: HGS from the incumbent,
        wired by :func:`rccvrptw.solve` when the warm start was HGS) as the search's time
        grows: after 10 s (``PLAN_SEARCH_AFTER`` of :mod:`rccvrptw.bp.search`), then each
        time the elapsed time has doubled, for a fifth of the time spent so far
        (``PLAN_SEARCH_SHARE``; at most half the time left); its plans are offered as incumbents
        and their routes added as columns. Without a plan search (``solve_bp`` without one,
        another warm start) it does nothing; a search that ends sooner never calls it.
    memory_limit
        Megabytes of resident memory (the process's) at which the search stops, between two
        nodes, with its incumbent, bound and gap, rather than be killed by the operating
        system (``None``: no limit). One pricing call is bounded by ``max_labels``.
    """

    gap: float = 1e-6
    threads: int | None = None
    log: bool = False
    ng_size: int = 16
    columns_per_iteration: int = 0
    max_labels: int = 5_000_000
    mip_heuristic_time: float = 1.0
    mip_heuristic_every: int = 200
    strong_branching: int = 8
    strong_branching_iterations: int = 0
    memory_limit: float | None = None
    capacity_cuts: bool = True
    subset_row_cuts: bool = True
    completion_bounds: bool = True
    arc_fixing: bool = True
    diving: bool = True
    route_enumeration: bool = False
    plan_search: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.gap, int | float) or isinstance(self.gap, bool) or not 0 <= self.gap < 1:
            raise InputError(f"gap: relative gap must be a number in [0, 1), got {self.gap!r}")
        if self.threads is not None and (not _is_int(self.threads) or self.threads < 1):
            raise InputError(f"threads: must be a positive integer or None (HiGHS's default), got {self.threads!r}")
        if not isinstance(self.log, bool):
            raise InputError(f"log: must be True or False, got {self.log!r}")
        for name in COMPONENTS:
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name}: must be True or False, got {getattr(self, name)!r}")
        self._non_negative_int("ng_size", "0 gives elementary pricing")
        self._non_negative_int("columns_per_iteration", "0 adds max(20, 2n) routes per round")
        self._non_negative_int("strong_branching", "0 or 1 branches on the most fractional arc")
        self._non_negative_int("strong_branching_iterations", "0 solves the strong-branching LPs to optimality")
        if not _is_int(self.max_labels) or self.max_labels < 1:
            raise InputError(f"max_labels: must be a positive integer, got {self.max_labels!r}")
        m = self.memory_limit
        number = isinstance(m, int | float) and not isinstance(m, bool)
        if m is not None and not (number and m > 0 and math.isfinite(m)):
            raise InputError(f"memory_limit: must be a positive number of megabytes or None, got {m!r}")
        t = self.mip_heuristic_time
        if not isinstance(t, int | float) or isinstance(t, bool) or not (t >= 0 and math.isfinite(t)):
            raise InputError(f"mip_heuristic_time: must be a finite number of seconds >= 0 (0 disables it), got {t!r}")
        if not _is_int(self.mip_heuristic_every) or self.mip_heuristic_every < 1:
            raise InputError(
                f"mip_heuristic_every: must be a positive number of nodes, got {self.mip_heuristic_every!r}"
            )

    def _non_negative_int(self, name: str, hint: str) -> None:
        value = getattr(self, name)
        if not _is_int(value) or value < 0:
            raise InputError(f"{name}: must be an integer >= 0 ({hint}), got {value!r}")


@dataclass(frozen=True)
class BpInfo:
    """What a branch-and-price run did (``Result.info`` of ``method="bp"``).

    Attributes
    ----------
    nodes
        Search-tree nodes solved.
    columns
        Routes generated (columns of the master, artificial ones excluded).
    root_bound, root_time_s
        Lower bound of the root node and when it was known (``None``: the root was not solved).
    bound_history
        ``(seconds, lower bound, incumbent)`` each time either changed (``inf``: no incumbent).
    lp_solves, lp_time_s
        Restricted-master LPs solved and their time.
    pricing_calls, pricing_time_s, labels
        Labelling runs, their time and the labels they created in total.
    label_limit_hits
        Pricing calls stopped at ``max_labels`` (their nodes' bounds are not proven).
    stop_reason
        Why the search ended: ``"optimal"`` (the tree closed, or the gap reached),
        ``"time limit"``, ``"memory limit"``, ``"label limit"`` (the tree closed but nodes
        whose pricing stopped at ``max_labels`` keep the bound below the incumbent), or
        ``"master LP not solved"`` (HiGHS did not solve a restricted master LP).
    peak_memory_mb
        The process's peak resident memory at the end of the search.
    cuts
        Rounded capacity cuts added to the master (:mod:`rccvrptw.bp.cuts`).
    subset_row_cuts
        Subset-row cuts added to the master (:mod:`rccvrptw.bp.subset_row`).
    arcs_fixed
        Arcs removed at the root by reduced-cost fixing (``BpParams.arc_fixing``).
    routes_enumerated
        Routes of the last complete route enumeration (``BpParams.route_enumeration``; 0: none).
    arcs
        Arcs kept by the preprocessing (:func:`rccvrptw.arcs.eliminate_arcs`), depot arcs included.
    ng_size
        The ng-neighbourhood size used (``n``: elementary).
    warm_start, warm_start_objective
        Where the initial plan came from and its objective (``None`` without one).
    plan_searches, plan_search_time_s, plan_search_improvements
        Runs of the plan search (``BpParams.plan_search``), their time, and how many of them
        improved the incumbent.
    """

    nodes: int
    columns: int
    root_bound: float | None
    root_time_s: float | None
    bound_history: tuple[tuple[float, float, float], ...]
    lp_solves: int
    lp_time_s: float
    pricing_calls: int
    pricing_time_s: float
    labels: int
    label_limit_hits: int
    arcs: int
    ng_size: int
    stop_reason: str = "optimal"
    peak_memory_mb: float = 0.0
    cuts: int = 0
    subset_row_cuts: int = 0
    arcs_fixed: int = 0
    routes_enumerated: int = 0
    warm_start: str = "none"
    warm_start_objective: float | None = None
    plan_searches: int = 0
    plan_search_time_s: float = 0.0
    plan_search_improvements: int = 0
