"""Tests of the two field trials: the seed's reproductions."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from rccvrptw import evaluate
from robot_stack.errors import RobotStackError
from robot_stack.trials import run_field_trial, run_vmm_trial


def _check_robust_execution(trial) -> None:
    ex = trial.execution
    assert trial.result.status == "optimal" and trial.result.is_feasible()
    assert len(ex.stops) == 5
    assert ex.window_violations == 0
    assert (ex.stops["service_start"] <= ex.stops["due"]).all()
    # The plan is the box-robust optimum on the calibrated matrices, checked by the evaluator.
    ev = evaluate(trial.data, trial.result.solution)
    assert ev.feasible and ev.total_latency == pytest.approx(trial.summary["planned_total_latency"])


def test_relaxed_field_trial_keeps_every_window_without_idling(relaxed_trial) -> None:
    """Relaxed windows (seed E1): every window kept, no idle time, deviations of a few seconds."""
    _check_robust_execution(relaxed_trial)
    s = relaxed_trial.summary
    assert s["customers"] == 5 and s["window_violations"] == 0
    assert s["idle_time"] == 0.0
    assert s["calibration_drives"] == 300
    assert 0 < s["max_deviation_s"] <= s["max_epsilon_s"] <= 10.0
    # Latency actually achieved is below what the robust plan promised.
    assert s["total_latency"] < s["planned_total_latency"]


def test_strict_field_trial_waits_for_windows_and_keeps_them(strict_trial) -> None:
    """Strict windows (seed E2/E3): the robot idles for windows to open and keeps every window."""
    _check_robust_execution(strict_trial)
    s = strict_trial.summary
    assert s["idle_time"] > 50.0
    assert s["planned_idle_time"] > 0.0
    stops = strict_trial.execution.stops
    waited = stops[stops["waiting"] > 0]
    np.testing.assert_allclose(waited["service_start"], waited["ready"])
    assert s["max_deviation_s"] <= s["max_epsilon_s"]


def test_field_trial_is_deterministic_by_seed() -> None:
    """The same seed reproduces the whole trial; the summary is JSON-ready."""
    a = run_field_trial(seed=3, repetitions=2)
    b = run_field_trial(seed=3, repetitions=2)
    assert a.summary == b.summary
    pd.testing.assert_frame_equal(a.execution.trace, b.execution.trace)
    pd.testing.assert_frame_equal(a.samples, b.samples)
    import json

    json.dumps(a.summary, allow_nan=False)


def test_unknown_window_set_is_refused() -> None:
    """An unknown window set names the choices."""
    with pytest.raises(RobotStackError, match="relaxed, strict"):
        run_field_trial(windows="tight", repetitions=2)


def test_vmm_trial_is_slower_and_smoother() -> None:
    """50 m of sand at β = 0.75: the trip takes longer and vibration falls by about 40 %."""
    trial = run_vmm_trial()
    s = trial.summary
    assert s["beta_on"] == [0.75]
    assert 0.05 <= s["mean_roughness_m"] <= 0.20
    assert s["time_on_s"] > s["time_off_s"] * 1.2
    assert s["time_off_s"] == pytest.approx(50 / 1.2, rel=0.1)
    assert 0.30 <= s["vibration_reduction"] <= 0.50
    assert run_vmm_trial().summary == s
    with pytest.raises(RobotStackError, match="length_m"):
        run_vmm_trial(length_m=80.0)


@pytest.mark.slow
@pytest.mark.parametrize("windows", ["relaxed", "strict"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_calibrated_robust_plan_keeps_its_windows_under_the_simulator_noise(windows: str, seed: int) -> None:
    """Across seeds, the calibrated robust plan keeps every window when executed with new noise."""
    trial = run_field_trial(seed=seed, windows=windows)
    _check_robust_execution(trial)
    legs = trial.execution.legs
    # A fresh drive may exceed its arc's sampled ε slightly, but never by much.
    assert (legs["deviation"].abs() <= legs["epsilon"] + 1.5).all()


def test_field_trial_with_the_seeds_conveyor_makes_trips(tmp_path, capsys) -> None:
    """``field-trial --parcels 3 --seed 0``: three 200 mm parcels per trip, two trips with a reload between.

    summary.json has ``trips`` (each with its customers, departure and return) and ``replans``
    (0), next to the single-trip interpretation in ``compare``.
    """
    from robot_stack.cli import main

    out = tmp_path / "ft3"
    argv = ["field-trial", "--parcels", "3", "--seed", "0", "--repetitions", "3", "--no-plots", "--output", str(out)]
    assert main(argv) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["replans"] == 0 and s["max_trips"] == 2 and s["parcels_per_trip"] == 3.0
    (trips,) = s["trips"].values()
    assert len(trips) == 2
    assert sorted(c for t in trips for c in t["customers"]) == sorted(s["stops"][k]["customer"] for k in range(5))
    assert all(len(t["customers"]) <= 3 for t in trips)
    first, second = trips
    assert second["planned_departure"] == pytest.approx(first["promised_return"] + s["reload_time_s"])
    assert second["departure"] == pytest.approx(max(second["planned_departure"], first["return"] + 45.0))
    assert first["return"] <= first["promised_return"] + 5.0
    assert s["window_violations"] == 0
    single = s["compare"]["single_trip"]
    assert len(single["route"]) == 1 and len(single["route"][0]) == 5
    assert s["compare"]["multi_trip"]["total_latency"] == s["total_latency"]
    missions = json.loads((out / "missions.json").read_text())["missions"]
    actions = [w["action"] for w in missions[0]["waypoints"]]
    assert actions.count("reload") == 1 and actions[-1] == "finish"
    assert "trip 1" in capsys.readouterr().out


def test_multi_trip_options_are_checked() -> None:
    """Options of multi-trip trials need ``parcels``; impossible ones are refused before any drive."""
    with pytest.raises(RobotStackError, match="reload_time: applies only"):
        run_field_trial(reload_time=30.0, repetitions=2)
    with pytest.raises(RobotStackError, match="exceed the conveyor"):
        run_field_trial(parcels=6, repetitions=2)
    with pytest.raises(RobotStackError, match="at least 2 trips"):
        run_field_trial(parcels=3, max_trips=1, repetitions=2)
    with pytest.raises(RobotStackError, match="parcels"):
        run_field_trial(parcels=0, repetitions=2)
