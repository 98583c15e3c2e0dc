"""Hypothesis strategies for property-based tests of code built on rccvrptw.

Every number of an instance and every step of a plan is drawn by Hypothesis itself (no
random seed inside), so a failing example shrinks: customers go away, coordinates move to
the origin, windows open up, demands drop to one, uncertainty vanishes. The library's own
test suite pins its solvers to brute force on such instances; use them the same way::

    from hypothesis import given
    import rccvrptw as rc
    from rccvrptw.testing import instances, instances_with_plans

    @given(instances(max_customers=5))
    def test_my_heuristic_is_never_better_than_the_optimum(data):
        best = rc.solve(data, method="enumerate")
        mine = my_heuristic(data)
        if best.is_feasible() and rc.evaluate(data, mine).feasible:
            assert rc.evaluate(data, mine).total_latency >= best.objective - 1e-6

    @given(instances_with_plans())
    def test_my_plan_writer_round_trips(case):
        data, plan = case
        ...

Instances may be infeasible (tight windows, too little capacity); plans visit every
customer once with at most one route per vehicle, but may break windows or capacity — ask
:func:`rccvrptw.evaluate`. Requires the ``testing`` extra (``pip install "rccvrptw[testing]"``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

try:
    from hypothesis import strategies as st
except ModuleNotFoundError as exc:  # pragma: no cover - depends on the environment
    raise ModuleNotFoundError(
        'rccvrptw.testing needs hypothesis: pip install "rccvrptw[testing]"', name=exc.name
    ) from exc

import itertools
import math

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution
from rccvrptw.problem import ProblemData, VehicleStart
from rccvrptw.uncertainty import Box, Budget, Nominal, UncertaintySet

__all__ = ["WINDOWS", "instances", "instances_with_plans", "plans", "shifts", "tour_plans", "uncertainty_sets"]

#: Kinds of time windows :func:`instances` draws.
WINDOWS = ("none", "loose", "tight")

#: Side of the square customers are placed on (integer coordinates).
_GRID = 20
#: The depot's window closes here when customers have windows.
_HORIZON = 200


def uncertainty_sets(
    num_nodes: int, kinds: tuple[Literal["nominal", "box", "budget"], ...] = ("nominal", "box", "budget")
) -> st.SearchStrategy[UncertaintySet]:
    """A nominal set, a box of deviation ε (one value, or one per arc) or a budget Γ over such a box.

    ``num_nodes`` is the depot plus the customers (the size of a per-arc deviation matrix).
    Shrinks towards the nominal set and small ε.
    """
    unknown = set(kinds) - {"nominal", "box", "budget"}
    if not kinds or unknown:
        raise InputError(f"kinds: choose from 'nominal', 'box', 'budget', got {kinds!r}")
    row = st.lists(st.integers(0, 4).map(float), min_size=num_nodes, max_size=num_nodes)
    matrix = st.lists(row, min_size=num_nodes, max_size=num_nodes).map(lambda rows: np.array(rows, dtype=np.float64))
    epsilon: st.SearchStrategy[float | np.ndarray] = st.integers(1, 4).map(float) | matrix
    options: list[st.SearchStrategy[UncertaintySet]] = []
    if "nominal" in kinds:
        options.append(st.just(Nominal()))
    if "box" in kinds:
        options.append(epsilon.map(lambda e: Box(epsilon=e)))
    if "budget" in kinds:
        options.append(st.builds(lambda g, e: Budget(g, epsilon=e), st.integers(1, 3), epsilon))
    return st.one_of(options)


@st.composite
def instances(
    draw: st.DrawFn,
    *,
    min_customers: int = 1,
    max_customers: int = 6,
    max_vehicles: int = 3,
    windows: tuple[str, ...] = WINDOWS,
    uncertainty: tuple[Literal["nominal", "box", "budget"], ...] = ("nominal", "box"),
    heterogeneous: bool = True,
    return_to_depot: bool | None = False,
    trips: bool = False,
    starts: bool = False,
) -> ProblemData:
    """A small instance on integer coordinates (Euclidean travel times, rounded to 0.1).

    Parameters
    ----------
    min_customers, max_customers
        Range of the number of customers (at least 1).
    max_vehicles
        At most this many vehicles (at least 1).
    windows
        Which kinds of windows may be drawn: ``"none"`` (all open), ``"loose"`` (80 wide)
        or ``"tight"`` (15 wide), from :data:`WINDOWS`.
    uncertainty
        Kinds of uncertainty set (see :func:`uncertainty_sets`).
    heterogeneous
        Whether vehicles may differ in capacity.
    return_to_depot
        ``True``/``False`` fixes it; ``None`` draws it.
    trips
        Draw ``max_trips`` (1–3), reload times and shift ends (:func:`shifts`).
    starts
        Draw vehicles that start mid-shift: later start times, free positions with parcels
        on board (:func:`shifts`).
    """
    if not 1 <= min_customers <= max_customers:
        raise InputError(f"customers: need 1 <= min_customers <= max_customers, got {min_customers}, {max_customers}")
    if max_vehicles < 1:
        raise InputError(f"max_vehicles: must be at least 1, got {max_vehicles}")
    if not windows or set(windows) - set(WINDOWS):
        raise InputError(f"windows: choose from {WINDOWS}, got {windows!r}")
    n = draw(st.integers(min_customers, max_customers))
    point = st.tuples(st.integers(0, _GRID), st.integers(0, _GRID))
    points = draw(st.lists(point, min_size=n + 1, max_size=n + 1))
    regime = draw(st.sampled_from(windows))
    ready, due = [0.0], [1000.0 if regime == "none" else float(_HORIZON)]
    for _ in range(n):
        if regime == "none":
            ready.append(0.0)
            due.append(1000.0)
        else:
            start = float(draw(st.integers(0, 120)))
            ready.append(start)
            due.append(start + (15.0 if regime == "tight" else 80.0))
    k = draw(st.integers(1, max_vehicles))
    same = st.integers(2, 4).map(lambda c: [float(c)] * k)
    capacity = draw(st.lists(st.integers(2, 4).map(float), min_size=k, max_size=k) if heterogeneous else same)
    demand = [0.0, *draw(st.lists(st.integers(1, 2).map(float), min_size=n, max_size=n))]
    data = ProblemData.from_coordinates(
        points,
        ready=ready,
        due=due,
        capacity=capacity,
        decimals=1,
        service_time=float(draw(st.sampled_from([0, 2]))),
        demand=[min(q, max(capacity)) for q in demand],
        uncertainty=draw(uncertainty_sets(n + 1, uncertainty)),
        return_to_depot=draw(st.booleans()) if return_to_depot is None else return_to_depot,
        name=f"drawn-{n}",
    )
    return draw(shifts(data, trips=trips, starts=starts)) if trips or starts else data


@st.composite
def shifts(draw: st.DrawFn, data: ProblemData, *, trips: bool = True, starts: bool = True) -> ProblemData:
    """``data`` with drawn trips (``max_trips`` 1–3, reload times, shift ends) and/or vehicle starts.

    A drawn start is the depot at a later time, or a free position (integer travel times to
    every node, ε as the instance's or drawn per leg) with parcels on board for some customers
    (within capacity, each parcel on one vehicle). Shrinks to one trip and default starts.
    """
    changes: dict[str, object] = {}
    k = data.num_vehicles
    if trips:
        changes["max_trips"] = draw(st.integers(1, 3))
        changes["reload_time"] = draw(st.lists(st.integers(0, 10).map(float), min_size=k, max_size=k))
        changes["shift_end"] = draw(st.sampled_from([math.inf, float(_HORIZON), 120.0]))
    if starts:
        size = data.num_customers + 1
        free = list(data.customers)
        drawn = []
        for v in range(k):
            time = float(draw(st.integers(0, 30)))
            if not draw(st.booleans()):
                drawn.append(VehicleStart(time))
                continue
            row = np.array(draw(st.lists(st.integers(0, 20).map(float), min_size=size, max_size=size)))
            deviation = None
            if not data.is_nominal and not _constant_deviation(data):
                deviation = np.array(draw(st.lists(st.integers(0, 4).map(float), min_size=size, max_size=size)))
            chosen = draw(st.lists(st.sampled_from(free), unique=True, max_size=2)) if free else []
            room = float(data.capacity[v])
            onboard = []
            for c in chosen:
                if float(data.demand[c]) <= room:
                    onboard.append(c)
                    room -= float(data.demand[c])
                    free.remove(c)
            drawn.append(VehicleStart(time, row, deviation, tuple(onboard)))
        changes["starts"] = drawn
    return data.replace(**changes)


def _constant_deviation(data: ProblemData) -> bool:
    eps = data.deviation[~np.eye(data.num_customers + 1, dtype=bool)]
    return bool(eps.size == 0 or np.all(eps == eps[0]))


@st.composite
def plans(draw: st.DrawFn, data: ProblemData) -> Solution:
    """A plan for ``data``: every customer once, in at most ``num_vehicles`` routes (any order).

    Drawn as an order of the customers cut into routes, so it shrinks to few routes in
    index order. It need not be feasible.
    """
    order = draw(st.permutations(list(data.customers)))
    cuts = draw(st.sets(st.integers(1, max(1, data.num_customers - 1)), max_size=data.num_vehicles - 1))
    bounds = [0, *sorted(c for c in cuts if c < len(order)), len(order)]
    return Solution(order[a:b] for a, b in itertools.pairwise(bounds))


@st.composite
def instances_with_plans(draw: st.DrawFn, **instance_options: object) -> tuple[ProblemData, Solution]:
    """An instance (options as :func:`instances`) and a plan for it."""
    data = draw(instances(**instance_options))  # type: ignore[arg-type]
    return data, draw(plans(data))


@st.composite
def tour_plans(draw: st.DrawFn, data: ProblemData) -> Solution:
    """A plan with explicit vehicles: every customer once, each vehicle's share cut into trips.

    Trips may exceed ``max_trips``, capacities or windows, and parcels on board may be
    delivered late or by no one — ask :func:`rccvrptw.evaluate`.
    """
    order = draw(st.permutations(list(data.customers)))
    owners = draw(st.lists(st.integers(0, data.num_vehicles - 1), min_size=len(order), max_size=len(order)))
    routes: list[list[int]] = []
    vehicles: list[int] = []
    for v in range(data.num_vehicles):
        mine = [c for c, o in zip(order, owners) if o == v]
        cuts = draw(st.sets(st.integers(1, max(1, len(mine) - 1)), max_size=data.max_trips))
        bounds = [0, *sorted(c for c in cuts if c < len(mine)), len(mine)]
        for a, b in itertools.pairwise(bounds):
            routes.append(mine[a:b])
            vehicles.append(v)
    return Solution(routes, vehicles)
