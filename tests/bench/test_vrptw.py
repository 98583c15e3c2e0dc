"""The classical VRPTW study (``bench vrptw``): instances on the best-known convention, PyVRP's
conversion, the evaluator's distance of every plan, the CSV and its resumption."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rccvrptw import InputError, ProblemData, evaluate, solve
from rccvrptw.bench import vrptw as bench
from rccvrptw.bench.instances import BestKnown, bundled, solomon_best_known, solomon_fleet
from rccvrptw.bench.results import ResultsWriter, read_rows
from rccvrptw.cli import main
from rccvrptw.io import parse_solomon
from rccvrptw.methods import get_method
from rccvrptw.objective import Objective
from rccvrptw.result import Result

#: Instances cut to their depot and first 8 customers, and their fleet (it binds on R101: with
#: 4 vehicles the optimum is shorter, see test_fleet_binds_on_the_r101_cut).
CUTS = {"C101": 3, "R101": 3}


def cut_text(name: str, customers: int) -> str:
    """The bundled Solomon file ``name`` with only the depot and its first ``customers`` customers."""
    lines = bundled("solomon").joinpath(f"{name}.txt").read_text(encoding="utf-8").splitlines()
    depot = next(i for i, line in enumerate(lines) if len(line.split()) == 7 and line.split()[0] == "0")
    return "\n".join(lines[: depot + 1 + customers]) + "\n"


def cut(name: str, vehicles: int, customers: int = 8) -> ProblemData:
    """A cut of ``name`` as the study reads instances (arcs truncated to 0.1, return, distance only)."""
    data = parse_solomon(cut_text(name, customers), vehicles=vehicles, decimals=1, rounding="truncate")
    return data.replace(return_to_depot=True, objective=bench.VRPTW_OBJECTIVE)


def route_distance(data: ProblemData, routes: tuple[tuple[int, ...], ...]) -> float:
    """Σ travel along every route, depot to depot, straight from the matrix."""
    d = data.travel_time
    return float(sum(sum(d[a, b] for a, b in zip((0, *r), (*r, 0), strict=True)) for r in routes))


@pytest.fixture(scope="module")
def cut_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A data folder of two cuts and their best-known table, the optimum by enumeration (× 10)."""
    folder = tmp_path_factory.mktemp("vrptw_cuts")
    lines = ["instance,vehicles,bks_distance_x10_floor1dec,lkh3_value_x10,gap_percent"]
    for name, vehicles in CUTS.items():
        (folder / f"{name}.txt").write_text(cut_text(name, 8), encoding="utf-8")
        optimum = solve(cut(name, vehicles), "enumerate")
        assert optimum.status == "optimal" and optimum.objective is not None
        scaled = round(optimum.objective * 10)
        lines.append(f"{name},{vehicles},{scaled},{scaled},0.00")
    (folder / "vrptw_bks_distance_lkh3_x10.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return folder


def test_fleet_binds_on_the_r101_cut() -> None:
    """The R101 cut's optimum with 3 vehicles is longer than with 4: the study's fleet is a constraint."""
    three, four = (solve(cut("R101", k), "enumerate").objective for k in (3, 4))
    assert three is not None and four is not None and three > four + 0.5


# ---------------------------------------------------------------------- instances


def test_best_known_table_is_the_truncated_distance_convention() -> None:
    """56 instances, distances ÷ 10, the fleets of the Solomon study; C101's is the DIMACS 827.3."""
    table = solomon_best_known()
    assert len(table) == 56
    assert table["C101"] == BestKnown(vehicles=10, distance=827.3)
    assert table["RC208"] == BestKnown(vehicles=4, distance=776.1)
    assert {name: best.vehicles for name, best in table.items()} == solomon_fleet()


def test_vrptw_instance_is_the_classical_problem() -> None:
    """Arcs truncated to one decimal, the best-known fleet, the return constrained, distance alone."""
    ((data, best),) = bench.vrptw_cases(["c101"])
    assert data.name == "C101" and best == 827.3
    assert data.num_vehicles == 10 and data.return_to_depot and data.is_nominal
    assert data.objective.weights == {"latency": 0.0, "idle": 0.0, "distance": 1.0, "duration": 0.0}
    points = data.coordinates
    assert points is not None
    exact = np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=2))
    tenths = data.travel_time * 10
    assert np.allclose(tenths, np.round(tenths), atol=1e-9)
    assert np.all(data.travel_time <= exact + 1e-12) and np.all(data.travel_time > exact - 0.1)


def test_instance_selection() -> None:
    assert [d.name for d, _ in bench.vrptw_cases(classes=["rc2"])] == [f"RC20{i}" for i in range(1, 9)]
    assert [d.name for d, _ in bench.vrptw_cases(["R101", "C201", "R205"], classes=["R1", "R2"])] == ["R101", "R205"]
    with pytest.raises(InputError, match="X999"):
        list(bench.vrptw_cases(["X999"]))
    with pytest.raises(InputError, match="classes"):
        list(bench.vrptw_cases(classes=["R3"]))
    with pytest.raises(InputError, match="no instance"):
        list(bench.vrptw_cases(["C101"], classes=["R1"]))


def test_instance_class() -> None:
    assert [bench.instance_class(n) for n in ("C101", "c208", "R112", "R211", "RC105", "RC208")] == [
        "C1",
        "C2",
        "R1",
        "R2",
        "RC1",
        "RC2",
    ]
    with pytest.raises(InputError, match="Solomon"):
        bench.instance_class("rc_204.3")


# ---------------------------------------------------------------------- PyVRP


def test_pyvrp_solves_on_our_matrix() -> None:
    """What PyVRP is given is our instance × 10, exactly: distances and durations, windows, service, fleet."""
    pytest.importorskip("pyvrp")
    data = cut("R101", 3)
    pv = bench.pyvrp_model(data).data()
    n = data.num_customers
    assert pv.num_clients == n and pv.num_depots == 1 and pv.num_vehicles == 3
    off = ~np.eye(n + 1, dtype=bool)
    for matrix in (pv.distance_matrix(0), pv.duration_matrix(0)):
        assert matrix.dtype.kind == "i"
        assert np.array_equal(matrix[off] / 10, data.travel_time[off])
    clients = pv.clients()
    assert [c.tw_early / 10 for c in clients] == data.ready[1:].tolist()
    assert [c.tw_late / 10 for c in clients] == data.due[1:].tolist()
    assert [c.service_duration / 10 for c in clients] == data.service_time[1:].tolist()
    assert [c.delivery[0] for c in clients] == data.demand[1:].tolist()
    (depot,) = pv.depots()
    assert (depot.tw_early / 10, depot.tw_late / 10) == (data.ready[0], data.due[0])
    (vehicles,) = pv.vehicle_types()
    assert vehicles.num_available == 3 and vehicles.capacity == [200]
    assert vehicles.tw_late / 10 == data.due[0]


def test_pyvrp_refuses_what_is_not_the_classical_vrptw() -> None:
    pytest.importorskip("pyvrp")
    data = cut("C101", 3)
    with pytest.raises(InputError, match="distance alone"):
        bench.pyvrp_model(data.replace(objective=Objective()))
    with pytest.raises(InputError, match="return_to_depot"):
        bench.pyvrp_model(data.replace(return_to_depot=False))
    with pytest.raises(InputError, match="uncertainty"):
        bench.pyvrp_model(data.replace(epsilon=1.0))
    unrounded = parse_solomon(cut_text("C101", 8), vehicles=3).replace(
        return_to_depot=True, objective=bench.VRPTW_OBJECTIVE
    )
    with pytest.raises(InputError, match="multiples of 1/10"):
        bench.pyvrp_model(unrounded)


@pytest.mark.parametrize(("name", "vehicles"), sorted(CUTS.items()))
def test_pyvrp_plan_is_scored_by_the_evaluator(name: str, vehicles: int) -> None:
    """PyVRP's distance ÷ 10 is the evaluator's distance of its plan, and the cut's optimum."""
    pytest.importorskip("pyvrp")
    data = cut(name, vehicles)
    res = bench.solve_pyvrp(data, 1.0, seed=0)
    assert res.status == "feasible" and res.solution is not None
    assert isinstance(res.info, bench.PyvrpInfo) and res.info.feasible
    ev = evaluate(data, res.solution)
    assert ev.feasible and res.solution.num_routes <= vehicles
    assert math.isclose(ev.terms["distance"], res.info.distance, rel_tol=1e-12)
    assert math.isclose(route_distance(data, res.solution.routes), res.info.distance, rel_tol=1e-12)
    optimum = solve(data, "enumerate")
    assert optimum.objective is not None
    assert res.info.distance == pytest.approx(optimum.objective, rel=1e-12)


# ---------------------------------------------------------------------- HGS


def test_hgs_is_called_through_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    """The HGS side is ``solve(data, "hgs", time_limit=T, seed=s)``."""
    import importlib

    module = importlib.import_module("rccvrptw.solve")  # the package's `solve` is the function
    calls = []
    data = cut("C101", 3)

    def fake(data: ProblemData, method: str, **options: object) -> Result:
        calls.append((data.name, method, options))
        return Result(data=data, status="no_solution", method=method)

    monkeypatch.setattr(module, "solve", fake)
    assert bench.solve_hgs(data, 7.0, 3).status == "no_solution"
    assert calls == [(data.name, "hgs", {"time_limit": 7.0, "seed": 3})]


def test_hgs_row_is_a_refusal_or_a_checked_plan(cut_folder: Path) -> None:
    """The real HGS on a cut: a ``refused`` row with its reason while it does not honour distance, else
    a feasible plan whose evaluator distance is at least the optimum."""
    ((data, best),) = bench.vrptw_cases(["R101"], directory=cut_folder)
    key = dict(instance="R101", solver="hgs", seed=0, time_limit=1.0)
    (row,) = bench.vrptw_case(key, data, best)
    reason = get_method("hgs").supports(data)
    if reason is not None:
        assert row["status"] == "refused" and row["message"] == reason and row["feasible"] is False
        assert "distance" in reason
    else:
        assert row["status"] == "feasible" and row["feasible"] is True
        assert row["distance"] >= best - 1e-9 and row["gap_percent"] >= -1e-9


# ---------------------------------------------------------------------- the study


def _enumerate(data: ProblemData, time_limit: float, seed: int) -> Result:
    """A stand-in for HGS that honours the distance objective (the oracle; the cuts have 8 customers)."""
    return solve(data, "enumerate")


def _refuse(data: ProblemData, time_limit: float, seed: int) -> Result:
    raise InputError("this solver does not take the distance objective")


def test_study_writes_every_row_and_resumes(cut_folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pyvrp")
    monkeypatch.setitem(bench.VRPTW_SOLVERS, "hgs", _enumerate)
    cases = list(bench.vrptw_cases(directory=cut_folder))
    out = tmp_path / "vrptw.csv"
    writer = ResultsWriter(out, bench.VRPTW_COLUMNS, bench.VRPTW_KEY)
    frame = bench.vrptw_study(cases, time_limit=1.0, writer=writer)
    assert len(frame) == 4
    rows = read_rows(out)
    assert list(rows[0]) == list(bench.VRPTW_COLUMNS)
    assert [(r["instance"], r["solver"]) for r in rows] == [
        ("C101", "hgs"),
        ("C101", "pyvrp"),
        ("R101", "hgs"),
        ("R101", "pyvrp"),
    ]
    table = solomon_best_known(cut_folder)
    for r in rows:
        assert r["status"] == ("optimal" if r["solver"] == "hgs" else "feasible") and r["feasible"] == "True"
        assert r["class"] == r["instance"][:2] and r["n"] == "8" and r["vehicles"] == "3"
        assert float(r["best_known"]) == table[r["instance"]].distance
        assert float(r["distance"]) == pytest.approx(float(r["best_known"]), rel=1e-12)
        assert float(r["gap_percent"]) == 0.0
        assert 1 <= int(r["routes"]) <= 3
        assert float(r["solver_distance"]) == pytest.approx(float(r["distance"]), rel=1e-12)

    again = ResultsWriter(out, bench.VRPTW_COLUMNS, bench.VRPTW_KEY, resume=True)
    assert bench.vrptw_study(cases, time_limit=1.0, writer=again).empty
    assert read_rows(out) == rows

    table_ = bench.vrptw_class_table(rows)
    assert table_.loc[("all", "pyvrp"), "feasible"] == 2
    assert table_.loc[("C1", "hgs"), "mean_gap_percent"] == 0.0
    text = bench.summarize_vrptw(rows)
    assert "R101" in text and "mean_gap_%" in text
    assert "mean gap, hgs - pyvrp, on the 2 instance(s) every solver solved: +0.000 points" in text


def test_a_refusal_is_a_row_and_the_study_goes_on(
    cut_folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("pyvrp")
    monkeypatch.setitem(bench.VRPTW_SOLVERS, "hgs", _refuse)
    cases = list(bench.vrptw_cases(["C101"], directory=cut_folder))
    writer = ResultsWriter(tmp_path / "v.csv", bench.VRPTW_COLUMNS, bench.VRPTW_KEY)
    bench.vrptw_study(cases, time_limit=1.0, writer=writer)
    refused, pyvrp = writer.rows()
    assert refused["status"] == "refused" and refused["feasible"] == "False" and refused["distance"] == ""
    assert refused["message"] == "this solver does not take the distance objective"
    assert pyvrp["status"] == "feasible"
    assert "hgs refused 1 instance(s): this solver does not take the distance objective" in bench.summarize_vrptw(
        writer.rows()
    )

    # Once the solver takes the objective, resuming after drop_refused runs it on those instances only.
    monkeypatch.setitem(bench.VRPTW_SOLVERS, "hgs", _enumerate)
    assert bench.drop_refused(tmp_path / "v.csv") == 1
    assert bench.drop_refused(tmp_path / "v.csv") == 0
    resumed = ResultsWriter(tmp_path / "v.csv", bench.VRPTW_COLUMNS, bench.VRPTW_KEY, resume=True)
    frame = bench.vrptw_study(cases, time_limit=1.0, writer=resumed)
    assert frame["solver"].tolist() == ["hgs"]
    hgs, again = resumed.rows()
    assert hgs["status"] == "optimal" and again == pyvrp
    assert bench.drop_refused(tmp_path / "missing.csv") == 0


def test_study_options_are_checked() -> None:
    cases = list(bench.vrptw_cases(["C101"]))
    with pytest.raises(InputError, match="solvers"):
        bench.vrptw_sweep(cases, solvers=["ortools"])
    with pytest.raises(InputError, match="time_limit"):
        bench.vrptw_sweep(cases, time_limit=0.0)


# ---------------------------------------------------------------------- command line


def test_bench_vrptw_command(cut_folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("pyvrp")
    out = tmp_path / "cli.csv"
    common = ["bench", "vrptw", "--data-dir", str(cut_folder), "--output", str(out), "--quiet"]
    assert main([*common, "--solvers", "pyvrp", "--time-limit", "1", "--instances", "R101"]) == 0
    printed = capsys.readouterr().out
    assert "R101" in printed and "pyvrp" in printed and "mean_gap_%" in printed
    (row,) = read_rows(out)
    assert (row["instance"], row["solver"], row["time_limit"], row["status"]) == ("R101", "pyvrp", "1.0", "feasible")
    assert main([*common, "--solvers", "pyvrp", "--time-limit", "1", "--classes", "R1", "--resume"]) == 0
    assert read_rows(out) == [row]


def test_bench_vrptw_command_exits_1_on_a_refusal(
    cut_folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(bench.VRPTW_SOLVERS, "hgs", _refuse)
    out = tmp_path / "refused.csv"
    args = ["bench", "vrptw", "--data-dir", str(cut_folder), "--output", str(out), "--solvers", "hgs"]
    assert main([*args, "--time-limit", "1", "--instances", "C101"]) == 1
    assert "hgs refused 1 instance(s)" in capsys.readouterr().out
    assert [r["status"] for r in read_rows(out)] == ["refused"]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--jobs", "2"], "--jobs does not apply"),
        (["--dask", "tcp://127.0.0.1:1"], "--dask does not apply"),
        (["--instances", "X999"], "X999"),
        (["--solvers", "hgs,ortools"], "ortools"),
    ],
)
def test_bench_vrptw_bad_options(
    extra: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bad.csv"
    assert main(["bench", "vrptw", "--output", str(out), "--time-limit", "1", *extra]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_missing_pyvrp_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without PyVRP the study says how to install it, before any case runs; HGS alone does not need it."""
    import sys

    monkeypatch.setitem(sys.modules, "pyvrp", None)  # import pyvrp now raises ImportError
    cases = list(bench.vrptw_cases(["C101"]))
    with pytest.raises(InputError, match=r"pip install 'pyvrp>=0\.14'"):
        bench.vrptw_sweep(cases, solvers=["hgs", "pyvrp"])
    assert [c.label for c in bench.vrptw_sweep(cases, solvers=["hgs"])] == ["C101 hgs"]
