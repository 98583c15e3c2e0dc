"""``rccvrptw solve`` on VRPLIB files, in process: detection, fleet, rounding, uncertainty, .sol output."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from rccvrptw import solve
from rccvrptw.cli import build_parser, main
from rccvrptw.cli.common import load_instance
from rccvrptw.io import open_horizon, read_instance, read_solution

DATA = Path(__file__).parent / "data"
TINY = str(DATA / "tiny-n5-k2.vrp")


def _args(*argv: str) -> argparse.Namespace:
    return build_parser().parse_args(["solve", *argv])


@pytest.mark.parametrize("method", ["enumerate", "bp"])
def test_solve_vrp_file(method: str, capsys: pytest.CaptureFixture[str]) -> None:
    """A CVRP file is detected by content and solved; the objective is the cumulative one."""
    expected = solve(read_instance(TINY), "enumerate").objective
    assert main(["solve", TINY, "--method", method, "--quiet"]) == 0
    status, objective = capsys.readouterr().out.split()
    assert status == "optimal" and float(objective) == pytest.approx(expected)


def test_sol_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--output FILE.sol writes a VRPLIB solution that reads back to the same plan."""
    out = tmp_path / "plan.sol"
    assert main(["solve", TINY, "--method", "enumerate", "--round", "0", "--output", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    data = load_instance(_args(TINY, "--round", "0"))
    assert read_solution(out, data) == solve(data, "enumerate").solution
    assert out.read_text().splitlines()[-1] == "Cost 22"


def test_fleet_options() -> None:
    """--vehicles and --capacity override the file; a file without a fleet size needs --vehicles."""
    data = load_instance(_args(TINY, "--vehicles", "3", "--capacity", "12", "--format", "vrplib"))
    assert data.num_vehicles == 3 and data.capacity[0] == 12
    assert load_instance(_args(str(DATA / "tiny-explicit.vrp"), "--vehicles", "2")).num_vehicles == 2


def test_uncertainty_keeps_open_windows_open() -> None:
    """With --epsilon the horizon of a file without windows is computed on d̄ + ε."""
    data = load_instance(_args(TINY, "--epsilon", "4"))
    assert data.epsilon[0, 1] == 4 and data.due[1] == open_horizon(data.worst_travel_time, data.service_time)
    assert data.due[1] > read_instance(TINY).due[1]
    assert load_instance(_args(TINY, "--relative-epsilon", "0.5", "--budget", "1")).budget == 1


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([str(DATA / "tiny-explicit.vrp")], "no fleet size"),
        ([str(DATA / "tiny-explicit.vrp"), "--vehicles", "1", "--round", "0"], "rounding applies to EUC_2D"),
        ([str(DATA / "tsptw-comments.txt"), "--vehicles", "1", "--capacity", "3", "--round", "1"], "--round applies"),
        ([str(DATA / "A-n32-k5.sol")], "cannot tell the format"),
    ],
)
def test_errors_are_one_line(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Bad VRPLIB input exits 2 with one line on stderr."""
    assert main(["solve", *argv, "--method", "enumerate"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_malformed_file_names_the_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A malformed coordinate is reported with the file and the line, exit 2."""
    bad = tmp_path / "bad.vrp"
    bad.write_text(Path(TINY).read_text().replace("2 3 4", "2 3 abc"))
    assert main(["solve", str(bad), "--method", "enumerate"]) == 2
    expected = f"{bad}, line 9: NODE_COORD_SECTION, node 2: expected a finite number, found 'abc'"
    assert expected in capsys.readouterr().err


def test_simulate_reads_sol_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A .sol plan written by solve is read back by simulate (format told by content)."""
    plan = tmp_path / "plan.sol"
    assert main(["solve", TINY, "--method", "enumerate", "--epsilon", "2", "--quiet", "--output", str(plan)]) == 0
    capsys.readouterr()
    assert main(["simulate", TINY, str(plan), "--epsilon", "2", "--samples", "200", "--seed", "1"]) == 0
    assert "on-time rate: 100.0000% of visits" in capsys.readouterr().out


def test_sol_output_without_a_plan_is_not_written(tmp_path, capsys) -> None:
    """An infeasible instance has no routes: ``--output x.sol`` says so and writes nothing (exit 1)."""
    from rccvrptw.cli import main

    inst = tmp_path / "tight.txt"
    inst.write_text("2\n0 50\n50 0\n0 100\n0 10\n")  # the customer cannot be reached by its due time
    out = tmp_path / "plan.sol"
    assert main(["solve", str(inst), "--vehicles", "1", "--capacity", "2", "--output", str(out)]) == 1
    assert not out.exists()
    assert "not written" in capsys.readouterr().err
