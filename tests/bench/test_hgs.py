"""The HGS benchmark studies: cases, OR-Tools model, summaries, end to end on a tiny run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rccvrptw import InputError, ProblemData, evaluate
from rccvrptw.bench import hgs as bench
from rccvrptw.cli import main


def test_solomon_cases_take_the_bks_fleet() -> None:
    """Solomon instances get the vehicle count of their best-known VRPTW solution."""
    data = next(bench.solomon_cases(["C101"]))
    assert data.num_customers == 100 and data.num_vehicles == 10 and data.capacity[0] == 200


def test_large_instance_is_seeded() -> None:
    """The random large instance is reproducible and has enough fleet capacity."""
    a = bench.large_instance(50, seed=1)
    b = bench.large_instance(50, seed=1)
    assert np.array_equal(a.travel_time, b.travel_time)
    assert a.capacity.sum() >= a.demand.sum()


def test_ortools_plan_passes_the_evaluator(line3: ProblemData) -> None:
    """OR-Tools' plan on a tiny instance is feasible and scored by the evaluator."""
    pytest.importorskip("ortools")
    res = bench.solve_ortools(line3, 1.0)
    assert res.status == "feasible" and res.solution is not None
    assert res.objective == pytest.approx(evaluate(line3, res.solution).total_latency)


def test_summaries() -> None:
    """The summaries count matches and report relative differences."""
    rows = [
        {"instance": "X", "solver": "hgs", "objective": "90"},
        {"instance": "X", "solver": "ortools", "objective": "100"},
    ]
    text = bench.summarize_solomon(rows)
    assert "HGS better on 1" in text and "-10.0000%" in text
    rows2 = [
        {"study": "B", "epsilon": "0", "reference": "5", "matched": "True", "rel_diff": "0", "time_to_best_s": "0.1"},
        {"study": "B", "epsilon": "0", "reference": "", "matched": "False", "rel_diff": "", "time_to_best_s": "0.2"},
    ]
    line = bench.summarize_hgs_vs_milp(rows2).splitlines()[1].split()
    assert line[:5] == ["B", "0", "2", "1", "1"]
    assert math.isclose(float(line[6]), 0.1)


def test_solomon_cases_reject_unknown_names() -> None:
    """An instance that is not in the fleet table is an input error naming it."""
    with pytest.raises(InputError, match="X999"):
        list(bench.solomon_cases(["X999"]))


def test_hgs_vs_milp_frame_and_optima(tmp_path) -> None:
    """hgs_vs_milp returns one row per seed against the enumerated optimum; load_optima reads proven rows."""
    from rccvrptw.bench.generate import generate_instance

    case = generate_instance(5, 2, seed=0)
    frame = bench.hgs_vs_milp([("A", case)], epsilons=[0.0], seeds=2, max_no_improvement=50)
    assert list(frame.columns) == list(bench.MILP_COLUMNS) and len(frame) == 2
    assert (frame["reference_method"] == "enumerate").all() and frame["matched"].all()
    assert (frame["iterations"] > 0).all()
    table = bench.hgs_vs_milp_table(frame)
    assert table.loc[("A", 0.0), "matched"] == 2
    csv = tmp_path / "optima.csv"
    csv.write_text(
        "instance,epsilon,status,objective,gap\nX,0.0,optimal,10,0\nX,0.0,feasible,9,0.5\nY,5.0,feasible,3,0.1\n"
    )
    assert bench.load_optima(str(csv)) == {("X", 0.0): 10.0}


def test_bench_hgs_vs_milp_end_to_end(tmp_path, capsys) -> None:
    """One RC2 instance, one seed: the study writes a matched row."""
    out = tmp_path / "h.csv"
    code = main(
        [
            "bench",
            "hgs-vs-milp",
            "--parts",
            "B",
            "--instances",
            "rc_207.4",
            "--epsilons",
            "0",
            "--seeds",
            "1",
            "--no-improvement",
            "50",
            "--output",
            str(out),
            "--quiet",
        ]
    )
    assert code == 0
    from rccvrptw.bench.results import read_rows

    rows = {r["instance"]: r for r in read_rows(out)}
    assert rows["rc_207.4"]["matched"] == "True"
