"""``rccvrptw solve --method hgs``: options, statistics CSV, exit codes."""

from __future__ import annotations

import csv

import pytest

from rccvrptw.cli import main
from rccvrptw.hgs import compile_kernels
from tests.conftest import PB_DIR

compile_kernels()


def test_cli_solve_hgs_writes_stats(tmp_path, capsys) -> None:
    """The CLI solves with HGS, prints the plan and writes per-iteration statistics."""
    stats = tmp_path / "s.csv"
    code = main(
        [
            "solve",
            str(PB_DIR / "rc_207.4.txt"),
            "--vehicles",
            "6",
            "--capacity",
            "10",
            "--method",
            "hgs",
            "--iterations",
            "20",
            "--seed",
            "3",
            "--stats",
            str(stats),
            "--no-progress",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "feasible" in out and "245.0312" in out
    with stats.open() as fh:
        assert len(list(csv.DictReader(fh))) == 20


def test_cli_bad_seed_is_an_input_error(capsys) -> None:
    """A negative seed is a usage error: exit code 2 and a one-line message."""
    with pytest.raises(SystemExit) as info:
        main(
            [
                "solve",
                str(PB_DIR / "rc_207.4.txt"),
                "--vehicles",
                "6",
                "--capacity",
                "10",
                "--method",
                "hgs",
                "--seed",
                "-1",
            ]
        )
    assert info.value.code == 2
    assert "--seed" in capsys.readouterr().err
