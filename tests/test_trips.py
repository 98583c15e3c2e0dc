"""Multi-trip tours and vehicles that start mid-shift: the evaluator's rules and the oracle.

The evaluator is checked by hand on small cases (departures after reloads, the first leg from
a free position, parcels on board, horizons); enumeration is pinned to a brute force over
every plan the evaluator judges, on drawn instances with trips and starts.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, evaluate
from rccvrptw.problem import ProblemData, VehicleStart
from rccvrptw.testing import instances, tour_plans


def _line(n: int = 3, **kwargs: object) -> ProblemData:
    """Customers on a line at 10, 20, 30 from the depot; open windows; unit demands."""
    x = np.array([0.0, *[10.0 * (i + 1) for i in range(n)]])
    d = np.abs(x[:, None] - x[None, :])
    fields: dict[str, object] = dict(ready=[0.0] * (n + 1), due=[1000.0] * (n + 1), capacity=1, vehicles=1)
    fields.update(kwargs)
    return ProblemData(travel_time=d, **fields)  # type: ignore[arg-type]


def test_second_trip_leaves_at_the_worst_case_return_plus_reload() -> None:
    data = _line(2, max_trips=2, reload_time=5.0, epsilon=1.0, service_time=2.0)
    ev = evaluate(data, Solution([[1], [2]], [0, 0]))
    assert ev.feasible, ev.reasons
    first, second = ev.routes
    assert (first.trip, second.trip) == (0, 1)
    assert first.service_start.tolist() == [11.0]  # 10 + ε
    assert first.return_time == 11.0 + 2.0 + 11.0
    assert second.departure == first.return_time + 5.0
    assert second.service_start.tolist() == [second.departure + 21.0]
    # the nominal schedule of the second trip leaves at the same promised time
    assert second.nominal_service_start.tolist() == [second.departure + 20.0]
    assert ev.objective == pytest.approx(11.0 + 29.0 + 21.0)
    # the intermediate return is driven: distance counts it, the last return is free
    assert ev.terms["distance"] == pytest.approx(10 + 10 + 20)


def test_capacity_is_per_trip_and_trips_are_limited() -> None:
    data = _line(3, max_trips=2)
    ev = evaluate(data, Solution([[1, 2], [3]], [0, 0]))
    assert any("exceeds the capacity" in r for r in ev.reasons)
    ev = evaluate(data, Solution([[1], [2], [3]], [0, 0, 0]))
    assert any("3 trips, more than max_trips=2" in r for r in ev.reasons)


def test_intermediate_returns_meet_the_shift_end() -> None:
    data = _line(2, max_trips=2, shift_end=15.0)
    ev = evaluate(data, Solution([[2], [1]], [0, 0]))  # back from 20 at 40 > 15
    assert any("end of its shift 15" in r for r in ev.reasons)
    assert evaluate(data.replace(shift_end=math.inf), Solution([[2], [1]], [0, 0])).feasible


def test_a_free_start_with_parcels_on_board() -> None:
    row = np.array([5.0, 3.0, 13.0])  # 3 from customer 1, 5 from the depot
    start = VehicleStart(time=50.0, travel_time=row, onboard=(1,))
    data = _line(2, max_trips=2, capacity=2, starts=[start])
    ev = evaluate(data, Solution([[1], [2]], [0, 0]))
    assert ev.feasible, ev.reasons
    assert ev.routes[0].service_start.tolist() == [53.0]
    assert ev.routes[0].distance == pytest.approx(3.0 + 10.0)
    # away from the depot, the first trip serves only the parcels on board
    ev = evaluate(data, Solution([[1, 2]], [0]))
    assert any("serves only the customers whose parcels are on board" in r for r in ev.reasons)
    ev = evaluate(data, Solution([[2], [1]], [0, 0]))
    assert any("not delivered on its first trip" in r for r in ev.reasons)


def test_a_start_at_a_node_uses_its_rows() -> None:
    data = _line(2, epsilon=1.0, capacity=2)
    start = VehicleStart.at_node(data, 2, 7.0, onboard=(1,))
    assert start.travel_time is not None and start.travel_time.tolist() == data.travel_time[2].tolist()
    assert start.deviation is not None and start.deviation.tolist() == data.deviation[2].tolist()
    assert VehicleStart.at_node(data, 0, 3.0).at_depot
    with pytest.raises(InputError, match="not a node"):
        VehicleStart.at_node(data, 5)
    ev = evaluate(data.replace(starts=[start]), Solution([[1]], [0]))
    assert ev.routes[0].service_start.tolist() == [7.0 + 10.0 + 1.0]


def test_an_empty_vehicle_away_from_the_depot_drives_back_and_reloads() -> None:
    start = VehicleStart(time=50.0, travel_time=np.array([5.0, 3.0, 13.0]))
    data = _line(2, capacity=2, reload_time=4.0, epsilon=1.0, starts=[start])
    ev = evaluate(data, Solution([[1, 2]], [0]))
    assert ev.routes[0].departure == 50.0 + 5.0 + 1.0 + 4.0


def test_plans_name_their_vehicles_when_vehicles_differ() -> None:
    data = _line(2, vehicles=2, starts=[VehicleStart(10.0), VehicleStart()])
    with pytest.raises(InputError, match="say which vehicle drives each route"):
        evaluate(data, [[1], [2]])
    with pytest.raises(InputError, match="vehicle 2 is not one of the fleet"):
        evaluate(data, Solution([[1], [2]], [0, 2]))
    ev = evaluate(data, Solution([[1], [2]], [0, 1]))
    assert ev.routes[0].service_start.tolist() == [20.0]


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        (dict(max_trips=0), "at least one trip"),
        (dict(max_trips=1.5), "at least one trip"),
        (dict(reload_time=-1.0), "reload_time"),
        (dict(reload_time=float("nan")), "reload_time"),
        (dict(shift_end=float("nan")), "shift_end"),
        (dict(starts=[VehicleStart(), VehicleStart()]), "one VehicleStart per vehicle"),
        (dict(starts=[VehicleStart(onboard=(9,))]), "not a customer index"),
        (dict(starts=[VehicleStart(travel_time=[1.0, 2.0])]), "one entry per node"),
        (dict(starts=[VehicleStart(onboard=(1, 2))]), "above its capacity"),
    ],
)
def test_bad_trips_and_starts_are_clear_errors(changes: dict[str, object], match: str) -> None:
    with pytest.raises(InputError, match=match):
        _line(2).replace(**changes)


def test_a_start_needs_its_deviation_when_epsilon_differs_by_arc() -> None:
    eps = np.arange(9, dtype=float).reshape(3, 3)
    with pytest.raises(InputError, match="give the deviation of its legs"):
        _line(2, epsilon=eps, starts=[VehicleStart(travel_time=[1.0, 1.0, 1.0])])
    with pytest.raises(InputError, match="start: time"):
        VehicleStart(time=-1.0)


def test_subset_keeps_labels_and_reindexes_starts() -> None:
    data = _line(3, capacity=2, starts=[VehicleStart(5.0, [4.0, 1.0, 2.0, 3.0], onboard=(3,))], epsilon=1.0)
    sub = data.subset([3, 1])
    assert sub.node_ids.tolist() == [0, 3, 1]
    assert sub.starts[0].onboard == (1,)
    assert sub.starts[0].travel_time is not None and sub.starts[0].travel_time.tolist() == [4.0, 3.0, 1.0]
    assert sub.travel_time[1, 2] == data.travel_time[3, 1]
    with pytest.raises(InputError, match="left out"):
        data.subset([1, 2])


def _brute_force(data: ProblemData) -> float:
    """The least objective over every plan with explicit vehicles and trips, as the evaluator judges them."""
    best = math.inf
    n, k = data.num_customers, data.num_vehicles
    for order in itertools.permutations(data.customers):
        for owners in itertools.product(range(k), repeat=n):
            shares = [[c for c, o in zip(order, owners) if o == v] for v in range(k)]
            cuts_per = [
                [
                    cuts
                    for r in range(min(data.max_trips, max(1, len(s))))
                    for cuts in itertools.combinations(range(1, len(s)), r)
                ]
                for s in shares
            ]
            for cuts in itertools.product(*cuts_per):
                tours = []
                for share, cut in zip(shares, cuts):
                    bounds = [0, *cut, len(share)]
                    tours.append([share[a:b] for a, b in itertools.pairwise(bounds) if b > a])
                ev = evaluate(data, Solution.from_tours(tours))
                if ev.feasible:
                    best = min(best, ev.objective)
    return best


def _weighted(data: ProblemData, draw: st.DrawFn) -> ProblemData:
    weights = draw(st.sampled_from([{}, {"idle": 0.5}, {"distance": 1.0}, {"duration": 0.3, "idle": 1.0}]))
    return data.replace(objective=rc.Objective(**weights)) if weights else data


@st.composite
def _tiny(draw: st.DrawFn) -> ProblemData:
    data = draw(
        instances(
            max_customers=4,
            max_vehicles=2,
            uncertainty=("nominal", "box", "budget"),
            return_to_depot=None,
            trips=True,
            starts=draw(st.booleans()),
        )
    )
    return _weighted(data, draw)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_tiny())
def test_enumeration_equals_brute_force_with_trips_and_starts(data: ProblemData) -> None:
    best = _brute_force(data)
    res = rc.solve(data, "enumerate")
    if best == math.inf:
        assert res.status == "infeasible"
    else:
        assert res.status == "optimal"
        assert res.objective == pytest.approx(best, rel=1e-9, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_one_trip_and_default_starts_give_todays_optimum(draw: st.DataObject) -> None:
    data = draw.draw(instances(max_customers=5, max_vehicles=2, uncertainty=("nominal", "box", "budget")))
    today = rc.solve(data, "enumerate")
    # the tour path of the oracle, where a second trip always comes too late
    later = data.replace(max_trips=2, reload_time=5000.0)  # every due time is at most 1000
    assert not later.is_single_wave
    res = rc.solve(later, "enumerate")
    assert res.status == today.status
    if today.status == "optimal":
        assert res.objective == pytest.approx(today.objective, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_drawn_tour_plans_are_judged_without_errors(draw: st.DataObject) -> None:
    data = draw.draw(instances(max_customers=5, max_vehicles=2, trips=True, starts=True))
    plan = draw.draw(tour_plans(data))
    ev = evaluate(data, plan)
    assert len(ev.routes) == plan.num_routes
    if ev.feasible:
        best = rc.solve(data, "enumerate")
        assert best.objective is not None and best.objective <= ev.objective + 1e-9


# ---------------------------------------------------------------------- files, command line, reports


def _operated() -> ProblemData:
    """Three customers, two vehicles of capacity 1: one starts at customer 2's node carrying its parcel."""
    data = _line(3, vehicles=2, max_trips=2, reload_time=4.0, epsilon=1.0)
    start = VehicleStart(30.0, data.travel_time[2], onboard=(2,))
    return data.replace(starts=[VehicleStart(), start], name="operated")


def test_json_instances_keep_trips_and_starts(tmp_path: Path) -> None:
    from rccvrptw.io import read_instance, write_json

    data = _operated()
    path = write_json(data, tmp_path / "op.json")
    back = read_instance(path)
    assert back.max_trips == 2 and back.reload_time.tolist() == [4.0, 4.0]
    assert back.starts[1].onboard == (2,) and back.starts[1].time == 30.0
    assert back.starts[1].travel_time is not None
    assert back.starts[1].travel_time.tolist() == data.travel_time[2].tolist()
    plan = rc.solve(data, "enumerate").solution
    assert plan is not None
    assert evaluate(back, plan).objective == evaluate(data, plan).objective


def test_json_starts_by_node_id_and_their_errors(tmp_path: Path) -> None:
    from rccvrptw.errors import InstanceFormatError
    from rccvrptw.io import read_instance

    doc = {
        "nodes": [{"id": i, "x": 10.0 * i, "y": 0.0, "ready": 0, "due": 1000} for i in range(3)],
        "fleet": {"vehicles": 2, "capacity": 1, "max_trips": 2, "starts": [{"time": 5, "at": 2, "onboard": [2]}, {}]},
        "epsilon": 1.0,
    }
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    data = read_instance(path)
    assert data.starts[0].deviation is not None and data.starts[0].deviation.tolist() == [1.0, 1.0, 0.0]
    doc["fleet"]["starts"][0]["travel_time"] = [1, 2, 3]  # type: ignore[index]
    path.write_text(json.dumps(doc))
    with pytest.raises(InstanceFormatError, match=r"fleet\.starts\.0"):
        read_instance(path)


def test_result_json_names_vehicles_and_trips(tmp_path: Path) -> None:
    from rccvrptw.io import read_solution, write_solution

    data = _operated()
    res = rc.solve(data, "enumerate")
    doc = res.to_dict()
    assert len(doc["route_vehicle"]) == len(doc["routes"]) == len(doc["route_trip"])
    path = write_solution(res, tmp_path / "plan.json")
    assert read_solution(path, data) == res.solution
    assert res.solution is not None and res.solution.vehicles is not None
    if len(set(res.solution.vehicles)) < res.solution.num_routes:
        with pytest.raises(InputError, match="write it as JSON"):
            write_solution(res, tmp_path / "plan.sol")
    frame = res.schedule()
    assert {"vehicle", "trip"} <= set(frame.columns)


def test_cli_trips(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from rccvrptw.cli import main
    from rccvrptw.io import write_json

    path = str(write_json(_line(3, capacity=1, name="line"), tmp_path / "line.json"))
    out = tmp_path / "out.json"
    args = ["solve", path, "--method", "enumerate", "--max-trips", "3", "--reload-time", "2", "--quiet"]
    assert main([*args, "--output", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["route_vehicle"] == [0, 0, 0] and doc["route_trip"] == [0, 1, 2]
    assert doc["objective"] == pytest.approx(10 + (20 + 2 + 20) + (42 + 20 + 2 + 30))
    assert main(["solve", path, "--method", "enumerate", "--quiet"]) == 1  # one trip cannot serve three
    capsys.readouterr()
    for bad in (["--max-trips", "0"], ["--reload-time", "nan", "--max-trips", "2"], ["--reload-time", "3"]):
        try:
            code = main(["solve", path, "--method", "enumerate", *bad])
        except SystemExit as exc:  # argparse's own exit on a malformed value
            code = int(exc.code or 0)
        assert code == 2
        err = capsys.readouterr().err.strip()
        assert err and "Traceback" not in err


def test_monte_carlo_drives_trips_from_their_promised_departures() -> None:
    data = _line(2, max_trips=2, reload_time=5.0)
    plan = Solution([[1], [2]], [0, 0])
    sim = rc.simulate(data, plan, samples=4, seed=0)
    assert sim.customers["mean_start"].tolist() == pytest.approx(evaluate(data, plan).service_start[[1, 2]].tolist())


def test_plots_name_vehicles_and_trips() -> None:
    import matplotlib

    matplotlib.use("Agg")
    from rccvrptw.plotting import plot_schedule, plot_solution

    data = _operated()
    res = rc.solve(data, "enumerate")
    labels = plot_solution(data, res).get_legend_handles_labels()[1]
    assert any(label.startswith("vehicle 1, trip 0") for label in labels)
    plot_schedule(data, res)


def test_cli_keeps_the_files_uncertainty_set(tmp_path: Path) -> None:
    """A JSON instance's own ε stands unless an uncertainty option is given (it used to be reset to nominal)."""
    from rccvrptw.cli import main
    from rccvrptw.io import write_json

    data = _line(2, capacity=2, epsilon=2.0, name="eps")
    path = str(write_json(data, tmp_path / "eps.json"))
    out = tmp_path / "out.json"
    assert main(["solve", path, "--method", "enumerate", "--quiet", "--output", str(out)]) == 0
    assert json.loads(out.read_text())["objective"] == pytest.approx(rc.solve(data, "enumerate").objective)
    assert main(["solve", path, "--method", "enumerate", "--quiet", "--budget", "1", "--output", str(out)]) == 0
    budget = rc.solve(data.replace(budget=1), "enumerate").objective
    assert json.loads(out.read_text())["objective"] == pytest.approx(budget)
    assert main(["solve", path, "--method", "enumerate", "--quiet", "--epsilon", "0", "--output", str(out)]) == 0
    assert json.loads(out.read_text())["objective"] == pytest.approx(10 + 20)


def test_auto_proves_small_tour_instances_and_searches_larger_ones() -> None:
    from rccvrptw.solve import AUTO_TRIPS_EXACT_LIMIT, choose_method

    small = _line(3, capacity=1, max_trips=3)
    assert choose_method(small)[0] == "milp"
    big = _line(AUTO_TRIPS_EXACT_LIMIT + 1, capacity=2, vehicles=2, max_trips=3)
    method, why = choose_method(big)
    assert method == "hgs" and "trips" in why
    assert choose_method(big.replace(max_trips=1))[0] == "bp"
