"""The HGS scale study (``bench scale``): seeded instances feasible by construction, window
regimes, the checkpoint rows, the tables, the command line's errors, and a tiny run written
and resumed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rccvrptw import InputError, evaluate, solve
from rccvrptw.bench import scale as bench
from rccvrptw.bench.results import read_rows
from rccvrptw.cli import main
from rccvrptw.schedule import infeasibility_reasons

REGIMES = tuple(bench.WINDOWS)


def test_instances_are_seeded_and_named() -> None:
    """Same arguments, same instance; another seed, other points; the name says what it is."""
    a = bench.scale_instance(40, layout="clustered", windows="tight", seed=3)
    b = bench.scale_instance(40, layout="clustered", windows="tight", seed=3)
    c = bench.scale_instance(40, layout="clustered", windows="tight", seed=4)
    assert a.name == "scale-n40-clustered-tight-s3"
    for field in ("travel_time", "ready", "due", "demand", "capacity", "service_time"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert a.num_vehicles == b.num_vehicles
    assert not np.array_equal(a.travel_time, c.travel_time)


def test_window_regimes_share_their_customers() -> None:
    """The three regimes of one (n, layout, seed) have the same points, demands and fleet."""
    base = bench.scale_instance(30, layout="random", windows="tight", seed=1)
    for regime in REGIMES[1:]:
        other = bench.scale_instance(30, layout="random", windows=regime, seed=1)
        assert np.array_equal(base.travel_time, other.travel_time)
        assert np.array_equal(base.demand, other.demand) and base.num_vehicles == other.num_vehicles


@pytest.mark.parametrize("layout", bench.LAYOUTS)
@pytest.mark.parametrize("windows", REGIMES)
@pytest.mark.parametrize("n", [2, 9, 150])
def test_every_instance_is_feasible_by_its_planted_plan(n: int, layout: str, windows: str) -> None:
    """The planted plan passes the evaluator; integer demands; the fleet carries it and is not loose."""
    data = bench.scale_instance(n, layout=layout, windows=windows, seed=0)
    plan = bench.planted_solution(n, layout=layout, seed=0)
    ev = evaluate(data, plan)
    assert ev.feasible, ev.reasons
    assert infeasibility_reasons(data) == []
    assert np.array_equal(data.demand, np.round(data.demand)) and data.demand[1:].min() >= 1
    assert plan.num_routes <= data.num_vehicles
    assert data.num_vehicles == max(math.ceil(1.3 * data.demand.sum() / 100.0), plan.num_routes)


def test_window_regimes() -> None:
    """Tight windows are narrower than wide ones and contain the planted start; none has no windows."""
    n = 200
    plan = bench.planted_solution(n, layout="random", seed=2)
    widths = {}
    for regime in ("tight", "wide"):
        data = bench.scale_instance(n, layout="random", windows=regime, seed=2)
        start = evaluate(data, plan).service_start
        width = data.due[1:] - data.ready[1:]
        assert width.max() <= 2 * bench.WINDOWS[regime] + 2
        assert np.all(data.ready[1:] <= start[1:]) and np.all(start[1:] <= data.due[1:])
        widths[regime] = float(np.median(width))
    assert widths["wide"] > 5 * widths["tight"]
    ccvrp = bench.scale_instance(n, layout="random", windows="none", seed=2)
    assert np.all(ccvrp.ready == 0) and len(set(ccvrp.due.tolist())) == 1
    horizon = ccvrp.due[0]
    d = ccvrp.travel_time
    assert horizon > d.max(axis=1).sum() + ccvrp.service_time.sum()  # no plan reaches it


def test_tiny_instances_solve_exactly_below_the_planted_plan() -> None:
    """On a tiny instance the proven optimum exists and is no worse than the planted plan."""
    for windows in REGIMES:
        data = bench.scale_instance(6, layout="clustered", windows=windows, seed=5)
        res = solve(data, "enumerate")
        planted = evaluate(data, bench.planted_solution(6, layout="clustered", seed=5)).objective
        assert res.status == "optimal" and res.objective is not None
        assert res.objective <= planted + 1e-9


def test_clustered_points_are_closer_together() -> None:
    """Clustered customers have nearer neighbours than uniform ones."""

    def nearest(layout: str) -> float:
        d = bench.scale_instance(300, layout=layout, windows="none", seed=0).travel_time[1:, 1:].copy()
        np.fill_diagonal(d, np.inf)
        return float(d.min(axis=1).mean())

    assert nearest("clustered") < 0.7 * nearest("random")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(n=1), "at least 2"),
        (dict(n=10, layout="grid"), "unknown 'grid'"),
        (dict(n=10, windows="loose"), "unknown 'loose'"),
        (dict(n=10, seed=-1), "non-negative"),
    ],
)
def test_bad_instance_arguments(kwargs: dict, match: str) -> None:
    n = kwargs.pop("n")
    with pytest.raises(InputError, match=match):
        bench.scale_instance(n, **kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(checkpoints=[5, 2]), "must increase"),
        (dict(checkpoints=[2, 2]), "must increase"),
        (dict(checkpoints=[0, 1]), "positive"),
        (dict(sizes=[100, 1]), "at least 2"),
        (dict(layouts=["random", "ring"]), "unknown 'ring'"),
        (dict(seeds=[-1]), "non-negative"),
        (dict(ls_runs=-1), "ls_runs"),
        (dict(crossover="pmx"), "crossover: must be one of 'auto', 'ox', 'srex'"),
    ],
)
def test_bad_sweep_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        bench.scale_sweep(**kwargs)


def test_sweep_cases_and_keys() -> None:
    """Per instance: one HGS case per seed (a row per checkpoint), one OR-Tools case per checkpoint."""
    sweep = bench.scale_sweep(
        sizes=[20], layouts=["random"], windows=["tight", "none"], seeds=[0, 1], checkpoints=[1, 3]
    )
    labels = [case.label for case in sweep]
    assert labels[:4] == [
        "scale-n20-random-tight-s0 hgs seed=0",
        "scale-n20-random-tight-s0 hgs seed=1",
        "scale-n20-random-tight-s0 ortools 1s",
        "scale-n20-random-tight-s0 ortools 3s",
    ]
    assert len(sweep) == 8
    assert [k["time_limit"] for k in sweep[0].keys] == [1.0, 3.0]
    assert sweep[2].keys[0]["seed"] is None and sweep[2].keys[0]["solver"] == "ortools"
    assert len(bench.scale_sweep(sizes=[20, 20], layouts=["random"], windows=["tight"], ortools=False)) == 1


def test_best_until_reads_the_improvements() -> None:
    """A checkpoint takes the last improvement at or before it; none before the first feasible plan."""
    improvements = [(1.0, 30.0), (2.5, 20.0), (4.0, 10.0)]
    assert bench._best_until(improvements, 0.4) is None
    assert bench._best_until(improvements, 1.0) == 30.0
    assert bench._best_until(improvements, 3.0) == 20.0
    assert bench._best_until(improvements, 9.0) == 10.0
    assert bench._best_until((), 9.0) is None


def test_hgs_case_rows_from_the_improvements(monkeypatch) -> None:
    """Each checkpoint's row: the objective reached by then, no_solution before; the overrun repeats."""
    run = {
        "improvements": ((3.0, 50.0), (12.0, 40.0), (31.0, 35.0)),
        "time_to_feasible_s": 3.0,
        "runtime_s": 31.2,
        "overrun_pct": 4.0,
        "run_iterations": 7,
        "iterations_per_s": 0.2,
        "compile_s": 0.5,
        "peak_rss_mb": 200.0,
        "ls_time_s": 0.1,
        "ls_runs": 1,
    }
    monkeypatch.setattr(bench, "_in_fresh_process", lambda *args: run)
    base = {"instance": "X", "n": 10, "layout": "random", "windows": "tight", "vehicles": 2, "capacity": 100.0}
    base = {**base, "solver": "hgs", "seed": 0, "crossover": "srex"}
    rows = bench.hgs_scale_case(base, (10, "random", "tight", 0), (2.0, 10.0, 30.0), 1)
    assert [(r["status"], r["objective"]) for r in rows] == [
        ("no_solution", None),
        ("feasible", 50.0),
        ("feasible", 40.0),  # 35 came after the time limit
    ]
    assert all(r["overrun_pct"] == 4.0 and r["time_to_feasible_s"] == 3.0 for r in rows)
    assert set(rows[0]) <= set(bench.SCALE_COLUMNS)
    assert all(r["crossover"] == "srex" and r["solver"] == "hgs" and r["seed"] == 0 for r in rows)
    assert [
        r["time_limit"]
        for r in bench.hgs_scale_case(base, (10, "random", "tight", 0), (2.0, 10.0, 30.0), 1, done=frozenset({0}))
    ] == [10.0, 30.0]
    empty = dict(run, improvements=(), time_to_feasible_s=math.nan)
    monkeypatch.setattr(bench, "_in_fresh_process", lambda *args: empty)
    rows = bench.hgs_scale_case(base, (10, "random", "tight", 0), (2.0, 30.0), 1)
    assert [r["status"] for r in rows] == ["no_solution", "no_solution"]
    assert rows[0]["time_to_feasible_s"] is None


def _row(instance: str, n: int, solver: str, seed: object, t: float, objective: object, **extra: object) -> dict:
    status = extra.pop("status", "feasible" if objective is not None else "no_solution")
    return dict(
        instance=instance,
        n=n,
        layout="random",
        windows="tight",
        solver=solver,
        seed=seed,
        time_limit=t,
        status=status,
        objective=objective,
        **extra,
    )


def test_table_compares_every_seed_with_ortools() -> None:
    """HGS is better only when every seed has a plan below OR-Tools'; growth ratio of LS time; overruns."""
    run = dict(ls_time_s=0.1, iterations_per_s=50.0, time_to_feasible_s=0.2, overrun_pct=1.0, peak_rss_mb=200)
    big = dict(run, ls_time_s=1.5)
    rows = [
        _row("A", 100, "hgs", 0, 10.0, None, **run),
        _row("A", 100, "hgs", 0, 30.0, 95.0, **run),
        _row("A", 100, "hgs", 1, 10.0, 99.0, **run),
        _row("A", 100, "hgs", 1, 30.0, 99.0, **run),
        _row("A", 100, "ortools", None, 10.0, 100.0),
        _row("A", 100, "ortools", None, 30.0, 98.0),
        _row("B", 1000, "hgs", 0, 10.0, 500.0, **big),
        _row("B", 1000, "hgs", 0, 30.0, 480.0, **big),
        _row("B", 1000, "ortools", None, 10.0, None),
        _row("B", 1000, "ortools", None, 30.0, 470.0),
        _row("C", 1000, "hgs", 0, 10.0, 400.0, **dict(big, overrun_pct=7.5)),
        _row("C", 1000, "ortools", None, 10.0, 450.0),
    ]
    table = bench.scale_table(rows)
    assert table.loc[("A", 10.0), "hgs_better"] == False  # noqa: E712  (seed 0 had no plan yet)
    assert table.loc[("A", 10.0), "hgs_feasible"] == 1 and table.loc[("A", 10.0), "hgs"] == 99.0
    assert table.loc[("A", 30.0), "hgs_better"] == False  # noqa: E712  (seed 1: 99 > 98)
    assert table.loc[("A", 30.0), "hgs"] == pytest.approx(97.0)
    assert table.loc[("B", 10.0), "hgs_better"] == True  # noqa: E712  (OR-Tools has none)
    assert table.loc[("B", 30.0), "rel_diff"] == pytest.approx(10 / 470)
    assert table.loc[("C", 10.0), "hgs_better"] == True  # noqa: E712
    growth = bench.ls_growth(rows)
    assert growth.loc[("random", "tight"), "ratio_1000_100"] == pytest.approx(15.0)
    text = bench.summarize_scale(rows)
    assert "15.0x" in text and "at 2 of 5 instance x checkpoint pairs" in text
    assert "LATE: 1 of 4 HGS run(s) ended more than 5% after their time limit" in text and "C seed=0: +7.5 %" in text
    no_ortools = bench.summarize_scale([r for r in rows if r["solver"] == "hgs"], ortools_note="not installed")
    assert "OR-Tools: no rows (not installed)" in no_ortools
    in_time = bench.summarize_scale([r for r in rows if r["instance"] != "C"])
    assert "every HGS run ended within 5% of its time limit" in in_time and "LATE" not in in_time
    only_ortools = bench.scale_table([r for r in rows if r["solver"] == "ortools"])
    assert only_ortools.loc[("B", 30.0), "ortools"] == 470.0 and only_ortools["hgs_better"].isna().all()


@pytest.mark.parametrize(
    "option",
    [
        ["--sizes", "1"],
        ["--sizes", "100,x"],
        ["--layouts", "random,ring"],
        ["--windows", "loose"],
        ["--checkpoints", "10,5"],
        ["--checkpoints", "0,5"],
        ["--seeds", "-1"],
        ["--crossover", "pmx"],
    ],
)
def test_cli_bad_values_exit_2_with_one_line(option: list[str], tmp_path, capsys) -> None:
    out = tmp_path / "s.csv"
    code: object
    try:
        code = main(["bench", "scale", *option, "--output", str(out), "--quiet"])
    except SystemExit as exc:  # a value argparse rejects itself
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("rccvrptw")
    assert not out.exists()


def test_cli_help_states_the_study_defaults() -> None:
    """The command line names the defaults without importing the study; they are the study's."""
    from rccvrptw.cli.bench_scale import HELP_DEFAULTS

    assert {
        "sizes": ",".join(map(str, bench.SIZES)),
        "layouts": ",".join(bench.LAYOUTS),
        "windows": ",".join(bench.WINDOWS),
        "checkpoints": ",".join(f"{c:g}" for c in bench.CHECKPOINTS),
    } == HELP_DEFAULTS


def test_runs_happen_in_a_fresh_process_unless_daemonic(monkeypatch) -> None:
    """A solver run gets its own process (its own peak memory); a daemonic worker runs it itself."""
    import multiprocessing
    import os

    assert bench._in_fresh_process(os.getpid) != os.getpid()

    class Daemon:
        daemon = True

    monkeypatch.setattr(multiprocessing, "current_process", lambda: Daemon())
    assert bench._in_fresh_process(os.getpid) == os.getpid()


def test_ortools_case_on_a_tiny_instance() -> None:
    """OR-Tools' row: its plan on the generated instance, in a fresh process."""
    pytest.importorskip("ortools")
    (case,) = [
        c
        for c in bench.scale_sweep(sizes=[8], layouts=["random"], windows=["wide"], checkpoints=[0.5])
        if c.keys[0]["solver"] == "ortools"
    ]
    (row,) = case.run(*case.args)
    assert row["status"] == "feasible" and row["objective"] > 0 and row["peak_rss_mb"] > 0
    assert case.run(*case.args, done=frozenset({0})) == []


def test_bench_scale_end_to_end_writes_and_resumes(tmp_path, capsys, monkeypatch) -> None:
    """A tiny HGS-only run: one row per checkpoint, the run's figures; a resumed run computes nothing."""
    monkeypatch.setattr(bench, "ortools_available", lambda: False)  # as without the bench extra
    out = tmp_path / "scale.csv"
    options = "--sizes 10 --layouts random --windows tight --checkpoints 0.2,0.4 --ls-runs 1 --crossover srex --quiet"
    argv = ["bench", "scale", *options.split(), "--output", str(out)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "OR-Tools is not installed" in captured.err
    assert "OR-Tools: no rows (OR-Tools is not installed" in captured.out
    assert "HGS crossover: srex" in captured.out
    rows = read_rows(out)
    assert [(r["instance"], r["solver"], r["time_limit"]) for r in rows] == [
        ("scale-n10-random-tight-s0", "hgs", "0.2"),
        ("scale-n10-random-tight-s0", "hgs", "0.4"),
    ]
    last = rows[1]
    assert last["crossover"] == "srex"
    assert last["status"] == "feasible" and float(last["objective"]) > 0
    assert float(last["ls_time_s"]) > 0 and float(last["peak_rss_mb"]) > 0 and last["ls_runs"] == "1"
    assert 0 < float(last["time_to_feasible_s"]) <= 0.4 and rows[0]["overrun_pct"] == last["overrun_pct"]
    assert float(last["runtime_s"]) == pytest.approx(0.4 * (1 + float(last["overrun_pct"]) / 100))
    assert rows[0]["status"] == "no_solution" or float(rows[0]["objective"]) >= float(last["objective"])
    data = bench.scale_instance(10, layout="random", windows="tight", seed=0)
    assert float(last["objective"]) <= evaluate(data, bench.planted_solution(10)).objective + 1e-6
    before = out.read_text()
    assert main([*argv, "--resume"]) == 0
    assert out.read_text() == before
    capsys.readouterr()
    assert main([*argv, "--resume", "--crossover", "ox"]) == 2  # one crossover per file
    assert "holds HGS rows of crossover srex, not ox" in capsys.readouterr().err
    assert out.read_text() == before


def test_resumed_rows_without_the_crossover_column_are_order_crossover() -> None:
    old = [{"solver": "hgs", "crossover": ""}, {"solver": "ortools", "crossover": ""}]
    bench.check_resumed(old, "ox")
    with pytest.raises(InputError, match="crossover ox, not auto"):
        bench.check_resumed(old, "auto")
