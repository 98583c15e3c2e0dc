r"""Branch-and-price on the route-based set-partitioning model (``method="bp"``).

Master problem over routes ``r`` (columns), ``λ_r ≥ 0``, ``c_r`` the route's objective leaving
the depot at 0 (:func:`rccvrptw.bp.costs.route_cost`): for the seed's objective its worst-case
latency (:func:`rccvrptw.schedule.route_latency` on the ``"worst"`` tables: the nominal
schedule, a box's schedule on ``d̄ + ε``, or the top layer of a budget's layered recursion),
otherwise the weighted sum of its
priority-weighted worst-case latency and its nominal idle time, distance and duration, which
is additive over routes like every term of :class:`~rccvrptw.objective.Objective`::

    min  Σ_r c_r λ_r
    s.t. Σ_r a_ir λ_r = 1                       i ∈ C        (serve once; π_i)
         Σ_{r: q_r > c_(t+1)} λ_r ≤ M_t           t            (fleet; μ_t ≤ 0)

Vehicle capacities sorted ``c_1 > c_2 > … > c_T`` with ``m_t`` vehicles each,
``M_t = m_1 + … + m_t``, ``c_(T+1) = −∞``: the route counts needing a vehicle of capacity
``≥ c_t`` (Hall's condition for the nested capacity sets), the last row being ``Σ λ ≤ K``.
Partitioning (``= 1``) rows, not covering: with windows, dropping a visit may make a route
later, not earlier. One artificial column per customer row (cost above any plan's objective,
:func:`rccvrptw.bp.costs.plan_upper_bound`) keeps every restricted master feasible.

Pricing (:mod:`rccvrptw.bp.pricing`): routes of negative reduced cost
``c_r − Σ_{i∈r} π_i − Σ_t μ_t [q_r > c_(t+1)]`` by forward labelling with ng-route memory;
first with a heuristic dominance, then exact. A label carries its departure on every layer of
the schedule (one for nominal and box sets, ``G + 1`` for a budget ``Γ``, ``G = min(Γ, n +
1)``) and dominates only when no later on each; with a weighted objective it also carries
its nominal time, and the dominance allows for the idle time and duration it may still
cost. The LP bound with ng-routes is valid; an
integer solution uses only elementary routes (a repeated customer would cover its row twice).

Cuts: rounded capacity cuts (:mod:`rccvrptw.bp.cuts`, robust: priced on arcs) and
limited-memory subset-row cuts (:mod:`rccvrptw.bp.subset_row`, ``≤ 1`` rows with duals
``σ ≤ 0``, priced through a state per cut in the labels) are added whenever a node's column
generation converges.

Branching (:mod:`rccvrptw.bp.search`): first on the number of routes ``Σ λ`` when
fractional, then on the arc flow ``x_ij = Σ_r λ_r [i→j ∈ r]`` closest to ½ (depot arcs
included): the "0" child forbids the arc, the "1" child forbids every other arc out of ``i``
and into ``j``. Both are enforced in the pricing (forbidden arcs) and in the master (columns
using a forbidden arc are fixed at 0). Integral arc flows give an integral plan. Nodes are
explored best bound first; the incumbent comes from the initial plan, integral node LPs, and
the restricted master solved as a MIP over the columns generated (HiGHS). The returned plan
is re-checked by the evaluator (:func:`rccvrptw.evaluate.verified`).

Every uncertainty set is solved: nominal, box, and a budget ``Γ ≥ 1``, whose worst case per
route is the layered recursion of :mod:`rccvrptw.schedule` (the labels carry its layers).
Delayed departures (``objective.delayed_departure``) are refused: every route leaves the
depot at 0 here.

References
----------
Desrochers, Desrosiers & Solomon (1992), a new optimization algorithm for the vehicle routing
problem with time windows. Baldacci, Mingozzi & Roberti (2011), ng-route relaxation.
Ngueveu, Prins & Wolfler Calvo (2010) and Lysgaard & Wøhlk (2014), the cumulative CVRP and its
branch-and-cut-and-price.
"""

from __future__ import annotations

from rccvrptw.bp.params import BpInfo, BpParams
from rccvrptw.bp.solver import run_bp, solve_bp, supports_bp
from rccvrptw.methods import Method

__all__ = ["METHOD", "BpInfo", "BpParams", "solve_bp"]

#: The method as registered in :data:`rccvrptw.methods.METHODS`.
METHOD = Method(
    name="bp",
    params=BpParams,
    run=run_bp,
    supports=supports_bp,
    exact=True,
    accepts_stop=False,
    accepts_initial_solution=True,
    accepts_plan_search=True,
    description="branch-and-price on routes (exact; nominal, box and budget sets, any objective, departures at 0)",
)
