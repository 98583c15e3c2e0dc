"""``rccvrptw bench paper|rc2``: generator, CSV rows, resume, summary and plots, end to end."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest

from rccvrptw import InputError, evaluate, solve
from rccvrptw.bench.generate import generate_instance, paper_capacity
from rccvrptw.bench.paper import (
    COLUMNS,
    KEY,
    check_formulations,
    method_of,
    paper_cases,
    rc2_cases,
    run_cases,
    speedups,
    summarize,
    summary_table,
)
from rccvrptw.bench.results import ResultsWriter, read_rows
from rccvrptw.cli import main

REPO = Path(__file__).resolve().parents[2]
SUMMARY_COLUMNS = ["proved", "runs", "median_s", "max_s"]


def test_paper_capacity_rule() -> None:
    """c = ⌈2n/K⌉ as in the paper."""
    assert [paper_capacity(11, k) for k in (2, 4, 6, 8, 10)] == [11, 6, 4, 3, 3]


@pytest.mark.parametrize("regime", ["tight", "loose"])
@pytest.mark.parametrize("vehicles", [1, 2, 3])
def test_generated_instances_are_feasible_and_reproducible(regime: str, vehicles: int) -> None:
    """A generated instance is the same for the same seed, and feasible at ε = 5 (enumeration)."""
    a = generate_instance(6, vehicles, seed=3, regime=regime)
    b = generate_instance(6, vehicles, seed=3, regime=regime)
    assert (a.travel_time == b.travel_time).all() and (a.ready == b.ready).all() and (a.due == b.due).all()
    assert a.num_vehicles == vehicles and a.capacity[0] == paper_capacity(6, vehicles)
    res = solve(a.replace(epsilon=5.0), "enumerate")
    assert res.status == "optimal" and evaluate(a.replace(epsilon=5.0), res.solution).feasible  # type: ignore[arg-type]


def test_generator_rejects_bad_input() -> None:
    """Unknown regimes and fleets too small for the customers are refused clearly."""
    with pytest.raises(InputError, match="regime"):
        generate_instance(5, 2, regime="medium")
    with pytest.raises(InputError, match="cannot carry"):
        generate_instance(5, 2, capacity=2)


def test_bench_paper_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A tiny paper run writes one row per instance × formulation × ε, resumes, summarises and plots."""
    out = tmp_path / "paper.csv"
    args = [
        "bench", "paper", "--customers", "5", "--vehicles", "2,3", "--seeds", "1", "--regimes", "tight",
        "--formulations", "seed,strong", "--epsilon", "0,5", "--time-limit", "20", "--instances", "rc_207.4",
        "--output", str(out), "--plot", str(tmp_path / "fig"), "--quiet",
    ]  # fmt: skip
    assert main(args) == 0
    rows = read_rows(out)
    # A: 2 K × 1 seed × 2 ε × 2 formulations; B (--vehicles applies too): 1 instance × 2 K × 2 ε × 2.
    assert len(rows) == 8 + 8
    assert set(COLUMNS) <= set(rows[0])
    assert all(r["status"] == "optimal" for r in rows)
    by_key: dict[tuple[str, str, str], list[float]] = {}
    for r in rows:
        by_key.setdefault((r["instance"], r["vehicles"], r["epsilon"]), []).append(float(r["objective"]))
    assert all(max(v) - min(v) < 1e-6 for v in by_key.values())  # seed and strong agree
    text = capsys.readouterr().out
    assert "proved" in text and "seed / strong" in text
    assert sorted(p.name for p in (tmp_path / "fig").iterdir()) == [
        "paper_objective_vs_vehicles.png",
        "paper_runtime_vs_customers.png",
        "paper_runtime_vs_vehicles.png",
    ]
    assert main([*args, "--resume"]) == 0
    assert len(read_rows(out)) == 16


def test_bench_rc2_subset(tmp_path: Path) -> None:
    """``bench rc2`` on two named instances writes their rows; unknown names are a clear input error."""
    out = tmp_path / "rc2.csv"
    assert main(["bench", "rc2", "--instances", "rc_207.4,rc_206.1", "--time-limit", "20", "--output", str(out)]) == 0
    rows = read_rows(out)
    assert [r["instance"] for r in rows] == ["rc_206.1", "rc_207.4"] or {r["instance"] for r in rows} == {
        "rc_206.1",
        "rc_207.4",
    }
    assert all(r["vehicles"] == "6" and r["capacity"] == "10" and r["epsilon"] == "0.0" for r in rows)
    assert main(["bench", "rc2", "--instances", "rc_999.9", "--output", str(out)]) == 2
    assert main(["bench", "rc2", "--formulations", "nope", "--output", str(out)]) == 2


def test_summary_counts_proved() -> None:
    """The summary counts optimal rows with gap ≤ 1e-6 (and infeasible ones) as proved."""
    rows = [
        dict(study="A", regime="tight", formulation="seed", epsilon="0.0", vehicles="2", status="feasible",
             gap="0.5", runtime_s="10"),
        dict(study="A", regime="tight", formulation="strong", epsilon="0.0", vehicles="2", status="optimal",
             gap="0.0", runtime_s="0.1"),
    ]  # fmt: skip
    text = summarize(rows)
    assert "0/1" in text and "1/1" in text and "100.0x" in text


def test_summary_tables_are_groupby_frames() -> None:
    """The summary is a DataFrame per group; the speed-up of seed over strong is their median ratio."""
    rows = pd.DataFrame(
        [
            dict(study="A", regime="tight", formulation="seed", epsilon=0.0, vehicles=2, status="feasible",
                 gap=0.5, runtime_s=10.0),
            dict(study="A", regime="tight", formulation="seed", epsilon=0.0, vehicles=2, status="optimal",
                 gap=0.0, runtime_s=4.0),
            dict(study="A", regime="tight", formulation="strong", epsilon=0.0, vehicles=2, status="optimal",
                 gap=0.0, runtime_s=0.1),
        ]
    )  # fmt: skip
    table = summary_table(rows).reset_index()
    assert list(table.columns) == ["study", "regime", "formulation", "epsilon", "vehicles", *SUMMARY_COLUMNS]
    seed = table[table["formulation"] == "seed"].iloc[0]
    assert (seed["proved"], seed["runs"], seed["median_s"], seed["max_s"]) == (1, 2, 7.0, 10.0)
    ratio = speedups(rows)
    assert ratio.to_dict("records") == [{"study": "A", "formulation": "strong", "ratio": pytest.approx(70.0)}]


def test_formulation_labels_map_to_methods() -> None:
    """``setpart`` (and its synonym ``bp``) is branch-and-price; other labels are MILP formulations."""
    assert method_of("setpart") == ("bp", {})
    assert method_of("strong") == ("milp", {"formulation": "strong"})
    assert check_formulations(["seed", "bp", "setpart"]) == ["seed", "setpart"]
    with pytest.raises(InputError, match="nope"):
        check_formulations(["nope"])


def test_run_cases_returns_a_frame_and_skips_written_rows(tmp_path: Path) -> None:
    """run_cases: one row per case × ε × formulation, MILP and branch-and-price agree; written rows are skipped."""
    cases = list(paper_cases(customers=5, vehicles=(2,), seeds=1, regimes=("tight",)))
    writer = ResultsWriter(tmp_path / "p.csv", COLUMNS, KEY)
    frame = run_cases(cases, formulations=["strong", "setpart"], epsilons=[0.0, 5.0], time_limit=20, writer=writer)
    assert list(frame.columns) == list(COLUMNS) and len(frame) == 4
    assert (frame["status"] == "optimal").all()
    assert set(frame["formulation"]) == {"strong", "setpart"}
    spread = frame.groupby("epsilon")["objective"].agg(lambda v: v.max() - v.min())
    assert (spread < 1e-6).all()
    again = run_cases(cases, formulations=["strong", "setpart"], epsilons=[0.0, 5.0], writer=writer)
    assert again.empty and len(writer.rows()) == 4


def test_old_result_csvs_resume(tmp_path: Path) -> None:
    """A committed CSV with setpart rows still resumes: its keys are recognised as done."""
    source = REPO / "benchmarks" / "results" / "paper_B_setpart.csv"
    if not source.is_file():
        pytest.skip("needs the source checkout's benchmarks/results")
    csv = tmp_path / "old.csv"
    shutil.copy(source, csv)
    writer = ResultsWriter(csv, COLUMNS, KEY, resume=True)
    done = [r for r in read_rows(csv) if writer.done(**{k: r[k] for k in KEY})]
    assert done and len(done) == len(read_rows(source))
    (case,) = rc2_cases(["rc_204.3"], vehicles=[6], capacity=10.0)
    frame = run_cases([case], formulations=["bp"], epsilons=[0.0, 5.0], writer=writer)
    assert frame.empty  # "bp" is recorded as "setpart": nothing to redo
