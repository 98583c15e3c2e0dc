"""``rccvrptw bench robustness``: plans per set, simulation on common samples, CSV, table, plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rccvrptw import ProblemData, evaluate
from rccvrptw.bench.results import ResultsWriter, read_rows
from rccvrptw.bench.robustness import (
    COLUMNS,
    KEY,
    PLANNERS,
    format_table,
    load_study_instance,
    plan_instance,
    robustness_table,
    run_study,
    synthetic_instance,
)
from rccvrptw.cli import main


def test_synthetic_instances_are_reproducible() -> None:
    """synthetic-N is the same instance every time, with valid windows."""
    a, b = synthetic_instance(7), synthetic_instance(7)
    np.testing.assert_array_equal(a.travel_time, b.travel_time)
    np.testing.assert_array_equal(a.due, b.due)
    assert a.num_customers == 7 and a.num_vehicles == 4 and np.all(a.ready <= a.due)
    assert load_study_instance("synthetic-7", vehicles=6, capacity=10).name == "synthetic-7"
    bundled = load_study_instance("rc_207.4", vehicles=6, capacity=10)
    assert bundled.name == "rc_207.4" and bundled.num_customers == 5


def test_robust_plans_have_no_violation_in_their_set(rc_207_4: ProblemData) -> None:
    """Budget and box plans: 0 late visits over 10,000 samples of their own set; all rows present."""
    frame = run_study([synthetic_instance(8), rc_207_4], [2.0, 5.0], [1, 2], samples=10_000, seed=1)
    assert list(frame.columns) == list(COLUMNS)
    rows = frame.to_dict("records")
    assert len(rows) == 2 * 2 * 4 * 3  # instances x ε x plans (nominal, Γ=1, Γ=2, box) x sample sets
    for r in rows:
        if r["plan"] != "nominal" and r["status"] == "optimal" and r["plan"] == r["sample_set"]:
            assert r["late_visits"] == 0, r
            assert r["feasible_in_set"] is True
            assert r["mean_latency"] <= r["objective"] + 1e-6
    own = [r for r in rows if r["plan"] == r["sample_set"] and r["status"] == "optimal"]
    assert len(own) >= 6


def test_nominal_plan_fails_on_the_same_box_samples() -> None:
    """synthetic-8, ε = 5: the nominal plan misses windows on the box samples where the box plan misses none."""
    frame = run_study([synthetic_instance(8)], [5.0], [2], samples=10_000, seed=0)
    box_rows = {r["plan"]: r for r in frame.to_dict("records") if r["sample_set"] == "box"}
    nominal, box = box_rows["nominal"], box_rows["box"]
    assert box["status"] == "optimal" and box["late_visits"] == 0 and box["on_time_rate"] == 1.0
    assert nominal["late_visits"] > 0 and nominal["feasible_in_set"] is False
    assert nominal["objective"] < box["objective"]  # the price of robustness
    assert nominal["worst_case_in_set"] > box["worst_case_in_set"]
    text = format_table(frame)
    assert "synthetic-8" in text and "budget-2" in text
    table = robustness_table(frame)
    assert list(table.index.get_level_values("plan")) == ["nominal", "budget-2", "box"]
    assert table.loc[("synthetic-8", 5.0, False, "box"), "box_late_visits"] == 0
    assert not table.loc[("synthetic-8", 5.0, False, "nominal"), "box_feasible_in_set"]


def test_plan_instance_falls_back_and_skips() -> None:
    """The first planner that supports the instance plans it; with none, the plan is skipped with the reasons."""
    data = synthetic_instance(10).replace(epsilon=1.0, budget=2)
    only_enumeration = [p for p in PLANNERS if p[1] == "enumerate"]
    outcome = plan_instance(data, time_limit=5, planners=only_enumeration)
    assert outcome.status == "skipped" and "enumerate" in outcome.reason and outcome.solution is None
    unknown = plan_instance(data, planners=[("nope", "no-such-method", {})])
    assert unknown.status == "skipped" and "no-such-method" in unknown.reason
    tiny = synthetic_instance(4).replace(epsilon=1.0, budget=1)
    exact = plan_instance(tiny)
    assert exact.method == "enumerate" and exact.solution is not None
    assert exact.objective == pytest.approx(evaluate(tiny, exact.solution).total_latency)


def test_cli_csv_table_plot_and_resume(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The CLI writes the CSV, prints the table, draws the PNG, and --resume recomputes nothing."""
    csv_path, png = tmp_path / "rob.csv", tmp_path / "rob.png"
    argv = ["bench", "robustness", "--instances", "synthetic-5", "--epsilon", "1", "3", "--gammas", "1"]
    argv += ["--samples", "10000", "--output", str(csv_path), "--quiet"]
    assert main([*argv, "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "synthetic-5" in out and "box worst" in out and f"wrote {csv_path}" in out
    rows = read_rows(csv_path)
    assert len(rows) == 2 * 3 * 2
    assert png.stat().st_size > 1000
    writer = ResultsWriter(csv_path, COLUMNS, KEY, resume=True)
    assert all(writer.done(**{k: r[k] for k in KEY}) for r in rows)
    stamp = csv_path.read_text()
    assert main([*argv, "--resume"]) == 0
    assert csv_path.read_text() == stamp


def test_cli_bad_instance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown instance name exits 2 with one line."""
    code = main(["bench", "robustness", "--instances", "rc_999.9", "--output", str(tmp_path / "x.csv")])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rc_999.9" in err


@pytest.mark.slow
def test_default_rc2_instances(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The default study (RC2 with the MILP, synthetic with enumeration): robust plans never late in their set."""
    csv_path = tmp_path / "rob.csv"
    assert main(["bench", "robustness", "--output", str(csv_path), "--quiet", "--time-limit", "120"]) == 0
    rows = read_rows(csv_path)
    assert {r["instance"] for r in rows} >= {"rc_207.4", "rc_205.1", "rc_202.2"}
    for r in rows:
        if r["plan"] != "nominal" and r["plan"] == r["sample_set"] and r["status"] == "optimal":
            assert int(r["late_visits"]) == 0, r
    capsys.readouterr()
