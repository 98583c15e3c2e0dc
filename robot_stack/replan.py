"""Live re-planning in the closed loop, and the study of what it buys.

During execution (:func:`~robot_stack.simulator.execute_missions`) the :class:`Replanner`
re-plans when

1. an observed leg's travel time deviates from the calibrated nominal by more than its ``ε``
   (plus an optional margin),
2. a pedestrian blockage stopped the robot for longer than a threshold, or
3. a new order is released.

A re-plan builds the current state as an instance (:func:`replan_instance`): each robot at the
node it stands at or is committed to (a free-position
:class:`~rccvrptw.problem.VehicleStart` whose travel-time and ``ε`` rows are the calibrated
ones of that node; the depot for a robot there), the time it is free there (worst case), the
parcels on its conveyor, and the customers released and not served yet. The instance is
solved within a time budget, warm-started from the current plan restricted to those
customers when the method takes a start, and the robots get new missions.

A customer that the current plan already serves late in the worst case (a disturbance beyond
``ε`` has happened) gets its promised start as its due time, so the new plan serves it no
later; the other windows stay hard. Orders that still make the instance infeasible are
refused (the newest first); when even the orders already promised have no plan, the current
plan is kept. A robot's conveyor
drops its parcels front first, so the first trip of a robot carrying parcels keeps the
conveyor's order (the plan is re-evaluated in that order).

:func:`run_replan_study` compares re-planning on and off under disturbances heavier than the
calibration saw and under new orders.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pandas as pd

from rccvrptw import ProblemData, Solution, evaluate, solve
from rccvrptw.calibration import Calibration
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Evaluation
from rccvrptw.methods import get_method
from rccvrptw.problem import VehicleStart
from rccvrptw.solve import choose_method
from robot_stack.calibration import calibrate_site
from robot_stack.errors import RobotStackError
from robot_stack.map import SiteMap, load_site_map
from robot_stack.mission import Mission, build_missions
from robot_stack.simulator import (
    STREAM_ORDERS,
    Controller,
    Disturbances,
    Execution,
    Replan,
    RobotState,
    SimulationConfig,
    TravelTimes,
    drive_rng,
    execute_missions,
)
from robot_stack.trials import DEFAULT_RELOAD_TIME_S, SEED_PARCEL_LENGTH_MM, load_field_trial_spec
from robot_stack.unloader import SERVICE_TIME_S, Parcel

__all__ = [
    "STUDY_COLUMNS",
    "STUDY_SETTINGS",
    "Order",
    "OrderArrivals",
    "ReplanInstance",
    "ReplanPolicy",
    "ReplanRun",
    "ReplanScenario",
    "Replanner",
    "current_plan",
    "replan_instance",
    "run_replan_scenario",
    "run_replan_study",
]


@dataclass(frozen=True)
class Order:
    """One delivery: its planner label, delivery node, window and release time.

    Orders at the same node are distinct customers of the planner (labels are the orders',
    not the map's).
    """

    label: int
    node: str
    ready: float
    due: float
    release: float = 0.0
    mass_kg: float = 1.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.release) and self.release >= 0):
            raise RobotStackError(f"order {self.label}: release {self.release!r} must be a time >= 0")
        if not (math.isfinite(self.ready) and math.isfinite(self.due) and 0 <= self.ready <= self.due):
            raise RobotStackError(f"order {self.label}: window [{self.ready!r}, {self.due!r}] needs 0 <= ready <= due")


@dataclass(frozen=True)
class OrderArrivals:
    """Orders released during execution: a Poisson stream at the site's delivery nodes.

    Attributes
    ----------
    rate_per_hour
        Mean number of orders per hour (0: none).
    start_s, end_s
        Orders arrive in ``[start_s, end_s)``.
    opens_after_s, window_s
        Each order's window is ``[release + opens_after_s, release + opens_after_s + window_s]``.
    max_orders
        At most this many orders arrive (keeps every re-plan small).
    """

    rate_per_hour: float = 0.0
    start_s: float = 60.0
    end_s: float = 660.0
    opens_after_s: float = 0.0
    window_s: float = 420.0
    max_orders: int = 3

    def __post_init__(self) -> None:
        for name in ("rate_per_hour", "start_s", "opens_after_s", "window_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise RobotStackError(f"OrderArrivals.{name}: must be a non-negative number, got {value!r}")
        if not (math.isfinite(self.end_s) and self.end_s >= self.start_s):
            raise RobotStackError(f"OrderArrivals.end_s: must be a time >= start_s, got {self.end_s!r}")
        if isinstance(self.max_orders, bool) or not isinstance(self.max_orders, int) or self.max_orders < 0:
            raise RobotStackError(f"OrderArrivals.max_orders: must be an integer >= 0, got {self.max_orders!r}")

    def draw(self, seed: int, nodes: Sequence[str], first_label: int) -> list[Order]:
        """The orders of one run (seeded; labels from ``first_label`` on)."""
        if self.rate_per_hour <= 0 or self.max_orders == 0 or not nodes:
            return []
        rng = drive_rng(seed, STREAM_ORDERS)
        out: list[Order] = []
        t = self.start_s
        while len(out) < self.max_orders:
            t += float(rng.exponential(3600.0 / self.rate_per_hour))
            if t >= self.end_s:
                break
            node = nodes[int(rng.integers(len(nodes)))]
            ready = t + self.opens_after_s
            out.append(Order(first_label + len(out), node, ready, ready + self.window_s, release=t))
        return out


@dataclass(frozen=True)
class ReplanPolicy:
    """When and how the closed loop re-plans.

    Attributes
    ----------
    enabled
        Re-plan at all (off: the original plan is executed as it is, new orders are refused).
    deviation_margin_s
        Trigger 1: a leg whose ``|actual − nominal|`` exceeds its ``ε`` by more than this.
    stop_threshold_s
        Trigger 2: a leg on which pedestrians stopped the robot for longer than this, s.
    on_orders
        Trigger 3: re-plan when an order is released.
    method
        The :func:`rccvrptw.solve` method (``"enumerate"``: exact, small instances).
    time_limit_s
        Time budget of one solve, s.
    """

    enabled: bool = True
    deviation_margin_s: float = 0.0
    stop_threshold_s: float = 10.0
    on_orders: bool = True
    method: str = "enumerate"
    time_limit_s: float = 5.0

    def __post_init__(self) -> None:
        for name in ("deviation_margin_s", "stop_threshold_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise RobotStackError(f"ReplanPolicy.{name}: must be a non-negative number of seconds, got {value!r}")
        if not (math.isfinite(self.time_limit_s) and self.time_limit_s > 0):
            raise RobotStackError(f"ReplanPolicy.time_limit_s: must be a positive number, got {self.time_limit_s!r}")


@dataclass(frozen=True, eq=False)
class ReplanInstance:
    """The state of a re-plan as an instance.

    Attributes
    ----------
    data
        The remaining customers and the robots' starts (``data.subset`` of the whole instance).
    nodes
        Map node of every node of ``data`` (depot first).
    origins
        Map node each robot starts from (``None``: the depot).
    """

    data: ProblemData
    nodes: tuple[str, ...]
    origins: tuple[str | None, ...]


def replan_instance(
    universe: ProblemData,
    nodes: Sequence[str],
    travel: TravelTimes,
    robots: Sequence[RobotState],
    customers: Sequence[int],
) -> ReplanInstance:
    """The instance of a re-plan: the remaining ``customers`` (labels) and the robots' states.

    Parameters
    ----------
    universe
        The instance of every order of the run (windows, service and reload times, trips).
    nodes
        Map node of every node of ``universe`` (depot first).
    travel
        Calibrated nominal times and ``ε`` between map nodes: the rows of a robot away from the
        depot.
    robots
        One state per vehicle of ``universe``, in vehicle order.
    customers
        Labels of the customers still to serve (released, not served, not being served).

    Returns
    -------
    ReplanInstance
        ``data = universe.subset(...)`` with ``starts``: a robot at the depot leaves at its
        free time; a robot away stands at a free position with its node's rows.
    """
    if len(robots) != universe.num_vehicles:
        raise RobotStackError(f"replan: {len(robots)} robot states for a fleet of {universe.num_vehicles}")
    keep = sorted(universe.index_of(c) for c in customers)
    sub_nodes = tuple([nodes[0], *(nodes[i] for i in keep)])
    where = {universe.label(i): k + 1 for k, i in enumerate(keep)}
    starts = []
    origins: list[str | None] = []
    for st in robots:
        missing = [c for c in st.onboard if c not in where]
        if missing:
            raise RobotStackError(f"replan: robot {st.robot} carries parcels for {missing}, not among the customers")
        onboard = tuple(where[c] for c in st.onboard)
        if st.at_depot:
            starts.append(VehicleStart(time=st.time, onboard=onboard))
            origins.append(None)
        else:
            row, eps = travel.rows(st.node, sub_nodes)
            starts.append(VehicleStart(time=st.time, travel_time=row, deviation=eps, onboard=onboard))
            origins.append(st.node)
    data = universe.subset(keep, starts=starts)
    return ReplanInstance(data=data, nodes=sub_nodes, origins=tuple(origins))


def current_plan(state: ReplanInstance, robots: Sequence[RobotState]) -> Solution:
    """The robots' current missions restricted to the instance's customers, as a plan of ``state.data``."""
    data = state.data
    where = {data.label(i): i for i in data.customers}
    routes: list[list[int]] = []
    owners: list[int] = []
    for st in robots:
        for trip in st.trips:
            kept = [where[c] for c in trip if c in where]
            if kept:
                routes.append(kept)
                owners.append(st.robot)
    return Solution(routes, owners)


class Replanner:
    """The closed loop's controller (:class:`~robot_stack.simulator.Controller`): triggers and re-plans.

    Parameters
    ----------
    site
        The map.
    universe
        The instance of every order of the run (labels = order labels).
    nodes
        Map node of every node of ``universe`` (depot first).
    travel
        Calibrated travel times between map nodes.
    orders
        Every order of the run (those released after 0 are re-planning events).
    policy
        Triggers, method and time budget.
    """

    def __init__(
        self,
        site: SiteMap,
        universe: ProblemData,
        nodes: Sequence[str],
        travel: TravelTimes,
        orders: Sequence[Order],
        policy: ReplanPolicy,
    ) -> None:
        self.site, self.universe, self.nodes, self.travel = site, universe, tuple(nodes), travel
        self.orders = {o.label: o for o in orders}
        self.policy = policy
        self.refused: set[int] = set()
        self.planned: set[int] = {o.label for o in orders if o.release <= 0}

    def releases(self) -> list[tuple[float, int]]:
        """Orders released during execution, in time order (none unless ``policy.on_orders``)."""
        if not self.policy.on_orders:
            return []
        return sorted((o.release, o.label) for o in self.orders.values() if o.release > 0)

    def trigger(self, leg: Mapping[str, Any]) -> str | None:
        """``"deviation"`` (beyond ``ε``), ``"stop"`` (a long pedestrian stop) or ``None``."""
        p = self.policy
        if abs(float(leg["deviation"])) > float(leg["epsilon"]) + p.deviation_margin_s + 1e-9:
            return "deviation"
        if float(leg.get("stop_s", 0.0)) > p.stop_threshold_s:
            return "stop"
        return None

    def replan(
        self, now: float, cause: str, robots: Sequence[RobotState], done: frozenset[int], log: list[dict[str, Any]]
    ) -> Replan | None:
        """Solve the current state; new missions, or ``None`` to keep the current plan."""
        released = {c for c, o in self.orders.items() if o.release <= now + 1e-9}
        remaining = sorted(released - done - self.refused)
        new = [c for c in remaining if c not in self.planned]
        t0 = time.perf_counter()
        row: dict[str, Any] = {"t": now, "cause": cause, "customers": len(remaining), "accepted": [], "rejected": []}
        log.append(row)
        if not remaining:
            row.update(status="nothing to plan", solve_s=0.0, promised_latency=0.0, late_promised=0)
            return None
        candidates = sorted(new, key=lambda c: (-self.orders[c].release, -c))
        refused: list[int] = []
        while True:
            keep = [c for c in remaining if c not in refused]
            found = self._solve(robots, keep) if keep else None
            if found is not None or not candidates:
                break
            refused.append(candidates.pop(0))
        row["solve_s"] = time.perf_counter() - t0
        if found is None:
            self.refused.update(c for c in new)
            row.update(status="kept the current plan", rejected=sorted(new), promised_latency=math.nan, late_promised=0)
            return None
        state, plan, ev, relaxed = found
        self.refused.update(refused)
        accepted = [c for c in new if c not in refused]
        self.planned.update(accepted)
        row.update(
            status="re-planned",
            accepted=accepted,
            rejected=sorted(refused),
            promised_latency=ev.total_latency,
            late_promised=relaxed,
        )
        missions = build_missions(self.site, state.data, plan, nodes=state.nodes, origins=state.origins)
        promised = {
            state.data.label(c): (float(r.service_start[k]), float(r.nominal_service_start[k]))
            for r in ev.routes
            for k, c in enumerate(r.customers)
        }
        return Replan(missions={m.robot: m for m in missions}, promised=promised)

    def _solve(
        self, robots: Sequence[RobotState], customers: Sequence[int]
    ) -> tuple[ReplanInstance, Solution, Evaluation, int] | None:
        """A feasible plan of the state with ``customers`` (conveyor order kept), or ``None``.

        A customer the current plan already serves late in the worst case has its due time
        moved to that promised start (the new plan may not serve it later); the count of such
        customers is the last item.
        """
        state = replan_instance(self.universe, self.nodes, self.travel, robots, customers)
        start = current_plan(state, robots)
        state, relaxed = _relax_late(state, start)
        data = state.data
        p = self.policy
        method = p.method
        if method == "auto":
            method, _ = choose_method(data)
        options: dict[str, Any] = {"time_limit": p.time_limit_s}
        if get_method(method).accepts_initial_solution and start.routes:
            options["initial_solution"] = start
        try:
            result = solve(data, method, **options)
        except InputError as exc:
            raise RobotStackError(f"re-plan at the state of {data.name!r}: {exc}") from exc
        if result.solution is None or not result.is_feasible():
            return None
        plan = _conveyor_order(data, result.solution, robots)
        ev = evaluate(data, plan)
        return (state, plan, ev, relaxed) if ev.feasible else None


def _relax_late(state: ReplanInstance, plan: Solution) -> tuple[ReplanInstance, int]:
    """``state`` with the due time of every customer ``plan`` serves late moved to its promised start."""
    data = state.data
    if not plan.routes:
        return state, 0
    ev = evaluate(data, plan)
    due = np.array(data.due, dtype=np.float64)
    late = 0
    for route in ev.routes:
        for k, c in enumerate(route.customers):
            if route.service_start[k] > due[c]:
                due[c] = float(route.service_start[k])
                late += 1
    if not late:
        return state, 0
    return ReplanInstance(data.replace(due=due), state.nodes, state.origins), late


def _conveyor_order(data: ProblemData, plan: Solution, robots: Sequence[RobotState]) -> Solution:
    """``plan`` with the first trip of every robot away with parcels in its conveyor's order."""
    where = {data.label(i): i for i in data.customers}
    tours = plan.tours(data.num_vehicles)
    for st in robots:
        if st.at_depot or not st.onboard or not tours[st.robot]:
            continue
        tours[st.robot][0] = tuple(where[c] for c in st.onboard)
    return Solution.from_tours(tours)


# ---------------------------------------------------------------------------------------- scenarios


@dataclass(frozen=True)
class ReplanScenario:
    """A small multi-robot scenario on the bundled parking lot.

    Attributes
    ----------
    robots
        Fleet size.
    parcels
        Conveyor capacity: parcels of 200 mm per trip.
    max_trips
        Trips per robot.
    reload_time_s
        Reload at the depot between trips.
    windows
        Windows of the initial orders (one per delivery node): a window set of the site file,
        or ``"promised"``: each customer is promised the window from 0 to its worst-case
        service start in the robust plan with the site's relaxed windows, plus
        ``promise_slack_s`` (what an operator would tell the customers).
    promise_slack_s
        Slack of the ``"promised"`` windows, s.
    disturbances
        Disturbances beyond the calibration.
    arrivals
        Orders released during execution.
    policy
        Re-planning policy.
    """

    robots: int = 2
    parcels: int = 2
    max_trips: int = 3
    reload_time_s: float = DEFAULT_RELOAD_TIME_S
    windows: str = "promised"
    promise_slack_s: float = 60.0
    disturbances: Disturbances = field(default_factory=Disturbances)
    arrivals: OrderArrivals = field(default_factory=OrderArrivals)
    policy: ReplanPolicy = field(default_factory=ReplanPolicy)

    def __post_init__(self) -> None:
        for name in ("robots", "parcels", "max_trips"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise RobotStackError(f"ReplanScenario.{name}: must be an integer >= 1, got {value!r}")
        for name in ("reload_time_s", "promise_slack_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise RobotStackError(f"ReplanScenario.{name}: must be a non-negative number, got {value!r}")


@dataclass(frozen=True, eq=False)
class ReplanRun:
    """One run of a scenario: its orders, initial plan, execution and figures."""

    orders: tuple[Order, ...]
    universe: ProblemData
    initial: ProblemData
    plan: Solution
    missions: list[Mission]
    execution: Execution
    summary: dict[str, Any]


#: Horizon of the depot in the scenario instances (no return is constrained before it), s.
_HORIZON_S = 7200.0


def _universe(
    site: SiteMap, travel: TravelTimes, orders: Sequence[Order], scenario: ReplanScenario, depot: str
) -> tuple[ProblemData, list[str]]:
    """The instance of every order of a run (labels = order labels) and its map nodes."""
    nodes = [depot, *(o.node for o in orders)]
    size = len(nodes)
    nominal = np.zeros((size, size))
    eps = np.zeros((size, size))
    for i in range(size):
        for j in range(size):
            nominal[i, j], eps[i, j] = travel.arc(nodes[i], nodes[j])
    data = ProblemData(
        travel_time=nominal,
        epsilon=eps,
        ready=[0.0, *(o.ready for o in orders)],
        due=[_HORIZON_S, *(o.due for o in orders)],
        service_time=[0.0] + [SERVICE_TIME_S] * len(orders),
        demand=1.0,
        capacity=float(scenario.parcels),
        vehicles=scenario.robots,
        node_ids=[0, *(o.label for o in orders)],
        name=f"{site.name}-replan",
        max_trips=scenario.max_trips,
        reload_time=scenario.reload_time_s,
    )
    return data, nodes


def run_replan_scenario(
    scenario: ReplanScenario,
    *,
    seed: int = 0,
    calibration: Calibration | None = None,
    site: SiteMap | None = None,
    config: SimulationConfig | None = None,
    repetitions: int = 10,
    controller: Callable[..., Controller] | None = None,
) -> ReplanRun:
    """Plan the initial orders robustly, then execute with the scenario's disturbances and orders.

    Parameters
    ----------
    scenario
        Fleet, conveyor, disturbances, arrivals and policy.
    seed
        Seed of the execution, disturbances and arrivals.
    calibration
        The site's calibration (default: calibrate with ``seed`` and ``repetitions``).
    site
        The map (default: the bundled parking lot).
    config
        Simulation settings (the scenario's disturbances and conveyor replace its own).
    repetitions
        Calibration drives per direction, when ``calibration`` is not given.
    controller
        Makes the controller when re-planning is on, called like :class:`Replanner`
        (default: :class:`Replanner`).

    Returns
    -------
    ReplanRun
        With ``summary``: ``orders``, ``served``, ``window_violations``, ``total_latency``
        (sum of the served orders' service starts), ``latency_from_release``, ``replans``,
        ``refused``.
    """
    site = site or load_site_map()
    spec = load_field_trial_spec()
    if scenario.windows != "promised" and scenario.windows not in spec.windows:
        known = ", ".join(["promised", *sorted(spec.windows)])
        raise RobotStackError(f"windows {scenario.windows!r}: unknown; choose one of {known}")
    base = config or SimulationConfig()
    cfg = replace(
        base,
        disturbances=scenario.disturbances,
        conveyor=replace(base.conveyor, belt_length_mm=scenario.parcels * SEED_PARCEL_LENGTH_MM),
    )
    labelled = [spec.depot, *spec.customers]
    if calibration is None:
        calibration, _ = calibrate_site(site, labelled, repetitions=repetitions, seed=seed, config=base)
    nominal, eps = calibration.matrices_for([site.label(n) for n in labelled])
    travel = TravelTimes(tuple(labelled), nominal, eps)
    initial = _initial_orders(site, travel, scenario, spec)
    arriving = scenario.arrivals.draw(seed, spec.customers, len(initial) + 1)
    orders = (*initial, *arriving)
    universe, nodes = _universe(site, travel, orders, scenario, spec.depot)
    first = universe.subset([universe.index_of(o.label) for o in initial])
    result = _solve_initial(first, scenario.policy)
    plan = result.solution
    if plan.vehicles is None:
        ev0 = evaluate(first, plan)
        plan = Solution(plan.routes, [r.vehicle for r in ev0.routes])
    first_nodes = [nodes[0], *(nodes[universe.index_of(first.label(i))] for i in first.customers)]
    missions = build_missions(site, first, plan, nodes=first_nodes)
    in_universe = Solution([[universe.index_of(first.label(c)) for c in r] for r in plan.routes], plan.vehicles)
    parcels = {o.label: Parcel(o.label, SEED_PARCEL_LENGTH_MM, o.mass_kg) for o in orders}
    make = controller or Replanner
    loop = make(site, universe, nodes, travel, orders, scenario.policy) if scenario.policy.enabled else None
    execution = execute_missions(
        site, universe, in_universe, missions, parcels, seed=seed, config=cfg, travel=travel, controller=loop
    )
    summary = _run_summary(seed, orders, execution)
    return ReplanRun(tuple(orders), universe, first, plan, missions, execution, summary)


def _solve_initial(data: ProblemData, policy: ReplanPolicy) -> Any:
    """The robust plan of the initial orders (an error when there is none)."""
    result = solve(data, policy.method, time_limit=policy.time_limit_s)
    if result.solution is None or not result.is_feasible():
        raise RobotStackError(f"replan scenario: the initial orders have no robust plan ({result.message})")
    return result


def _initial_orders(site: SiteMap, travel: TravelTimes, scenario: ReplanScenario, spec: Any) -> list[Order]:
    """One order per delivery node, with the scenario's windows."""
    if scenario.windows != "promised":
        ws = spec.windows[scenario.windows]
        return [Order(k + 1, c, ws[c][0], ws[c][1]) for k, c in enumerate(spec.customers)]
    ws = spec.windows["relaxed"]
    loose = [Order(k + 1, c, ws[c][0], ws[c][1]) for k, c in enumerate(spec.customers)]
    data, _ = _universe(site, travel, loose, scenario, spec.depot)
    ev = _solve_initial(data, scenario.policy).evaluation
    promise = {data.label(c): float(ev.service_start[c]) for c in data.customers}
    return [Order(o.label, o.node, o.ready, promise[o.label] + scenario.promise_slack_s) for o in loose]


def _run_summary(seed: int, orders: Sequence[Order], execution: Execution) -> dict[str, Any]:
    stops = execution.stops
    release = {o.label: o.release for o in orders}
    served = len(stops)
    since = float(sum(float(r["service_start"]) - release[int(r["customer"])] for _, r in stops.iterrows()))
    replans = execution.replans
    refused = sorted({int(c) for row in replans["rejected"] for c in row}) if len(replans) else []
    return {
        "seed": seed,
        "orders": len(orders),
        "new_orders": sum(1 for o in orders if o.release > 0),
        "served": served,
        "window_violations": execution.window_violations,
        "max_lateness_s": float(stops["violation"].max()) if served else 0.0,
        "total_latency": execution.total_latency,
        "latency_from_release": since,
        "replans": int((replans["status"] == "re-planned").sum()) if len(replans) else 0,
        "replan_calls": len(replans),
        "refused": len(refused),
        "max_solve_s": float(replans["solve_s"].max()) if len(replans) else 0.0,
    }


# ---------------------------------------------------------------------------------------- the study

#: The study's settings: what goes wrong during execution.
STUDY_SETTINGS: dict[str, dict[str, Any]] = {
    "disturbances": {
        "disturbances": Disturbances(blocked_probability=0.25, blocked_s=90.0, crowd_probability=0.15, crowd_s=30.0),
        "arrivals": OrderArrivals(),
    },
    "new orders": {"disturbances": Disturbances(), "arrivals": OrderArrivals(rate_per_hour=18.0)},
}

#: Columns of the study's CSV.
STUDY_COLUMNS = (
    "setting",
    "replanning",
    "seed",
    "orders",
    "new_orders",
    "served",
    "window_violations",
    "max_lateness_s",
    "total_latency",
    "latency_from_release",
    "replans",
    "replan_calls",
    "refused",
    "max_solve_s",
)


def run_replan_study(
    seeds: Sequence[int],
    *,
    scenario: ReplanScenario | None = None,
    repetitions: int = 10,
    calibration_seed: int = 0,
    on_rows: Callable[[pd.DataFrame], None] | None = None,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Re-planning off and on, under disturbances beyond ``ε`` and under new orders, over ``seeds``.

    The site is calibrated once (``calibration_seed``); every run of a seed shares its
    arrivals and its disturbance streams, on and off.

    Parameters
    ----------
    seeds
        Execution seeds.
    scenario
        Fleet, conveyor and policy (its disturbances and arrivals are the settings').
    repetitions
        Calibration drives per direction.
    calibration_seed
        Seed of the calibration drives.
    on_rows
        Called with all rows so far each time a setting and policy finishes (to write them).

    Returns
    -------
    tuple
        The rows (:data:`STUDY_COLUMNS`) and a summary: per setting and policy, the means.
    """
    if not seeds:
        raise RobotStackError("seeds: need at least one seed")
    base = scenario or ReplanScenario()
    site = load_site_map()
    spec = load_field_trial_spec()
    calibration, _ = calibrate_site(site, [spec.depot, *spec.customers], repetitions=repetitions, seed=calibration_seed)
    rows: list[dict[str, Any]] = []
    for setting, changes in STUDY_SETTINGS.items():
        for enabled in (False, True):
            sc = replace(base, **changes, policy=replace(base.policy, enabled=enabled))
            for seed in seeds:
                run = run_replan_scenario(sc, seed=int(seed), calibration=calibration, site=site)
                rows.append({"setting": setting, "replanning": "on" if enabled else "off", **run.summary})
            if on_rows is not None:
                on_rows(pd.DataFrame(rows, columns=list(STUDY_COLUMNS)))
    frame = pd.DataFrame(rows, columns=list(STUDY_COLUMNS))
    return frame, _study_summary(frame, base, seeds)


def _study_summary(frame: pd.DataFrame, scenario: ReplanScenario, seeds: Sequence[int]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "seeds": [int(s) for s in seeds],
        "robots": scenario.robots,
        "parcels": scenario.parcels,
        "max_trips": scenario.max_trips,
        "reload_time_s": scenario.reload_time_s,
        "windows": scenario.windows,
        "method": scenario.policy.method,
        "time_limit_s": scenario.policy.time_limit_s,
        "settings": {},
    }
    for (setting, policy), rows in frame.groupby(["setting", "replanning"], sort=False):
        out["settings"].setdefault(str(setting), {})[str(policy)] = {
            "runs": len(rows),
            "window_violations": float(rows["window_violations"].mean()),
            "runs_with_violations": int((rows["window_violations"] > 0).sum()),
            "max_lateness_s": float(rows["max_lateness_s"].mean()),
            "total_latency": float(rows["total_latency"].mean()),
            "latency_from_release": float(rows["latency_from_release"].mean()),
            "served": float(rows["served"].mean()),
            "orders": float(rows["orders"].mean()),
            "refused": float(rows["refused"].mean()),
            "replans": float(rows["replans"].mean()),
            "max_solve_s": float(rows["max_solve_s"].max()),
        }
    return out
