"""``rccvrptw solve``: output, JSON file, exit codes and one-line errors for bad input."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from rccvrptw.cli import main
from tests.conftest import PB_DIR

RC2074 = str(PB_DIR / "rc_207.4.txt")
GOOD = """3
0 5 7
15 10 12
17 12 10
0 100
5 30
0 50
"""


def _write(tmp_path: Path, text: str, name: str = "i.txt") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _recompute(instance: Path, routes: list[list[int]]) -> float:
    """Latency of routes recomputed from the raw TSPTW file, outside the library."""
    rows = [line.split() for line in instance.read_text().splitlines() if line.strip()]
    n = int(rows[0][0])
    d = [[float(x) for x in r] for r in rows[1 : n + 1]]
    windows = [(float(a), float(b)) for a, b in rows[n + 1 : 2 * n + 1]]
    total = 0.0
    for route in routes:
        t, prev = 0.0, 0
        for c in route:
            t = max(windows[c][0], t + d[prev][c])
            assert t <= windows[c][1] + 1e-6
            total += t
            prev = c
    return total


def test_solve_and_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A solvable instance exits 0, prints the schedule and writes the JSON result."""
    out = tmp_path / "out.json"
    code = main(
        [
            "solve",
            RC2074,
            "--vehicles",
            "6",
            "--capacity",
            "10",
            "--method",
            "milp",
            "--formulation",
            "seed",
            "--time-limit",
            "60",
            "--output",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert code == 0
    assert "status     optimal" in text and "arrival" in text and "window" in text
    doc = json.loads(out.read_text())
    for key in (
        "instance",
        "method",
        "formulation",
        "status",
        "objective",
        "bound",
        "gap",
        "runtime_s",
        "routes",
        "latency",
        "idle_time",
    ):
        assert key in doc
    assert doc["status"] == "optimal"
    assert _recompute(Path(RC2074), doc["routes"]) == pytest.approx(doc["objective"], abs=1e-6)
    assert not list(tmp_path.glob(".*tmp"))  # no temp file left behind


def test_enumerate_method(capsys: pytest.CaptureFixture[str]) -> None:
    """--method enumerate solves tiny instances exactly."""
    assert main(["solve", RC2074, "--vehicles", "2", "--capacity", "3", "--method", "enumerate", "--quiet"]) == 0
    assert capsys.readouterr().out.startswith("optimal 256.19")


def test_memory_limit_stops_branch_and_price(capsys: pytest.CaptureFixture[str]) -> None:
    """--memory-limit reaches branch-and-price, which stops with its warm start's plan and says why."""
    args = ["solve", RC2074, "--vehicles", "2", "--capacity", "3", "--method", "bp", "--memory-limit", "1"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "feasible" in out and "memory limit 1 MB reached" in out


def test_component_switches_reach_branch_and_price(capsys: pytest.CaptureFixture[str]) -> None:
    """The --no-… switches of bp's components (and --route-enumeration) reach it, and its optimum
    is unchanged."""
    base = ["solve", RC2074, "--vehicles", "2", "--capacity", "3", "--method", "bp", "--quiet"]
    assert main(base) == 0
    first = capsys.readouterr().out
    off = [
        "--no-capacity-cuts",
        "--no-subset-row-cuts",
        "--no-completion-bounds",
        "--no-arc-fixing",
        "--no-diving",
        "--no-plan-search",
    ]
    assert main([*base, *off, "--route-enumeration"]) == 0
    assert capsys.readouterr().out.split()[:2] == first.split()[:2] == ["optimal", "256.1956"]


def test_infeasible_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An infeasible instance exits 1 and names the reason."""
    path = _write(tmp_path, GOOD.replace("5 30", "1 4"))
    assert main(["solve", path, "--vehicles", "1", "--capacity", "5"]) == 1
    assert "customer 1: cannot be reached" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["solve", "{tmp}/missing.txt", "--vehicles", "1", "--capacity", "1"], "no such file"),
        (["solve", "{bad_window}", "--vehicles", "1", "--capacity", "5"], "customer 1: ready time 50 is after due"),
        (["solve", "{good}"], "give vehicles and capacity"),
        (["solve", "{good}", "--vehicles", "1"], "give capacity"),
        (["solve", "{bad_row}", "--vehicles", "1", "--capacity", "5"], "line 3: matrix row 1 has 2 entries"),
        (
            ["solve", "{good}", "--vehicles", "1", "--capacity", "5", "--method", "milp", "--solver", "nosuch"],
            "solver 'nosuch'",
        ),
        (
            ["solve", "{good}", "--vehicles", "1", "--capacity", "5", "--method", "hgs", "--gap", "0.1"],
            "'gap' do not apply",
        ),
        (
            ["solve", "{good}", "--vehicles", "1", "--capacity", "5", "--method", "hgs", "--memory-limit", "500"],
            "'memory_limit' do not apply",
        ),
        (
            ["solve", "{good}", "--vehicles", "1", "--capacity", "5", "--method", "milp", "--no-capacity-cuts"],
            "'capacity_cuts' do not apply",
        ),
        (["solve", "{good}", "--vehicles", "1", "--capacity", "5", "--formulation", "seed"], "need an explicit method"),
        (["solve", "{good}", "--vehicles", "1", "--capacity", "1"], "exceeds the fleet"),
        (
            ["solve", "{good}", "--vehicles", "1", "--capacity", "5", "--method", "enumerate", "--round", "1"],
            "Solomon files only",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    """Bad input prints one line on stderr and exits 2 (infeasible fleets exit 1)."""
    files = {
        "tmp": str(tmp_path),
        "good": _write(tmp_path, GOOD, "good.txt"),
        "bad_window": _write(tmp_path, GOOD.replace("5 30", "50 30"), "w.txt"),
        "bad_row": _write(tmp_path, GOOD.replace("15 10 12", "15 10"), "r.txt"),
    }
    code = main([a.format(**files) for a in args])
    captured = capsys.readouterr()
    if "exceeds the fleet" in message:
        assert code == 1 and message in captured.out
        return
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in captured.err


@pytest.mark.parametrize(
    "args",
    [
        ["solve", RC2074, "--vehicles", "0", "--capacity", "1"],
        ["solve", RC2074, "--vehicles", "1", "--capacity", "-3"],
        ["solve", RC2074, "--vehicles", "1", "--capacity", "3", "--epsilon", "-1"],
        ["solve", RC2074, "--vehicles", "1", "--capacity", "3", "--time-limit", "0"],
        ["solve", RC2074, "--vehicles", "1", "--capacity", "3", "--method", "magic"],
        ["solve", RC2074, "--vehicles", "1", "--capacity", "3", "--gap", "2"],
        ["frobnicate"],
    ],
)
def test_bad_options_exit_2(capsys: pytest.CaptureFixture[str], args: list[str]) -> None:
    """Impossible parameters are usage errors (exit 2), never tracebacks."""
    with pytest.raises(SystemExit) as info:
        code = main(args)
        raise SystemExit(code)
    assert info.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


def test_console_script_runs() -> None:
    """The installed entry point works end to end in a subprocess."""
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "rccvrptw.cli",
            "solve",
            RC2074,
            "--vehicles",
            "6",
            "--capacity",
            "10",
            "--method",
            "milp",
            "--formulation",
            "seed",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    status, objective = proc.stdout.split()
    assert status == "optimal" and math.isclose(float(objective), 245.0312, abs_tol=1e-3)


def test_default_method_proves_with_branch_and_price(capsys: pytest.CaptureFixture[str]) -> None:
    """With no method flags the CLI proves a paper instance (auto: branch-and-price)."""
    assert main(["solve", RC2074, "--vehicles", "6", "--capacity", "10"]) == 0
    text = capsys.readouterr().out
    assert "method     bp" in text and "status     optimal" in text and "auto chose branch-and-price" in text


def test_subset_row_switch_reaches_branch_and_price() -> None:
    """--no-subset-row-cuts reaches ``BpParams`` (and does not apply to other methods)."""
    from unittest.mock import patch

    import rccvrptw.bp.solver as bp_solver

    seen: list[object] = []
    real = bp_solver.BranchAndPrice

    def spy(data: object, params: object, *args: object, **kwargs: object) -> object:
        seen.append(params)
        return real(data, params, *args, **kwargs)  # type: ignore[arg-type]

    base = ["solve", RC2074, "--vehicles", "2", "--capacity", "3", "--method", "bp", "--quiet"]
    with patch.object(bp_solver, "BranchAndPrice", spy):
        assert main([*base, "--no-subset-row-cuts"]) == 0
        assert main(base) == 0
    assert [p.subset_row_cuts for p in seen] == [False, True]  # type: ignore[attr-defined]
    assert main(["solve", RC2074, "--vehicles", "2", "--capacity", "3", "--method", "hgs", "--no-subset-row-cuts"]) == 2


def test_crossover_reaches_the_search(capsys: pytest.CaptureFixture[str]) -> None:
    """--crossover names the options of ``SearchParams`` and is an error for the exact methods."""
    from rccvrptw.cli import build_parser
    from rccvrptw.hgs.params import CROSSOVERS

    for choice in CROSSOVERS:
        assert build_parser().parse_args(["solve", RC2074, "--crossover", choice]).crossover == choice
    with pytest.raises(SystemExit):
        build_parser().parse_args(["solve", RC2074, "--crossover", "pmx"])
    capsys.readouterr()
    base = ["solve", RC2074, "--vehicles", "2", "--capacity", "3", "--quiet"]
    assert main([*base, "--method", "hgs", "--crossover", "srex", "--max-iterations", "20"]) == 0
    assert main([*base, "--method", "bp", "--crossover", "srex"]) == 2
    assert "crossover" in capsys.readouterr().err
