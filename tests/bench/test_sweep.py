"""Sweeps (:mod:`rccvrptw.bench.sweep`): local processes and a Dask cluster write the rows of a sequential run."""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from rccvrptw import InputError
from rccvrptw.bench.paper import COLUMNS
from rccvrptw.bench.results import ResultsWriter, read_rows
from rccvrptw.bench.sweep import Case, Dask, Finished, Processes, Sequential, SweepError, oversubscription, run_sweep
from rccvrptw.cli import main

#: Columns that are timings, so differ from run to run.
TIMING = ("runtime_s",)

#: The smallest ``bench paper --part A``: 2 instances × 2 ε with the strong MILP (4 cases, under a second each).
PAPER_A = [
    "bench", "paper", "--part", "A", "--customers", "5", "--vehicles", "2", "--seeds", "2", "--regimes", "tight",
    "--formulations", "strong", "--epsilon", "0,5", "--time-limit", "30", "--threads", "1",
]  # fmt: skip


def _untimed(path: Path) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if k not in TIMING} for row in read_rows(path)]


@pytest.fixture(scope="module")
def sequential(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The CSV of the study run one case after the other in this process."""
    out = tmp_path_factory.mktemp("sequential") / "paper.csv"
    assert main([*PAPER_A, "--output", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A local Dask cluster: two worker processes of one thread each."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as local:
        yield local


def test_sequential_run_writes_every_row_in_case_order(sequential: Path) -> None:
    """The sequential run has one row per instance × ε, in case order, all optimal."""
    rows = read_rows(sequential)
    assert [(r["instance"], r["epsilon"]) for r in rows] == [
        ("syn-n5-k2-tight-0", "0.0"),
        ("syn-n5-k2-tight-0", "5.0"),
        ("syn-n5-k2-tight-1", "0.0"),
        ("syn-n5-k2-tight-1", "5.0"),
    ]
    assert all(r["status"] == "optimal" for r in rows) and list(rows[0]) == list(COLUMNS)


def test_jobs_2_writes_the_rows_of_a_sequential_run(sequential: Path, tmp_path: Path) -> None:
    """``--jobs 2``: the same CSV as the sequential run, row for row, up to the timing column."""
    out = tmp_path / "jobs.csv"
    assert main([*PAPER_A, "--output", str(out), "--quiet", "--jobs", "2"]) == 0
    assert _untimed(out) == _untimed(sequential)


def test_dask_writes_the_rows_of_a_sequential_run(sequential: Path, cluster: Any, tmp_path: Path) -> None:
    """``--dask ADDRESS`` on a two-worker LocalCluster: the same CSV as the sequential run."""
    out = tmp_path / "dask.csv"
    assert main([*PAPER_A, "--output", str(out), "--quiet", "--dask", cluster.scheduler_address]) == 0
    assert _untimed(out) == _untimed(sequential)


def test_unreachable_scheduler_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A scheduler nobody listens on: exit 2 after the timeout, one line naming the address."""
    pytest.importorskip("distributed")
    out = tmp_path / "x.csv"
    args = [*PAPER_A, "--output", str(out), "--dask", "tcp://127.0.0.1:1", "--dask-timeout", "1"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tcp://127.0.0.1:1" in err[0] and "cannot reach the Dask scheduler" in err[0]


@pytest.mark.parametrize(
    "extra",
    [["--jobs", "2", "--dask", "tcp://127.0.0.1:8786"], ["--dask-timeout", "3"], ["--jobs", "0"]],
    ids=["jobs-and-dask", "timeout-without-dask", "no-workers"],
)
def test_sweep_options_that_do_not_go_together_are_errors(extra: list[str], tmp_path: Path) -> None:
    """--jobs with --dask, --dask-timeout without --dask and --jobs 0 are usage errors (exit 2)."""
    try:
        code = main([*PAPER_A, "--output", str(tmp_path / "x.csv"), *extra])
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code  # type: ignore[assignment]
    assert code == 2


def test_resume_after_an_interruption_keeps_finished_rows(sequential: Path, tmp_path: Path) -> None:
    """A file cut after two rows (and a torn third): --resume keeps both rows as they are and adds the rest."""
    out = tmp_path / "cut.csv"
    lines = sequential.read_text(encoding="utf-8").splitlines(keepends=True)
    out.write_text("".join(lines[:3]) + lines[3][:15], encoding="utf-8")  # header, two rows, a torn line
    kept = read_rows(out)
    assert len(kept) == 2
    assert main([*PAPER_A, "--output", str(out), "--quiet", "--jobs", "2", "--resume"]) == 0
    rows = read_rows(out)
    assert rows[:2] == kept  # timings included: the finished rows were not run again
    assert _untimed(out) == _untimed(sequential)


def test_progress_lines_count_cases(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Without a terminal, every finished row is a line ``[k/N] ... (elapsed ..., ETA ...)`` on stderr."""
    assert main([*PAPER_A, "--output", str(tmp_path / "p.csv")]) == 0
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.startswith("[")]
    assert [line.split()[0] for line in lines] == ["[1/4]", "[2/4]", "[3/4]", "[4/4]"]
    assert all("elapsed" in line and "ETA" in line for line in lines)
    assert "proved" in captured.out and "[1/4]" not in captured.out


# ---------------------------------------------------------------------- run_sweep on toy cases


def square(x: int, *, done: frozenset[int] = frozenset()) -> list[dict[str, Any]]:
    """A toy case: one row ``x, x²``."""
    return [] if done else [{"x": x, "y": x * x}]


def crash_once(x: int, flag: str, *, done: frozenset[int] = frozenset()) -> list[dict[str, Any]]:
    """A toy case whose first run kills its worker process (a lost worker); later runs give its row."""
    if not os.path.exists(flag):
        Path(flag).touch()
        os._exit(1)
    return square(x, done=done)


def interrupt(x: int, *, done: frozenset[int] = frozenset()) -> list[dict[str, Any]]:
    """A toy case that is interrupted (Ctrl-C)."""
    raise KeyboardInterrupt


def _cases(n: int, run: Any = square, *extra: Any, at: int | None = None) -> list[Case]:
    return [Case(f"x={x}", run if x == at else square, (x, *extra) if x == at else (x,), ({"x": x},)) for x in range(n)]


def _writer(path: Path, *, resume: bool = False) -> ResultsWriter:
    return ResultsWriter(path, ["x", "y"], ["x"], resume=resume)


def test_a_lost_worker_costs_only_unfinished_cases(tmp_path: Path) -> None:
    """A worker process that dies: SweepError saying to resume; finished rows stay; resume completes in case order."""
    out = tmp_path / "toy.csv"
    flag = str(tmp_path / "crashed")
    cases = _cases(6, crash_once, flag, at=3)
    with pytest.raises(SweepError, match="resume") as info:
        run_sweep(cases, writer=_writer(out), backend=Processes(2))
    assert "worker process was lost" in info.value.reason and info.value.total == 6
    before = read_rows(out)
    assert all(r["y"] == str(int(r["x"]) ** 2) for r in before) and "3" not in {r["x"] for r in before}
    again = run_sweep(cases, writer=_writer(out, resume=True), backend=Processes(2))
    assert len(again) == 6 - len(before)
    assert [r["x"] for r in read_rows(out)] == [str(x) for x in range(6)]


def test_interrupt_keeps_finished_rows(tmp_path: Path) -> None:
    """Ctrl-C during case 2: rows 0 and 1 are on disk; a resumed sweep runs only the rest."""
    out = tmp_path / "toy.csv"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(_cases(4, interrupt, at=2), writer=_writer(out))
    assert [r["x"] for r in read_rows(out)] == ["0", "1"]
    rows = run_sweep(_cases(4), writer=_writer(out, resume=True))
    assert [r["x"] for r in rows] == [2, 3] and [r["y"] for r in read_rows(out)] == ["0", "1", "4", "9"]


def test_progress_reports_every_case_with_counts(tmp_path: Path) -> None:
    """The progress callback sees k/N for every case, starting after the rows already written."""
    out = tmp_path / "toy.csv"
    run_sweep(_cases(2), writer=_writer(out))
    seen: list[Finished] = []
    run_sweep(_cases(5), writer=_writer(out, resume=True), progress=seen.append)
    assert [(f.count, f.total, f.initial) for f in seen] == [(3, 5, 2), (4, 5, 2), (5, 5, 2)]
    assert seen[-1].eta_s == 0.0


def test_a_case_may_not_write_rows_it_did_not_declare(tmp_path: Path) -> None:
    """A row whose key the case did not declare is refused (resume and the final order rely on the keys)."""
    bad = Case("x=1", square, (1,), ({"x": 2},))
    with pytest.raises(SweepError, match="did not declare"):
        run_sweep([bad], writer=_writer(tmp_path / "toy.csv"))


def test_more_workers_than_cores_warns(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: Any) -> None:
    """A timed sweep on more processes than cores logs a warning; an untimed one does not."""
    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    with caplog.at_level(logging.WARNING, logger="rccvrptw.bench.sweep"):
        run_sweep(_cases(2), writer=_writer(tmp_path / "a.csv"), backend=Processes(2), timed=False)
        assert not caplog.records
        run_sweep(_cases(2), writer=_writer(tmp_path / "b.csv"), backend=Processes(2))
    assert any("2 solver threads at a time on the 1 cores" in r.getMessage() for r in caplog.records)
    assert oversubscription(2, 2) is None and oversubscription(4, None) is None


def test_missing_dask_is_an_input_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the dask extra, --dask names the extra to install."""
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(InputError, match=r"rccvrptw\[dask\]"):
        run_sweep(_cases(1), backend=Dask("tcp://127.0.0.1:8786"))


def test_backends_check_their_options() -> None:
    """Zero workers, an empty address or a non-positive timeout are input errors; sequential is the default."""
    with pytest.raises(InputError, match="jobs"):
        Processes(0)
    with pytest.raises(InputError, match="address"):
        Dask("")
    with pytest.raises(InputError, match="timeout"):
        Dask("tcp://127.0.0.1:8786", timeout=0)
    assert [r["y"] for r in run_sweep(_cases(3), backend=Sequential())] == [0, 1, 4]


def bad_input(x: int, *, done: frozenset[int] = frozenset()) -> list[dict[str, Any]]:
    """A toy case that finds its input bad."""
    raise InputError(f"x={x} is not allowed")


def test_a_case_with_bad_input_is_an_input_error_on_workers_too(tmp_path: Path) -> None:
    """An InputError raised by a case on a worker reaches the caller as itself (exit 2 on the command line)."""
    with pytest.raises(InputError, match="x=1 is not allowed"):
        run_sweep(_cases(3, bad_input, at=1), writer=_writer(tmp_path / "toy.csv"), backend=Processes(2))


ROBUSTNESS = [
    "bench", "robustness", "--instances", "synthetic-6", "synthetic-7", "--epsilon", "2", "5", "--gammas", "1",
    "--samples", "200", "--quiet",
]  # fmt: skip


def _without(path: Path, *columns: str) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if k not in columns} for row in read_rows(path)]


def test_robustness_on_workers_and_resumed_within_an_instance(tmp_path: Path) -> None:
    """Several rows per case: --jobs 2 writes the sequential rows; a case missing some rows redoes only those."""
    seq, par = tmp_path / "seq.csv", tmp_path / "par.csv"
    assert main([*ROBUSTNESS, "--output", str(seq)]) == 0
    assert main([*ROBUSTNESS, "--output", str(par), "--jobs", "2"]) == 0
    assert _without(par, "solve_time_s") == _without(seq, "solve_time_s")
    lines = seq.read_text(encoding="utf-8").splitlines(keepends=True)
    kept = lines[:1] + lines[1::2]  # every other row of both instances is lost
    seq.write_text("".join(kept), encoding="utf-8")
    before = read_rows(seq)
    assert main([*ROBUSTNESS, "--output", str(seq), "--resume"]) == 0
    after = read_rows(seq)
    assert _without(seq, "solve_time_s") == _without(par, "solve_time_s")
    assert all(row in after for row in before)  # kept rows untouched, timings included
