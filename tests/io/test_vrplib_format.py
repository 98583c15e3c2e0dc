"""VRPLIB ``.vrp`` instances and ``.sol`` solutions: mapping, strict errors with lines, round trips."""

from __future__ import annotations

import itertools
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rccvrptw import InputError, InstanceFormatError, ProblemData, Solution, evaluate, solve
from rccvrptw.io import (
    detect_format,
    detect_solution_format,
    dump_solution_vrplib,
    dump_vrplib,
    open_horizon,
    parse_solution_vrplib,
    parse_vrplib,
    read_instance,
    read_solution,
    write_solution,
    write_vrplib,
)

DATA = Path(__file__).parent / "data"

TINY = (DATA / "tiny-n5-k2.vrp").read_text()


def test_read_cvrp_euclidean() -> None:
    """EUC_2D unrounded, fleet from the name's -kN, capacity from the file, labels 0..N-1."""
    d = read_instance(DATA / "tiny-n5-k2.vrp")
    assert d.name == "tiny-n5-k2" and d.num_customers == 4
    assert d.num_vehicles == 2 and d.capacity.tolist() == [10, 10]
    assert d.travel_time[0, 1] == 5 and d.travel_time[0, 2] == 10 and d.travel_time[1, 3] == 6
    assert d.travel_time[0, 4] == math.sqrt(2)
    assert d.node_ids.tolist() == [0, 1, 2, 3, 4]  # type: ignore[union-attr]
    assert d.demand.tolist() == [0, 4, 5, 3, 6] and d.service_time.tolist() == [0] * 5
    assert d.coordinates is not None and d.coordinates[3].tolist() == [-3, 4]
    assert not d.return_to_depot and d.is_nominal


def test_no_windows_open_to_a_horizon_no_route_reaches() -> None:
    """Without TIME_WINDOW_SECTION every window is [0, H]: H bounds every route, deviations included."""
    d = read_instance(DATA / "tiny-n5-k2.vrp", vehicles=1, capacity=100, epsilon=3.0, return_to_depot=True)
    assert d.ready.tolist() == [0] * 5
    assert np.all(d.due == d.due[0]) and d.due[0] == open_horizon(d.worst_travel_time, d.service_time)
    nominal = read_instance(DATA / "tiny-n5-k2.vrp", vehicles=1, capacity=100)
    assert nominal.due[0] < d.due[0]  # computed on d̄ + ε, not on d̄
    for order in itertools.permutations(d.customers):
        assert evaluate(d, [list(order)]).feasible, order


def test_rounding_conventions() -> None:
    """rounding='round' is TSPLIB's nearest integer; 'truncate' with decimals; bad values are errors."""
    assert parse_vrplib(TINY, rounding="round").travel_time[0, 4] == 1
    assert parse_vrplib(TINY, rounding="round", decimals=2).travel_time[0, 4] == 1.41
    assert parse_vrplib(TINY, rounding="truncate", decimals=1).travel_time[0, 4] == 1.4
    with pytest.raises(InputError, match="rounding 'nint'"):
        parse_vrplib(TINY, rounding="nint")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="decimals: set rounding"):
        parse_vrplib(TINY, decimals=1)
    with pytest.raises(InputError, match="rounding applies to EUC_2D"):
        read_instance(DATA / "tiny-explicit.vrp", vehicles=1, rounding="round")


def test_ceil_and_floor_types() -> None:
    """CEIL_2D and FLOOR_2D round by the type's definition."""
    assert parse_vrplib(TINY.replace("EUC_2D", "CEIL_2D")).travel_time[0, 4] == 2
    assert parse_vrplib(TINY.replace("EUC_2D", "FLOOR_2D")).travel_time[0, 4] == 1


def test_read_vrptw() -> None:
    """TIME_WINDOW and SERVICE_TIME sections, VEHICLES keyword."""
    d = read_instance(DATA / "tiny-vrptw.vrp")
    assert d.num_vehicles == 2 and d.capacity[0] == 5
    assert d.ready.tolist() == [0, 0, 0, 20] and d.due.tolist() == [100, 20, 20, 40]
    assert d.service_time.tolist() == [0, 2, 2, 2]
    res = solve(d, "enumerate")
    assert res.is_feasible() and res.objective == pytest.approx(5 + 5 + 20)  # 0-1-3 and 0-2


def test_service_time_keyword() -> None:
    """A SERVICE_TIME keyword is every customer's service time (the depot's stays 0)."""
    d = parse_vrplib(TINY.replace("CAPACITY : 10", "CAPACITY : 10\nSERVICE_TIME : 7"))
    assert d.service_time.tolist() == [0, 7, 7, 7, 7]


def test_explicit_matrix_and_fleet() -> None:
    """EXPLICIT LOWER_ROW travel times; a file without a fleet size needs vehicles."""
    with pytest.raises(InputError, match=r"tiny-explicit.vrp: the file gives no fleet size.*--vehicles"):
        read_instance(DATA / "tiny-explicit.vrp")
    d = read_instance(DATA / "tiny-explicit.vrp", vehicles=2)
    assert d.travel_time.tolist() == [[0, 5, 7, 4], [5, 0, 2, 6], [7, 2, 0, 3], [4, 6, 3, 0]]
    assert d.coordinates is None and d.num_vehicles == 2
    full = "\n".join(" ".join(str(int(v)) for v in row) for row in d.travel_time)
    text = (DATA / "tiny-explicit.vrp").read_text().replace("LOWER_ROW", "FULL_MATRIX")
    text = text.replace("5\n7 2\n4 6 3\n", full + "\n")
    assert np.array_equal(parse_vrplib(text, vehicles=2).travel_time, d.travel_time)


def test_overrides() -> None:
    """vehicles and capacity override the file; a missing CAPACITY needs capacity."""
    d = parse_vrplib(TINY, vehicles=3, capacity=12)
    assert d.num_vehicles == 3 and d.capacity[0] == 12
    with pytest.raises(InputError, match="no 'CAPACITY :' line"):
        parse_vrplib(TINY.replace("CAPACITY : 10\n", ""))
    assert parse_vrplib(TINY.replace("CAPACITY : 10\n", ""), capacity=10).capacity[0] == 10
    with pytest.raises(InstanceFormatError, match=r"t.vrp, line 18: node 5: demand 6 exceeds the vehicle capacity 5"):
        parse_vrplib(TINY, capacity=5, source="t.vrp")


def test_fleet_from_file_name() -> None:
    """Without VEHICLES or -kN in NAME, the file name's -kN gives the fleet."""
    text = TINY.replace("NAME : tiny-n5-k2", "NAME : tiny")
    assert parse_vrplib(text, file_name="P-n5-k3.vrp").num_vehicles == 3
    assert parse_vrplib(text.replace("TYPE : CVRP", "VEHICLES : 4\nTYPE : CVRP")).num_vehicles == 4


def test_standard_file_and_solution() -> None:
    """A-n32-k5 and its CVRPLIB optimum: labels match, distance 784 with rounded distances."""
    d = read_instance(DATA / "A-n32-k5.vrp", rounding="round")
    assert d.num_customers == 31 and d.num_vehicles == 5 and d.capacity[0] == 100
    sol = read_solution(DATA / "A-n32-k5.sol", d)
    assert sol.num_routes == 5 and sorted(sol.customers()) == list(d.customers)
    dist = d.travel_time
    length = sum(dist[0, r[0]] + sum(dist[a, b] for a, b in itertools.pairwise(r)) + dist[r[-1], 0] for r in sol.routes)
    assert length == 784
    assert evaluate(d, sol).feasible


def _lines(text: str) -> list[str]:
    return text.splitlines()


def _edit(text: str, line: int, new: str) -> str:
    rows = _lines(text)
    rows[line - 1] = new
    return "\n".join(rows) + "\n"


# Line numbers of tiny-n5-k2.vrp: 1 NAME, 4 DIMENSION, 5 EDGE_WEIGHT_TYPE, 7 NODE_COORD_SECTION,
# 8-12 nodes 1..5, 13 DEMAND_SECTION, 14-18 demands, 19 DEPOT_SECTION, 20 "1", 21 "-1".
@pytest.mark.parametrize(
    ("line", "new", "at", "message"),
    [
        (9, "2 abc 4", 9, "node 2: expected a finite number, found 'abc'"),
        (9, "2 nan 4", 9, "node 2: expected a finite number, found 'nan'"),
        (9, "2 3", 9, "NODE_COORD_SECTION: expected 'id x y', found '2 3'"),
        (15, "2", 15, "DEMAND_SECTION: expected 'id demand', found '2'"),
        (15, "2 -4", 15, "node 2: negative demand -4"),
        (14, "1 3", 14, "depot: demand 3; the depot's demand must be 0"),
        (16, "7 5", 16, "node id 7 is out of range 1..5"),
        (16, "4 5", 16, "node 4 where 3 was expected"),
        (16, "x 5", 16, "node id 'x' is not an integer"),
        (20, "2", 20, "the depot is node 2; rccvrptw needs the depot to be node 1"),
        (20, "1\n3", 21, "several depots (1, 3)"),
        (21, "", 19, "DEPOT_SECTION must end with -1"),
        (4, "DIMENSION : 5.5", 4, "DIMENSION: expected an integer >= 2"),
        (4, "DIMENSION : 6", 7, "NODE_COORD_SECTION has 5 rows; DIMENSION is 6"),
        (4, "DIMENSION : 4", 12, "NODE_COORD_SECTION has more than DIMENSION = 4 rows"),
        (5, "EDGE_WEIGHT_TYPE : GEO", 5, "EDGE_WEIGHT_TYPE 'GEO' is not supported"),
        (3, "TYPE : TSP", 3, "TYPE 'TSP' is not read"),
        (6, "CAPACITY : -1", 6, "CAPACITY: expected a positive number"),
        (6, "DISTANCE : 100", 6, "route length limits (DISTANCE) are not part of the problem"),
        (6, "COLOUR : red", 6, "unknown keyword 'COLOUR'"),
        (2, "NAME : again", 2, "NAME is given twice (first on line 1)"),
        (13, "PICKUP_SECTION", 13, "PICKUP_SECTION is not read"),
        (12, "5 1 1\nVEHICLES : 2", 13, "a 'KEYWORD : value' line after NODE_COORD_SECTION"),
        (12, "5 1 1 EOF", 12, "'EOF' inside a line"),
        (1, "hello", 1, "expected 'KEYWORD : value' or a *_SECTION header"),
    ],
)
def test_errors_name_file_and_line(line: int, new: str, at: int, message: str) -> None:
    """Every malformed entry is an InstanceFormatError naming the file and the line."""
    with pytest.raises(InstanceFormatError, match=re.escape(message)) as info:
        parse_vrplib(_edit(TINY, line, new), source="bad.vrp")
    assert str(info.value).startswith(f"bad.vrp, line {at}:"), str(info.value)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("TYPE : CVRP\n", "", "missing 'TYPE :' line"),
        ("DEMAND_SECTION\n1 0\n2 4\n3 5\n4 3\n5 6\n", "", "missing DEMAND_SECTION"),
        ("DEPOT_SECTION\n1\n-1\n", "", "missing DEPOT_SECTION"),
        ("TYPE : CVRP", "TYPE : VRPTW", "missing TIME_WINDOW_SECTION"),
        ("EUC_2D", "EXPLICIT", "EXPLICIT edge weights need 'EDGE_WEIGHT_FORMAT"),
    ],
)
def test_missing_parts(old: str, new: str, message: str) -> None:
    """Missing keywords and sections name the file."""
    assert old in TINY
    with pytest.raises(InstanceFormatError, match=message) as info:
        parse_vrplib(TINY.replace(old, new), source="bad.vrp")
    assert str(info.value).startswith("bad.vrp")


def test_window_and_matrix_errors() -> None:
    """A window with ready > due, a short matrix row and a wrong LOWER_ROW count name their line."""
    vrptw = (DATA / "tiny-vrptw.vrp").read_text()
    with pytest.raises(InstanceFormatError, match=r"w.vrp, line 22: node 4: ready time 50 is after due time 40"):
        parse_vrplib(vrptw.replace("4 20 40", "4 50 40"), source="w.vrp")
    with pytest.raises(InstanceFormatError, match=r"line 19: depot: ready time 5; routes leave the depot at time 0"):
        parse_vrplib(vrptw.replace("1 0 100", "1 5 100"), source="w.vrp")
    with pytest.raises(InstanceFormatError, match=r"line 24: service times given both"):
        parse_vrplib(vrptw.replace("CAPACITY : 5", "CAPACITY : 5\nSERVICE_TIME : 1"), source="w.vrp")
    explicit = (DATA / "tiny-explicit.vrp").read_text()
    with pytest.raises(InstanceFormatError, match=r"e.vrp, line 8: EDGE_WEIGHT_SECTION: 5 entries; .* needs 6"):
        parse_vrplib(explicit.replace("4 6 3\n", "4 6\n"), vehicles=1, source="e.vrp")
    with pytest.raises(InstanceFormatError, match=r"e.vrp, line 11: EDGE_WEIGHT_SECTION: expected a finite number"):
        parse_vrplib(explicit.replace("4 6 3\n", "4 six 3\n"), vehicles=1, source="e.vrp")
    full = explicit.replace("LOWER_ROW", "FULL_MATRIX").replace("5\n7 2\n4 6 3\n", "0 5 7 4\n5 0 2\n7 2 0 3\n4 6 3 0\n")
    with pytest.raises(InstanceFormatError, match=r"line 10: EDGE_WEIGHT_SECTION: row 2 has 3 entries, expected 4"):
        parse_vrplib(full, vehicles=1, source="e.vrp")


def test_collects_several_problems() -> None:
    """Problems are collected: the first is shown with a count of the others."""
    text = _edit(_edit(TINY, 9, "2 abc 4"), 15, "2 -4")
    with pytest.raises(InstanceFormatError, match=r"line 9: .*\(and 1 more problem\(s\)\)") as info:
        parse_vrplib(text, source="bad.vrp")
    assert [line for line, _ in info.value.problems] == [9, 15]


def test_missing_package_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the vrplib extra, reading a .vrp file says how to install it."""
    monkeypatch.setitem(sys.modules, "vrplib.parse", None)
    with pytest.raises(InputError, match=r'pip install "rccvrptw\[vrplib\]"'):
        parse_vrplib(TINY)


def test_detect_format_by_content(tmp_path: Path) -> None:
    """VRPLIB is told by its keyword header, whatever the file is called."""
    assert detect_format(TINY) == "vrplib"
    assert detect_format("# a comment\n\nDIMENSION : 3\n") == "vrplib"
    renamed = tmp_path / "instance.json"
    renamed.write_text(TINY)
    assert read_instance(renamed).name == "tiny-n5-k2"


# ---------------------------------------------------------------------- round trips


@st.composite
def nominal_instances(draw: st.DrawFn) -> ProblemData:
    """A nominal instance with a homogeneous fleet, exact floats, with or without coordinates."""
    n = draw(st.integers(1, 7))
    floats = st.floats(0, 1e4, allow_nan=False, allow_infinity=False)
    matrix = np.array(draw(st.lists(st.lists(floats, min_size=n + 1, max_size=n + 1), min_size=n + 1, max_size=n + 1)))
    ready = np.array(draw(st.lists(floats, min_size=n + 1, max_size=n + 1)))
    width = np.array(draw(st.lists(floats, min_size=n + 1, max_size=n + 1)))
    demand = np.array(draw(st.lists(st.integers(0, 9), min_size=n + 1, max_size=n + 1)), dtype=float)
    coords = None
    if draw(st.booleans()):
        coords = np.array(draw(st.lists(st.tuples(floats, floats), min_size=n + 1, max_size=n + 1)))
    ready[0] = 0.0
    return ProblemData(
        travel_time=matrix,
        ready=ready,
        due=ready + width,
        service_time=np.array(draw(st.lists(floats, min_size=n + 1, max_size=n + 1))),
        demand=demand,
        capacity=float(draw(st.integers(9, 30))),
        vehicles=draw(st.integers(1, 4)),
        name=draw(st.sampled_from(["x", "A-n9-k2", "random instance"])),
        coordinates=coords,
    )


@settings(max_examples=60, deadline=None)
@given(data=nominal_instances())
def test_instance_round_trip(data: ProblemData) -> None:
    """dump_vrplib → parse_vrplib gives the same instance, bit for bit."""
    back = parse_vrplib(dump_vrplib(data))
    for name in ("travel_time", "ready", "due", "service_time", "demand", "capacity", "node_ids"):
        assert np.array_equal(getattr(back, name), getattr(data, name)), name
    assert back.name == data.name and back.num_vehicles == data.num_vehicles
    if data.coordinates is None:
        assert back.coordinates is None
    else:
        assert back.coordinates is not None and np.array_equal(back.coordinates, data.coordinates)


@settings(max_examples=40, deadline=None)
@given(
    points=st.lists(
        st.tuples(st.integers(-50, 50), st.integers(-50, 50)).map(lambda p: (p[0] / 4, p[1] / 4)),
        min_size=2,
        max_size=8,
    )
)
def test_euclidean_matches_from_coordinates(points: list[tuple[float, float]]) -> None:
    """EUC_2D distances equal ProblemData.from_coordinates', coincident points included (no NaN)."""
    n = len(points)
    lines = ["NAME : p", "TYPE : CVRP", f"DIMENSION : {n}", "VEHICLES : 1", "CAPACITY : 100"]
    lines += ["EDGE_WEIGHT_TYPE : EUC_2D"]
    lines += ["NODE_COORD_SECTION", *(f"{i + 1} {x} {y}" for i, (x, y) in enumerate(points))]
    lines += ["DEMAND_SECTION", *(f"{i + 1} {int(i > 0)}" for i in range(n)), "DEPOT_SECTION", "1", "-1", "EOF"]
    d = parse_vrplib("\n".join(lines))
    ref = ProblemData.from_coordinates(points, ready=[0] * n, due=[1] * n, capacity=100, vehicles=1)
    assert np.array_equal(d.travel_time, ref.travel_time)


def test_write_vrplib_refuses_what_it_cannot_say(tmp_path: Path) -> None:
    """Deviations, mixed fleets, return_to_depot and custom labels are not written silently."""
    d = read_instance(DATA / "tiny-vrptw.vrp")
    path = write_vrplib(d, tmp_path / "out.vrp")
    assert np.array_equal(read_instance(path).travel_time, d.travel_time)
    for variant, message in (
        (d.replace(epsilon=1.0), "deviations"),
        (d.replace(capacity=[5.0, 3.0]), "heterogeneous"),
        (d.replace(return_to_depot=True), "return_to_depot"),
        (d.replace(node_ids=[0, 5, 6, 7]), "relabel"),
        (d.replace(name="a\nb"), "NAME"),
    ):
        with pytest.raises(InputError, match=message):
            dump_vrplib(variant)


@st.composite
def plans(draw: st.DrawFn) -> tuple[ProblemData, list[list[int]]]:
    """An instance with labels 0..n and a random partition of its customers into routes."""
    n = draw(st.integers(1, 9))
    order = draw(st.permutations(list(range(1, n + 1))))
    cuts = sorted(draw(st.sets(st.integers(1, max(1, n - 1)), max_size=n - 1))) if n > 1 else []
    routes = [order[a:b] for a, b in itertools.pairwise([0, *cuts, n])]
    data = ProblemData(np.ones((n + 1, n + 1)), ready=[0] * (n + 1), due=[99] * (n + 1), capacity=n, vehicles=n)
    return data, routes


@settings(max_examples=60, deadline=None)
@given(plan=plans(), cost=st.one_of(st.none(), st.floats(0, 1e6, allow_nan=False)))
def test_solution_round_trip(plan: tuple[ProblemData, list[list[int]]], cost: float | None) -> None:
    """dump_solution_vrplib → parse_solution_vrplib gives the same routes."""
    data, routes = plan
    text = dump_solution_vrplib(routes, cost)
    assert detect_solution_format(text) == "vrplib"
    assert parse_solution_vrplib(text, data) == Solution.from_labels(data, routes)
    if cost is not None:
        assert float(text.splitlines()[-1].split()[1]) == cost


@pytest.mark.parametrize(
    ("text", "at", "message"),
    [
        ("Route #1: 1 x\n", 1, "customer 'x' is not an integer"),
        ("Route #1: 1\nRoute #2: 0 2\n", 2, "route contains the depot 0"),
        ("Route #1: 1 9\n", 1, "customer 9 is not in the instance"),
        ("Route #1: 1 2\n\nRoute #2: 3 1\n", 3, "customer 1 is already on line 1"),
        ("Route #1:\n", 1, "empty route"),
        ("Route #1: 1\nCost abc\n", 2, "Cost: expected a number"),
        ("Route #1: 1\nnonsense\n", 2, "expected 'Route #k: customers'"),
        ("Cost 12\n", None, "no 'Route #k: ...' line"),
    ],
)
def test_solution_errors(text: str, at: int | None, message: str) -> None:
    """Malformed route lines name the file and the line."""
    data = ProblemData(np.ones((4, 4)), ready=[0] * 4, due=[9] * 4, capacity=3, vehicles=2)
    with pytest.raises(InstanceFormatError, match=message) as info:
        parse_solution_vrplib(text, data, source="s.sol")
    assert str(info.value).startswith(f"s.sol, line {at}:" if at else "s.sol:")


def test_write_and_read_sol_files(tmp_path: Path) -> None:
    """write_solution writes .sol for a .sol path (or format='vrplib'), atomically; read_solution reads it."""
    d = read_instance(DATA / "tiny-vrptw.vrp")
    res = solve(d, "enumerate")
    out = write_solution(res, tmp_path / "plan.sol")
    text = out.read_text()
    assert text.startswith("Route #1: ") and text.splitlines()[-1] == f"Cost {res.objective:g}"
    assert read_solution(out, d) == res.solution
    other = write_solution(res.to_dict(), tmp_path / "plan.txt", format="vrplib")
    assert other.read_text() == text and read_solution(other, d, format="vrplib") == res.solution
    assert read_solution(write_solution(res, tmp_path / "plan.json"), d) == res.solution
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json", "plan.sol", "plan.txt"]  # no temporary left
    with pytest.raises(InputError, match="format 'xml'"):
        write_solution(res, tmp_path / "x.sol", format="xml")
    with pytest.raises(InputError, match="no routes"):
        write_solution({"routes": [], "objective": None}, tmp_path / "none.sol")
    with pytest.raises(InputError, match="not a solution file"):
        read_solution(DATA / "tiny-vrptw.vrp", d)
