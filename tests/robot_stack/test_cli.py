"""End-to-end tests of the ``robot-stack`` command line in a temporary folder."""

from __future__ import annotations

import json

import pytest

from robot_stack.cli import main


def test_field_trial_end_to_end(tmp_path, capsys) -> None:
    """``field-trial`` writes summary.json with the required keys, plots, missions and logs."""
    out = tmp_path / "ft"
    code = main(["field-trial", "--seed", "1", "--windows", "strict", "--repetitions", "3", "--output", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("customers", "window_violations", "idle_time", "total_latency", "max_deviation_s"):
        assert key in summary
    assert summary["customers"] == 5 and summary["windows"] == "strict" and summary["seed"] == 1
    for name in ("trajectory.png", "speed_profile.png", "vibration.png", "windows.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("mission_0.yaml", "missions.json", "calibration.json", "stops.csv", "events.csv", "plan.json"):
        assert (out / name).stat().st_size > 0
    assert not list(out.glob(".*.tmp"))
    assert "window violations" in capsys.readouterr().out


def test_vmm_trial_end_to_end(tmp_path) -> None:
    """``vmm-trial`` writes summary.json with times and vibrations off and on, plus plots."""
    out = tmp_path / "vmm"
    assert main(["vmm-trial", "--output", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["time_on_s"] > summary["time_off_s"]
    assert summary["vibration_on"] < summary["vibration_off"]
    assert (out / "speed_profile.png").exists() and (out / "vibration.png").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["field-trial", "--windows", "tight"],
        ["field-trial", "--seed", "-1"],
        ["field-trial", "--repetitions", "1"],
        ["vmm-trial", "--length", "abc"],
        ["fly"],
    ],
)
def test_bad_options_exit_2_with_one_line(argv: list[str], capsys) -> None:
    """Bad options exit with code 2 and a single line on stderr."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err


def test_bad_input_exits_2_with_one_line(tmp_path, capsys) -> None:
    """Input errors found after parsing (a file as output folder, a too-long strip) are one line, exit 2."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["vmm-trial", "--output", str(blocker)]) == 2
    assert main(["vmm-trial", "--length", "80", "--output", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("robot-stack: error:") for line in err)


def test_no_command_prints_help_and_exits_2(capsys) -> None:
    """Without a subcommand the CLI prints its help and exits 2."""
    assert main([]) == 2
    assert "field-trial" in capsys.readouterr().err


def test_multi_trip_flags_need_parcels(tmp_path, capsys) -> None:
    """``--reload-time`` and ``--max-trips`` without ``--parcels`` do not apply: exit 2, one line."""
    for flag in (["--reload-time", "30"], ["--max-trips", "2"]):
        assert main(["field-trial", *flag, "--output", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all("applies only to multi-trip trials" in line for line in err)
