"""The schedule algebra: reference = compiled twin bit for bit, both = brute force over deviations."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rccvrptw import ProblemData, evaluate_route
from rccvrptw import schedule as S
from rccvrptw import schedule_jit as J
from rccvrptw.schedule import infeasibility_reasons
from tests.strategies import tiny_instances


@st.composite
def instance_and_route(draw: st.DrawFn) -> tuple[ProblemData, list[int]]:
    """A tiny instance (any set, free or constrained return) and a random sequence of its customers."""
    data = draw(tiny_instances(max_customers=6, budget=True, return_to_depot=None))
    n = data.num_customers
    route = draw(st.permutations(list(range(1, n + 1))))
    size = draw(st.integers(0, n))
    return data, list(route[:size])


def _plain_starts(data: ProblemData, route: list[int], deviating: set[int]) -> tuple[list[float], float]:
    """Service starts and return time when exactly the arcs at positions ``deviating`` deviate."""
    leave = float(data.service_time[0])
    prev = 0
    starts = []
    for k, v in enumerate([*route, 0]):
        travel = data.worst_travel_time[prev, v] if k in deviating else data.travel_time[prev, v]
        arrival = leave + travel
        if v == 0:
            return starts, arrival
        start = max(arrival, float(data.ready[v]))
        starts.append(start)
        leave = start + float(data.service_time[v])
        prev = v
    raise AssertionError("unreachable")


def _brute_force(data: ProblemData, route: list[int]) -> tuple[list[float], float]:
    """Worst-case start per stop and worst return over every admissible set of deviating arcs."""
    arcs = len(route) + 1
    if data.is_nominal:
        choices: list[set[int]] = [set()]
    elif data.budget is None:
        choices = [set(range(arcs))]
    else:
        choices = [set(c) for g in range(data.budget + 1) for c in itertools.combinations(range(arcs), g)]
    worst = [-math.inf] * len(route)
    back = -math.inf
    for dev in choices:
        starts, ret = _plain_starts(data, route, dev)
        worst = [max(a, b) for a, b in zip(worst, starts)]
        back = max(back, ret)
    return worst, back


@settings(max_examples=300, deadline=None)
@given(instance_and_route())
def test_top_layer_is_the_worst_case_over_all_deviations(case: tuple[ProblemData, list[int]]) -> None:
    """The layered recursion's top layer equals brute force over every deviation pattern, exactly."""
    data, route = case
    worst, back = _brute_force(data, route)
    for view in ("evaluate", "worst"):
        times = S.schedule_route(S.tables(data, view), route)  # type: ignore[arg-type]
        assert times.start[:, -1].tolist() == worst
        if route:
            assert float(times.back[-1]) == back


@settings(max_examples=300, deadline=None)
@given(instance_and_route(), st.booleans())
def test_compiled_twin_equals_reference_bit_for_bit(case: tuple[ProblemData, list[int]], warp: bool) -> None:
    """schedule_jit gives the very same floats as the reference, with and without time warp."""
    data, route = case
    for view in ("evaluate", "worst"):
        tab = S.tables(data, view)  # type: ignore[arg-type]
        prefix = S.Prefix.start(tab)
        for v in route:
            prefix = prefix.extend(tab, v, warp=warp)
        lat, late, load = J.route_times(tab, np.array(route, dtype=np.int64), warp)
        assert lat == prefix.latency
        assert late == prefix.lateness + prefix.close(tab)
        assert load == prefix.load
        cap = float(data.capacity.max())
        assert J.route_latency(tab, np.array(route, dtype=np.int64), cap) == S.route_latency(tab, route, cap)
        leave = np.empty(tab.layers + 1)
        J.depart(tab, leave)
        ref = S.depart(tab)
        prev = 0
        for v in route:
            start, lateness = J.advance(tab, prev, v, leave, leave, warp)
            _, ref_start, ref, ref_late = S.extend(tab, ref, prev, v, warp=warp)
            assert (start, lateness) == (ref_start[-1], ref_late)
            assert leave.tolist() == ref
            prev = v


@settings(max_examples=200, deadline=None)
@given(instance_and_route(), st.booleans(), st.data())
def test_compiled_first_arc_from_a_free_position_equals_reference(
    case: tuple[ProblemData, list[int]], warp: bool, draw: st.DataObject
) -> None:
    """schedule_jit.advance_from (an arc of given travel times) is extend(..., origin=...) bit for bit."""
    data, route = case
    if not route:
        return
    size = data.num_customers + 1
    base = np.array(draw.draw(st.lists(st.integers(0, 30).map(float), min_size=size, max_size=size)))
    deviated = base + np.array(draw.draw(st.lists(st.integers(0, 4).map(float), min_size=size, max_size=size)))
    for view in ("evaluate", "worst"):
        tab = S.tables(data, view)  # type: ignore[arg-type]
        at = float(draw.draw(st.integers(0, 50)))
        leave = np.full(tab.layers + 1, at)
        v = route[0]
        start, lateness = J.advance_from(tab, base[v], deviated[v], v, leave, leave, warp)
        _, ref_start, ref, ref_late = S.extend(tab, [at] * (tab.layers + 1), 0, v, warp=warp, origin=(base, deviated))
        assert (start, lateness) == (ref_start[-1], ref_late)
        assert leave.tolist() == ref


@settings(max_examples=200, deadline=None)
@given(instance_and_route())
def test_evaluator_reports_the_algebra(case: tuple[ProblemData, list[int]]) -> None:
    """The evaluator's worst-case and nominal starts are the algebra's top and nominal layers."""
    data, route = case
    sched = evaluate_route(data, route)
    worst, back = _brute_force(data, route)
    nominal, nominal_back = _plain_starts(data, route, set())
    assert sched.service_start.tolist() == worst
    assert sched.nominal_service_start.tolist() == nominal
    if route:
        assert sched.return_time == back
        assert sched.nominal_return_time == nominal_back
    feasible = all(s <= data.due[v] + S.TOLERANCE for s, v in zip(worst, route))
    if data.return_to_depot and route:
        feasible = feasible and back <= data.due[0] + S.TOLERANCE
    latency = S.route_latency(S.tables(data, "worst"), route)
    assert (latency < math.inf) == feasible
    if feasible:
        assert latency == sum(worst)


@settings(max_examples=200, deadline=None)
@given(instance_and_route(), st.floats(-30.0, 30.0))
def test_segment_shift_is_exact_where_it_applies(case: tuple[ProblemData, list[int]], delta: float) -> None:
    """A one-layer suffix shifted in O(1) equals re-scheduling it, whenever the shift is admissible."""
    data, route = case
    tab = S.tables(data.replace(epsilon=0.0), "worst")
    if len(route) < 2:
        return
    head, tail = route[:1], route[1:]
    entry = S.Prefix.start(tab).extend(tab, head[0])
    seg = S.Segment.of(tab, entry.leave[0], head[0], tail)
    shifted = seg.shifted(delta)
    if shifted is None:
        return
    again = S.Segment.of(tab, entry.leave[0] + delta, head[0], tail)
    assert math.isclose(shifted[0], again.latency, rel_tol=1e-12, abs_tol=1e-9)
    assert math.isclose(shifted[1], again.leave, rel_tol=1e-12, abs_tol=1e-9)


def test_box_views_agree_and_layers() -> None:
    """A box is one layer on d̄+ε in the worst view and nominal + absorbing top in the evaluate view."""
    pts = [[0, 0], [3, 4], [6, 8]]
    data = ProblemData.from_coordinates(pts, ready=[0, 0, 0], due=[99, 99, 99], capacity=2, vehicles=1, epsilon=1.0)
    worst, full = S.tables(data, "worst"), S.tables(data, "evaluate")
    assert (worst.layers, worst.absorbing) == (0, False)
    assert (full.layers, full.absorbing) == (1, True)
    assert S.schedule_route(worst, [1, 2]).start[:, -1].tolist() == S.schedule_route(full, [1, 2]).start[:, -1].tolist()
    assert S.schedule_route(full, [1, 2]).start[:, 0].tolist() == [5.0, 10.0]
    assert S.schedule_route(full, [1, 2]).start[:, 1].tolist() == [6.0, 12.0]
    budget = data.replace(budget=1)
    assert S.tables(budget, "worst").layers == 1
    assert S.schedule_route(S.tables(budget, "worst"), [1, 2]).start[:, -1].tolist() == [6.0, 11.0]


def test_time_warp_sends_a_late_vehicle_back() -> None:
    """In time-warp mode a late stop starts at its due time and the lateness is counted."""
    pts = [[0, 0], [10, 0], [20, 0]]
    data = ProblemData.from_coordinates(pts, ready=[0, 0, 0], due=[99, 5, 99], capacity=2, vehicles=1)
    tab = S.tables(data, "worst")
    warped = S.schedule_route(tab, [1, 2], warp=True)
    plain = S.schedule_route(tab, [1, 2])
    assert warped.start[:, -1].tolist() == [5.0, 15.0]
    assert plain.start[:, -1].tolist() == [10.0, 20.0]
    assert warped.lateness.tolist() == plain.lateness.tolist() == [5.0, 0.0]
    assert S.route_latency(tab, [1, 2]) == math.inf


def test_tables_are_cached_and_read_only() -> None:
    """Tables are built once per instance and view, and cannot be written."""
    pts = [[0, 0], [3, 4]]
    data = ProblemData.from_coordinates(pts, ready=[0, 0], due=[9, 9], capacity=1, vehicles=1)
    tab = S.tables(data)
    assert S.tables(data) is tab
    assert not tab.base.flags.writeable


def _base(**kw: object) -> ProblemData:
    args: dict[str, object] = dict(
        travel_time=[[0, 1, 2], [1, 0, 1], [2, 1, 0]], ready=[0, 0, 5], due=[100, 10, 20], capacity=2, vehicles=1
    )
    args.update(kw)
    return ProblemData(**args)  # type: ignore[arg-type]


def test_infeasibility_reasons() -> None:
    """Unreachable customers and too little fleet capacity are reported by name."""
    d = _base(travel_time=[[0, 11, 2], [1, 0, 1], [2, 1, 0]])
    reasons = infeasibility_reasons(d)
    assert len(reasons) == 1 and reasons[0].startswith("customer 1: cannot be reached before its due time 10")
    assert infeasibility_reasons(_base(epsilon=9.5))[0].startswith("customer 1")
    assert "total demand 2 exceeds" in infeasibility_reasons(_base(capacity=1))[0]
    ret = _base(return_to_depot=True, due=[3, 10, 20])
    assert any("back at the depot" in r for r in infeasibility_reasons(ret))
    assert infeasibility_reasons(_base()) == []
