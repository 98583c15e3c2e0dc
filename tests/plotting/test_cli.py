"""``rccvrptw solve|simulate --plot FILE``: the figure is written, bad extensions exit 2 before any work."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from rccvrptw.bench.instances import RC2_FOLDER, bundled
from rccvrptw.cli import main

RC2074 = str(bundled(RC2_FOLDER).joinpath("rc_207.4.txt"))
FLEET = ["--vehicles", "2", "--capacity", "10", "--epsilon", "2"]
PNG = b"\x89PNG\r\n\x1a\n"


def _solve(tmp_path: Path, *extra: str) -> list[str]:
    return ["solve", RC2074, *FLEET, "--method", "enumerate", *extra]


def test_solve_plot_writes_the_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A solved plan is drawn into the PNG named, without a pyplot figure; the command says so."""
    png = tmp_path / "plan.png"
    before = plt.get_fignums()
    assert main(_solve(tmp_path, "--plot", str(png))) == 0
    assert f"wrote {png}" in capsys.readouterr().out
    assert png.read_bytes().startswith(PNG)
    assert plt.get_fignums() == before
    assert [p.name for p in tmp_path.iterdir()] == ["plan.png"]  # no temporary file left


def test_solve_plot_bad_extension_exits_2_before_solving(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An extension matplotlib cannot write is one line on stderr, exit 2, no solve and no file."""
    assert main(_solve(tmp_path, "--plot", str(tmp_path / "plan.docx"))) == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert out.err.count("\n") == 1 and "matplotlib cannot write .docx files" in out.err
    assert list(tmp_path.iterdir()) == []


def test_solve_plot_without_a_solution_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An infeasible instance exits 1 and says the figure was not written."""
    png = tmp_path / "plan.png"
    args = ["solve", RC2074, "--vehicles", "1", "--capacity", "2", "--method", "enumerate", "--plot", str(png)]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "no solution (infeasible)" in err and "not written" in err
    assert not png.exists()


def test_simulate_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`simulate --plot` writes the two simulation panels; a bad extension exits 2 before simulating."""
    plan = tmp_path / "plan.json"
    assert main(_solve(tmp_path, "--quiet", "--output", str(plan))) == 0
    png = tmp_path / "sim.png"
    sim = ["simulate", RC2074, str(plan), *FLEET, "--samples", "200"]
    assert main([*sim, "--plot", str(png)]) == 0
    assert f"wrote {png}" in capsys.readouterr().out
    assert png.read_bytes().startswith(PNG)
    assert main([*sim, "--plot", str(tmp_path / "sim")]) == 2
    out = capsys.readouterr()
    assert out.out == "" and "no file extension" in out.err
