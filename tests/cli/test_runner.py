"""The command runner: ``--debug`` anywhere, only the library's loggers configured, versions, progress."""

from __future__ import annotations

import logging
from importlib.metadata import version

import pytest

from rccvrptw.cli import main
from tests.conftest import PB_DIR

RC2074 = str(PB_DIR / "rc_207.4.txt")
FLEET = ["--vehicles", "2", "--capacity", "10"]


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_before_or_after_the_subcommand(where: str, capsys) -> None:
    """``--debug`` is accepted at either place and sends the library's debug log to stderr."""
    args = ["solve", RC2074, *FLEET, "--method", "bp", "--quiet"]
    argv = ["--debug", *args] if where == "before" else [*args, "--debug"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "DEBUG rccvrptw." in err


def test_debug_configures_only_the_library_loggers(capsys) -> None:
    """No handler is left on the root logger, nor on the library's loggers after the command."""
    root = logging.getLogger()
    before = (list(root.handlers), root.level)
    assert main(["solve", RC2074, *FLEET, "--method", "bp", "--quiet", "--debug"]) == 0
    assert (list(root.handlers), root.level) == before
    assert not logging.getLogger("rccvrptw").handlers
    assert logging.getLogger("numba").level == logging.NOTSET


def test_debug_shows_the_traceback(tmp_path) -> None:
    """Without ``--debug`` bad input is one line and exit 2; with it, the exception propagates."""
    missing = str(tmp_path / "none.txt")
    assert main(["solve", missing, *FLEET]) == 2
    with pytest.raises(Exception, match=r"none\.txt"):
        main(["solve", missing, *FLEET, "--debug"])


def test_versions_come_from_the_installed_distribution(capsys) -> None:
    """``rccvrptw --version`` and ``robot-stack --version`` print the one version of the distribution."""
    from robot_stack.cli import main as robot_main

    expected = version("rccvrptw")
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0 and capsys.readouterr().out.strip() == f"rccvrptw {expected}"
    with pytest.raises(SystemExit):
        robot_main(["--version"])
    assert capsys.readouterr().out.strip() == f"robot-stack (rccvrptw {expected})"
    import rccvrptw

    assert rccvrptw.__version__ == expected


def test_branch_and_price_progress_table(capsys) -> None:
    """``--log`` with bp prints its progress table on stdout, ending with the outcome line."""
    assert main(["solve", RC2074, *FLEET, "--method", "bp", "--log"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("bp: ProblemData(rc_207.4")
    assert out[1].split() == ["Nodes", "Open", "Columns", "Bound", "Incumbent", "Gap", "Time"]
    assert any(line.startswith("bp: optimal after ") for line in out)
