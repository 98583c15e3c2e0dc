"""Sweeps: run a study's cases in this process, on local worker processes, or on a Dask cluster.

A study is a list of :class:`Case` values; a case is run by a top-level (picklable) function
that returns the case's rows as dicts. :func:`run_sweep` runs the cases that still have rows
to write, on the :class:`Sequential`, :class:`Processes` or :class:`Dask` backend, and hands
every finished case's rows to the driver's :class:`~rccvrptw.bench.results.ResultsWriter`
(so the CSV is written by one process, row by row, flushed, resumable). When every case has
finished, the file is rewritten atomically in case order: it is then the same, up to timing
columns, whatever the backend and however many workers.

A failure (a lost worker, a case that raised, Ctrl-C) cancels the pending cases; the rows of
finished cases stay in the file, and a rerun with ``resume=True`` runs only the rest.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

from rccvrptw.bench.results import ResultsWriter
from rccvrptw.errors import InputError

__all__ = [
    "Backend",
    "Case",
    "Dask",
    "Finished",
    "Processes",
    "Sequential",
    "SweepError",
    "oversubscription",
    "run_sweep",
]

log = logging.getLogger(__name__)

Row = dict[str, Any]

#: How local worker processes are started: ``forkserver`` starts each worker from a clean
#: server process (numba and solver threads do not survive ``fork``), cheaper than ``spawn``.
START_METHOD = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


@dataclass(frozen=True)
class Case:
    """One unit of work of a study.

    Parameters
    ----------
    label
        What the case is, for progress and error messages (e.g. ``syn-n11-k2-tight-0 eps=5 strong``).
    run
        A module-level function (so that it pickles); ``run(*args, done=frozenset(...))``
        returns the rows of the case, ``done`` holding the indices into ``keys`` of rows
        already in the results file, which the case need not compute again.
    args
        Its positional arguments (picklable).
    keys
        The key of every row the case writes (the writer's key columns), in the order the rows
        appear in a sequential run.
    """

    label: str
    run: Callable[..., list[Row]]
    args: tuple[Any, ...]
    keys: tuple[Mapping[str, Any], ...]

    def __post_init__(self) -> None:
        if not self.keys:
            raise ValueError(f"case {self.label!r}: a case writes at least one row")


@dataclass(frozen=True)
class Finished:
    """A case that has just finished: ``count`` of ``total`` cases are done (``initial`` of them before this run)."""

    case: Case
    rows: list[Row]
    count: int
    total: int
    initial: int
    elapsed_s: float

    @property
    def eta_s(self) -> float | None:
        """Seconds left at the rate of this run's cases so far (``None`` before the first)."""
        ran = self.count - self.initial
        return self.elapsed_s / ran * (self.total - self.count) if ran > 0 else None


class SweepError(RuntimeError):
    """A sweep stopped before every case finished (a lost worker, a failed case).

    The rows of the ``finished`` cases (of ``total``) are in the results file; rerun with
    ``resume`` to run the rest. ``reason`` says what happened.
    """

    def __init__(self, reason: str, finished: int, total: int) -> None:
        self.reason, self.finished, self.total = reason, finished, total
        super().__init__(f"{reason}; {finished} of {total} cases finished; rerun with resume to run the rest")


@dataclass(frozen=True)
class Sequential:
    """Run the cases one after the other in this process."""

    @property
    def workers(self) -> int:
        return 1


@dataclass(frozen=True)
class Processes:
    """Run the cases on ``jobs`` local worker processes (started with ``START_METHOD``)."""

    jobs: int

    def __post_init__(self) -> None:
        if self.jobs < 1:
            raise InputError(f"jobs: need at least 1 worker process, got {self.jobs}")

    @property
    def workers(self) -> int:
        return self.jobs


@dataclass(frozen=True)
class Dask:
    """Submit the cases to the Dask distributed scheduler at ``address`` (``tcp://host:8786``).

    ``timeout`` is how many seconds to try to reach the scheduler before giving up. Needs
    the ``dask`` extra (``pip install "rccvrptw[dask]"``).
    """

    address: str
    timeout: float = 10.0

    def __post_init__(self) -> None:
        if not self.address:
            raise InputError("dask: the scheduler address is empty; give one like tcp://127.0.0.1:8786")
        if not self.timeout > 0:
            raise InputError(f"dask: the timeout must be positive, got {self.timeout}")


Backend = Sequential | Processes | Dask


def oversubscription(concurrent: int, cores: int | None, *, where: str = "this machine") -> str | None:
    """The warning for timed cases needing ``concurrent`` cores at a time on ``cores``, or ``None`` when they fit."""
    if cores is None or concurrent <= cores:
        return None
    return (
        f"{concurrent} solver threads at a time on the {cores} cores of {where}: the cases compete for cores, so "
        "their timings (and what a time limit lets a solver find) are distorted; use fewer workers for a timing study"
    )


def run_sweep(
    cases: Sequence[Case],
    *,
    writer: ResultsWriter | None = None,
    backend: Backend | None = None,
    progress: Callable[[Finished], None] | None = None,
    timed: bool = True,
    threads: int = 1,
) -> list[Row]:
    """Run every case that still has a row missing from ``writer``; return the rows computed now.

    Parameters
    ----------
    cases
        The study, in the order of a sequential run.
    writer
        Where rows go as soon as their case finishes; its rows are skipped (``resume``). When
        every case has finished, the file is rewritten (atomically) in case order, rows of
        other cases already in the file first.
    backend
        :class:`Sequential` (default), :class:`Processes` or :class:`Dask`.
    progress
        Called in the driver with every finished case (:class:`Finished`); if it has a
        ``start(total, initial)`` method, that is called first with the number of cases and
        of those already done.
    timed
        The study's results include timings or depend on a time limit: warn (log) when the
        cases running at a time need more cores than there are.
    threads
        Threads each case uses (a solver's ``threads`` option), counted in that check.

    Returns
    -------
    list of dict
        The rows computed now, in the order their cases finished.

    Raises
    ------
    SweepError
        When a worker is lost or a case raises: pending cases are cancelled, finished rows
        are in the file.
    InputError
        When the Dask scheduler cannot be reached, or the ``dask`` extra is missing.
    """
    backend = backend or Sequential()
    driver = _Driver(cases, writer, progress)
    start_display = getattr(progress, "start", None)
    if callable(start_display):
        start_display(driver.total, driver.initial)
    if driver.todo:
        if isinstance(backend, Dask):
            _run_dask(backend, driver, timed, threads)
        elif isinstance(backend, Processes) and backend.jobs > 1:
            _run_processes(backend, driver, timed, threads)
        else:
            for index, done in driver.todo:
                case = cases[index]
                driver.finish(index, case.run(*case.args, done=done))
    if writer is not None:
        _rewrite_in_case_order(writer, cases)
    return driver.computed


class _Driver:
    """The driver's side of a sweep: what is left to run, and every finished case's rows into the writer."""

    def __init__(
        self, cases: Sequence[Case], writer: ResultsWriter | None, progress: Callable[[Finished], None] | None
    ) -> None:
        self.cases, self.writer, self.progress = cases, writer, progress
        self.todo: list[tuple[int, frozenset[int]]] = []
        for index, case in enumerate(cases):
            done = frozenset(i for i, key in enumerate(case.keys) if writer is not None and writer.done(**key))
            if len(done) < len(case.keys):
                self.todo.append((index, done))
        self.total, self.initial = len(cases), len(cases) - len(self.todo)
        self.count = self.initial
        self.computed: list[Row] = []
        self.start = time.perf_counter()

    def finish(self, index: int, rows: list[Row]) -> None:
        """Write the rows of case ``index`` (only those it declared) and report it."""
        case = self.cases[index]
        if self.writer is not None:
            declared = {self.writer.key_of(k) for k in case.keys}
            stray = [self.writer.key_of(r) for r in rows if self.writer.key_of(r) not in declared]
            if stray:
                raise self.stopped(index, f"returned rows it did not declare: {stray[:3]}")
        for row in rows:
            if self.writer is not None:
                self.writer.write(row)
            self.computed.append(row)
        self.count += 1
        if self.progress is not None:
            elapsed = time.perf_counter() - self.start
            self.progress(Finished(case, rows, self.count, self.total, self.initial, elapsed))

    def stopped(self, index: int, reason: str) -> SweepError:
        """The error that ends the sweep because case ``index`` did not finish."""
        return SweepError(f"case {self.cases[index].label!r} {reason}", self.count, self.total)


def _rewrite_in_case_order(writer: ResultsWriter, cases: Sequence[Case]) -> None:
    rows = writer.rows()
    by_key: dict[tuple[str, ...], list[dict[str, str]]] = {}
    for row in rows:
        by_key.setdefault(writer.key_of(row), []).append(row)
    ordered_keys = [writer.key_of(k) for case in cases for k in case.keys]
    wanted = set(ordered_keys)
    others = [row for row in rows if writer.key_of(row) not in wanted]
    ordered = others + [row for key in dict.fromkeys(ordered_keys) for row in by_key.get(key, [])]
    writer.rewrite(ordered)


def _failure(driver: _Driver, index: int, exc: BaseException, describe: Callable[[BaseException], str]) -> Exception:
    """What a case that raised ends the sweep with: its own bad-input error, else a :class:`SweepError`."""
    if isinstance(exc, InputError):
        return exc
    error = driver.stopped(index, f"failed: {describe(exc)}")
    error.__cause__ = exc
    return error


# ---------------------------------------------------------------------- local processes


def _run_processes(backend: Processes, driver: _Driver, timed: bool, threads: int) -> None:
    if timed:
        message = oversubscription(backend.jobs * threads, os.cpu_count())
        if message:
            log.warning(message)
    context = multiprocessing.get_context(START_METHOD)
    workers = min(backend.jobs, len(driver.todo))
    executor = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_ignore_interrupts)
    pending: dict[Future[list[Row]], int] = {}
    try:
        for index, done in driver.todo:
            case = driver.cases[index]
            pending[executor.submit(case.run, *case.args, done=done)] = index
        while pending:
            ready, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in ready:
                index = pending.pop(future)
                try:
                    rows = future.result()
                except Exception as exc:
                    raise _failure(driver, index, exc, _describe) from exc
                driver.finish(index, rows)
    except BaseException:
        _stop(executor)
        raise
    executor.shutdown(wait=True)


def _ignore_interrupts() -> None:
    """Workers leave Ctrl-C to the driver, which cancels the sweep and ends them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop(executor: ProcessPoolExecutor) -> None:
    """Cancel what is queued and end the workers still running a case."""
    processes = list(getattr(executor, "_processes", {}).values())  # no public way before Python 3.14
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)
    executor.shutdown(wait=True)  # the pool's own threads notice the ended workers and clean up


def _describe(exc: BaseException) -> str:
    from concurrent.futures.process import BrokenProcessPool

    if isinstance(exc, BrokenProcessPool):
        return "a worker process was lost"
    return _one_line(exc)


def _one_line(exc: BaseException, limit: int = 300) -> str:
    """``Type: message`` on one line (messages of remote errors span several)."""
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


# ---------------------------------------------------------------------- dask


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise InputError('--dask needs Dask distributed: pip install "rccvrptw[dask]"') from None
    return distributed


def _connect(backend: Dask) -> Any:
    distributed = _distributed()
    try:
        return distributed.Client(backend.address, timeout=backend.timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(f"--dask {backend.address}: cannot reach the Dask scheduler ({reason})") from None


def _cluster_check(client: Any, threads: int) -> None:
    """Warn when some host runs more tasks at a time (worker threads × ``threads``) than it has cores."""
    workers = client.scheduler_info().get("workers", {})
    if not workers:
        log.warning("the Dask cluster has no workers yet: cases wait until one joins")
        return
    try:
        cores = client.run(os.cpu_count)
    except Exception:  # a worker that cannot run it only loses the warning
        cores = {}
    hosts: dict[str, list[int]] = {}
    for address, info in workers.items():
        host = str(info.get("host", address))
        tasks, n = hosts.setdefault(host, [0, 0])
        hosts[host] = [tasks + int(info.get("nthreads", 1)), max(n, int(cores.get(address) or 0))]
    for host, (tasks, n) in hosts.items():
        message = oversubscription(tasks * threads, n or None, where=f"Dask host {host}")
        if message:
            log.warning(message)


def _run_dask(backend: Dask, driver: _Driver, timed: bool, threads: int) -> None:
    distributed = _distributed()
    client = _connect(backend)
    futures: dict[Any, int] = {}
    token = uuid.uuid4().hex[:12]  # one sweep's tasks are never mistaken for another's
    try:
        if timed:
            _cluster_check(client, threads)
        for index, done in driver.todo:
            case = driver.cases[index]
            key = f"{getattr(case.run, '__name__', 'case')}-{index}-{token}"
            futures[client.submit(case.run, *case.args, done=done, pure=False, key=key)] = index
        for future in distributed.as_completed(list(futures), loop=client.loop):
            index = futures[future]
            try:
                rows = future.result()
            except Exception as exc:
                raise _failure(driver, index, exc, _describe_dask) from exc
            driver.finish(index, rows)
    except BaseException:
        client.cancel(list(futures), force=True)
        raise
    finally:
        client.close(timeout=backend.timeout)


def _describe_dask(exc: BaseException) -> str:
    name = type(exc).__name__
    if name == "KilledWorker":
        return "its Dask workers were lost"
    return _one_line(exc)
