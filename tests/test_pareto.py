"""Pareto fronts: the ε-constraint method against brute force on tiny instances (every exact
method), the ends against the single-objective optima, the robustness axis, errors, the CLI."""

from __future__ import annotations

import itertools
import json
import math

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw.cli import main
from rccvrptw.objective import TERMS, Objective
from rccvrptw.pareto import Front, pareto
from rccvrptw.testing import instances
from tests.conftest import PB_DIR
from tests.test_enumeration import _all_plans

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

pairs = st.sampled_from(list(itertools.permutations(TERMS, 2)))
tiny = instances(max_customers=4, uncertainty=("nominal", "box"), return_to_depot=None)


def _brute_front(data: rc.ProblemData, f1: str, f2: str) -> list[tuple[float, float]]:
    """Non-dominated (f1, f2) values over every feasible plan."""
    values = set()
    for plan in _all_plans(data.num_customers, data.num_vehicles):
        ev = rc.evaluate(data, plan)
        if ev.feasible:
            values.add((round(ev.terms[f1], 9), round(ev.terms[f2], 9)))
    return sorted((a, b) for a, b in values if not any(c <= a and d <= b and (c, d) != (a, b) for c, d in values))


def _same_front(front: Front, expected: list[tuple[float, float]]) -> None:
    f1, f2 = front.objectives
    found = [(p.values[f1], p.values[f2]) for p in front.points]
    assert len(found) == len(expected), (found, expected)
    for (a, b), (c, d) in zip(found, expected, strict=True):
        assert a == pytest.approx(c, rel=1e-6, abs=1e-6) and b == pytest.approx(d, rel=1e-6, abs=1e-6)


@SETTINGS
@given(data=tiny, pair=pairs, method=st.sampled_from(["enumerate", "bp"]))
def test_exact_front_is_brute_forces(data: rc.ProblemData, pair: tuple[str, str], method: str) -> None:
    """Every non-dominated point, each proven, each plan scored by the evaluator as reported."""
    front = pareto(data, pair, method=method, resolution=1e-9)
    expected = _brute_front(data, *pair)
    _same_front(front, expected)
    assert front.exact and front.complete == bool(expected) and front.method == method
    for p in front.points:
        ev = rc.evaluate(data, p.solution)
        assert p.proven and ev.feasible
        assert p.values == pytest.approx({name: ev.terms[name] for name in pair})


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=instances(max_customers=4, uncertainty=("nominal", "box", "budget")), pair=pairs)
def test_milp_front_is_brute_forces(data: rc.ProblemData, pair: tuple[str, str]) -> None:
    _same_front(pareto(data, pair, method="milp", resolution=1e-9), _brute_front(data, *pair))


def test_ends_are_the_single_objective_optima(rc_207_4: rc.ProblemData) -> None:
    """The front's extreme points: the optimum of each term alone (bp proves them)."""
    front = pareto(rc_207_4, ("latency", "idle"))
    first, last = front.points[0], front.points[-1]
    assert first.values["latency"] == pytest.approx(rc.solve(rc_207_4, "bp").objective)
    idle_alone = rc.solve(rc_207_4.replace(objective=Objective(latency=0, idle=1)), "bp").objective
    assert last.values["idle"] == pytest.approx(idle_alone, abs=1e-9)
    assert all(p.proven for p in front.points) and front.complete
    latencies = [p.values["latency"] for p in front.points]
    idles = [p.values["idle"] for p in front.points]
    assert latencies == sorted(latencies) and idles == sorted(idles, reverse=True)


def test_points_pick_a_subset_of_the_whole_front(rc_207_4: rc.ProblemData) -> None:
    whole = {(round(p.values["latency"], 6), round(p.values["idle"], 6)) for p in pareto(rc_207_4).points}
    some = pareto(rc_207_4, points=3)
    assert 2 <= len(some.points) <= 3
    assert {(round(p.values["latency"], 6), round(p.values["idle"], 6)) for p in some.points} <= whole


def test_robustness_front_is_the_price_of_robustness(rc_207_4: rc.ProblemData) -> None:
    front = pareto(rc_207_4, ("latency", "epsilon"), values=[0, 2.5, 5])
    for p in front.points:
        eps = p.values["epsilon"]
        assert p.values["latency"] == pytest.approx(rc.solve(rc_207_4.replace(epsilon=eps)).objective)
        assert p.result.data.uncertainty.describe() == rc_207_4.replace(epsilon=eps).uncertainty.describe()
    latencies = [p.values["latency"] for p in front.points]
    assert latencies == sorted(latencies) and front.exact and all(p.proven for p in front.points)


def test_an_exhausted_time_limit_returns_the_front_so_far(rc_207_4: rc.ProblemData) -> None:
    front = pareto(rc_207_4, time_limit=1e-6)
    assert not front.complete and "time limit reached" in front.messages


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"objectives": ("latency",)}, "two terms"),
        ({"objectives": ("latency", "speed")}, "unknown 'speed'"),
        ({"objectives": ("idle", "idle")}, "twice"),
        ({"objectives": ("epsilon", "latency")}, "robustness axis second"),
        ({"points": 1}, "integer >= 2"),
        ({"values": [0, 1]}, "only a robustness front"),
        ({"objectives": ("latency", "epsilon")}, "at least two"),
        ({"objectives": ("latency", "epsilon"), "values": [0, -1]}, ">= 0"),
        ({"objectives": ("latency", "epsilon"), "values": [0, 1], "points": 3}, "one point per"),
        ({"method": "seed"}, "method"),
        ({"method": "hgs"}, "needs a time limit"),
        ({"resolution": 0}, "fraction"),
        ({"time_limit": -1}, "positive"),
    ],
)
def test_bad_options_are_errors(rc_207_4: rc.ProblemData, kwargs: dict, match: str) -> None:
    with pytest.raises(rc.InputError, match=match):
        pareto(rc_207_4, **kwargs)


def test_delayed_departures_are_refused(rc_207_4: rc.ProblemData) -> None:
    with pytest.raises(rc.InputError, match="delayed departures"):
        pareto(rc_207_4.replace(objective=Objective(delayed_departure=True)))


def test_cli_writes_the_front_its_plans_and_figure(tmp_path, capsys) -> None:
    out, plans, fig = tmp_path / "front.csv", tmp_path / "plans", tmp_path / "front.png"
    code = main(
        [
            "pareto",
            str(PB_DIR / "rc_207.4.txt"),
            "--vehicles",
            "6",
            "--capacity",
            "10",
            "--objectives",
            "latency,distance",
            "--output",
            str(out),
            "--plans",
            str(plans),
            "--plot",
            str(fig),
        ]
    )
    assert code == 0
    table = pd.read_csv(out)
    assert list(table.columns[:3]) == ["point", "latency", "distance"] and table["proven"].all()
    assert "points" in capsys.readouterr().out and fig.stat().st_size > 0
    files = sorted(plans.glob("point_*.json"))
    assert len(files) == len(table)
    doc = json.loads(files[0].read_text())
    assert doc["terms"]["latency"] == pytest.approx(table["latency"].iloc[0])
    assert json.loads(table["routes"].iloc[0]) == doc["routes"]


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--points", "1"], "integer >= 2"),
        (["--objectives", "latency,speed"], "unknown 'speed'"),
        (["--values", "a,b", "--objectives", "latency,epsilon"], "numbers separated"),
        (["--plot", "front.xyz"], "cannot write .xyz"),
    ],
)
def test_cli_bad_input_exits_2(extra: list[str], match: str, capsys) -> None:
    with pytest.raises(SystemExit) as info:  # argparse exits for its own types; the runner returns 2
        raise SystemExit(main(["pareto", str(PB_DIR / "rc_207.4.txt"), "--vehicles", "6", "--capacity", "10", *extra]))
    assert info.value.code == 2 and match in capsys.readouterr().err


def test_front_rows_are_finite(rc_207_4: rc.ProblemData) -> None:
    table = pareto(rc_207_4, ("idle", "duration")).to_frame()
    assert all(math.isfinite(v) for v in table["idle"]) and all(math.isfinite(v) for v in table["duration"])


def test_hgs_front_is_weighted_sums_flagged_approximate(rc_207_4: rc.ProblemData) -> None:
    """HGS (beyond the exact methods' size, or asked for): weighted sums, no point proven, each plan
    feasible and scored as the evaluator scores it, none dominating another."""
    front = pareto(rc_207_4, ("latency", "idle"), method="hgs", points=3, time_limit=6)
    assert not front.exact and front.method == "hgs" and front.points
    for p in front.points:
        ev = rc.evaluate(rc_207_4, p.solution)
        assert not p.proven and ev.feasible
        assert p.values == pytest.approx({"latency": ev.terms["latency"], "idle": ev.terms["idle"]})
    values = [(p.values["latency"], p.values["idle"]) for p in front.points]
    assert all(not (a <= c and b <= d and (a, b) != (c, d)) for a, b in values for c, d in values)
    exact = {round(p.values["latency"], 4) for p in pareto(rc_207_4).points}
    assert round(front.points[0].values["latency"], 4) in exact  # the latency end: HGS finds the optimum here
