"""The seed paper's scalability study, reproducible and extended (``rccvrptw bench paper|rc2``).

*Study A* — synthetic instances sized as in the paper (:mod:`rccvrptw.bench.generate`):
``n = 11``, ``K ∈ {2, 4, 6, 8, 10}``, ``c = ⌈2n/K⌉``, 10 seeded instances per ``K`` and
window regime. *Study B* — the paper's five Potvin–Bengio RC2 instances with ``K = 6``,
``c = 10``. ``rc2`` runs all 30 RC2 instances. Each at every requested ``ε`` and formulation;
one row per instance × formulation × ε (:func:`run_cases`, a pandas DataFrame), appended to
a :class:`~rccvrptw.bench.results.ResultsWriter` as soon as it is known. Each solve is a case
of a sweep (:func:`paper_sweep`), so the study runs in this process, on local worker
processes or on a Dask cluster (:mod:`rccvrptw.bench.sweep`). Summaries are
``groupby`` tables (:func:`summary_table`, :func:`formulation_table`, :func:`speedups`).

The ``formulation`` column names what was run: a formulation of ``method="milp"``
(``seed``, ``strong``, ...) or ``setpart``, branch-and-price (``method="bp"``; the label is
kept so that the result CSVs of ``benchmarks/results`` still resume; ``bp`` is accepted as
a synonym and recorded as ``setpart``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd

from rccvrptw.bench.generate import generate_instance
from rccvrptw.bench.instances import Folder, rc2_names, read_rc2
from rccvrptw.bench.results import ResultsWriter, as_frame, records
from rccvrptw.bench.sweep import Backend, Case, Finished, run_sweep
from rccvrptw.errors import InputError
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result

__all__ = [
    "BP_LABEL",
    "COLUMNS",
    "KEY",
    "PAPER_RC2",
    "BenchCase",
    "check_formulations",
    "formulation_table",
    "method_of",
    "paper_cases",
    "paper_sweep",
    "proved",
    "rc2_cases",
    "run_cases",
    "solve_case",
    "speedups",
    "summarize",
    "summary_table",
]

log = logging.getLogger(__name__)

#: Columns of the results table, in order.
COLUMNS = (
    "study",
    "instance",
    "regime",
    "n",
    "vehicles",
    "capacity",
    "epsilon",
    "formulation",
    "warm_start",
    "status",
    "objective",
    "bound",
    "gap",
    "runtime_s",
    "time_limit",
    "start_objective",
    "arcs",
)
#: Columns that identify a row (for ``--resume``).
KEY = ("study", "instance", "vehicles", "capacity", "epsilon", "formulation")

#: The five RC2 instances of the seed paper's Table (K = 6, c = 10).
PAPER_RC2 = ("rc_204.3", "rc_207.4", "rc_205.1", "rc_203.1", "rc_202.1")

#: A gap at or below this counts as proven optimal.
PROVED_GAP = 1e-6

#: The ``formulation`` label of branch-and-price (``method="bp"``), and its synonyms.
BP_LABEL = "setpart"
_BP_SYNONYMS = ("setpart", "bp")


@dataclass(frozen=True)
class BenchCase:
    """One instance of a study, before ε and formulation are applied."""

    study: str
    instance: str
    regime: str
    data: ProblemData


def paper_cases(
    *,
    customers: int = 11,
    vehicles: Sequence[int] = (2, 4, 6, 8, 10),
    seeds: int = 10,
    regimes: Sequence[str] = ("tight", "loose"),
    capacity: int | None = None,
) -> Iterator[BenchCase]:
    """Study A: ``seeds`` synthetic instances per ``K`` and window regime."""
    for regime in regimes:
        for k in vehicles:
            for seed in range(seeds):
                data = generate_instance(customers, k, seed=seed, regime=regime, capacity=capacity)
                yield BenchCase("A", data.name, regime, data)


def rc2_cases(
    names: Iterable[str] | None = None,
    *,
    directory: Folder | None = None,
    vehicles: Sequence[int] = (6,),
    capacity: float = 10.0,
    study: str = "B",
) -> list[BenchCase]:
    """RC2 instances (Potvin–Bengio TSPTW files) with ``K`` vehicles of capacity ``capacity``.

    ``names`` default to every ``rc_2*`` file; ``directory`` to the bundled copies
    (:mod:`rccvrptw.bench.instances`). Every file is read (and checked) before returning.
    """
    wanted = rc2_names(directory) if names is None else list(names)
    datas = [read_rc2(name, vehicles=k, capacity=capacity, directory=directory) for name in wanted for k in vehicles]
    return [BenchCase(study, data.name, "rc2", data) for data in datas]


def method_of(formulation: str) -> tuple[str, dict[str, Any]]:
    """The ``solve`` method and options of a ``formulation`` label (``setpart`` -> ``("bp", {})``)."""
    if formulation in _BP_SYNONYMS:
        return "bp", {}
    return "milp", {"formulation": formulation}


def check_formulations(names: Sequence[str]) -> list[str]:
    """The labels to record for ``names`` (``bp`` becomes ``setpart``); unknown ones are an error.

    Raises
    ------
    InputError
        Naming the unknown formulations and the valid ones.
    """
    from rccvrptw.methods import get_method

    labels = [BP_LABEL if name in _BP_SYNONYMS else name for name in names]
    for label in labels:
        method, options = method_of(label)
        try:
            get_method(method).make_params(**options)
        except InputError as exc:
            raise InputError(f"formulation {label!r}: {exc} (or {BP_LABEL}, branch-and-price)") from None
    return list(dict.fromkeys(labels))


def paper_sweep(
    cases: Iterable[BenchCase],
    *,
    formulations: Sequence[str] = ("strong",),
    epsilons: Sequence[float] = (0.0,),
    time_limit: float | None = 60.0,
    threads: int | None = None,
    warm_start: str = "auto",
) -> list[Case]:
    """The sweep of :func:`run_cases`: one :class:`~rccvrptw.bench.sweep.Case` per instance × ε × formulation."""
    labels = check_formulations(formulations)
    out: list[Case] = []
    for case in cases:
        for eps in epsilons:
            data = case.data.replace(epsilon=float(eps))
            for label in labels:
                key = dict(
                    study=case.study,
                    instance=case.instance,
                    vehicles=data.num_vehicles,
                    capacity=_cap_label(data),
                    epsilon=float(eps),
                    formulation=label,
                )
                args = (key, case.regime, data, label, time_limit, threads, warm_start)
                out.append(Case(f"{case.instance} eps={float(eps):g} {label}", solve_case, args, (key,)))
    return out


def solve_case(
    key: dict[str, Any],
    regime: str,
    data: ProblemData,
    label: str,
    time_limit: float | None,
    threads: int | None,
    warm_start: str,
    *,
    done: frozenset[int] = frozenset(),
) -> list[dict[str, Any]]:
    """One row of the study: ``data`` solved with ``label`` (run by a sweep, in any process)."""
    if done:
        return []
    result = _solve(data, label, time_limit=time_limit, threads=threads, warm_start=warm_start)
    row = {**key, **_result_columns(result)}
    row.update(regime=regime, n=data.num_customers, time_limit=time_limit)
    return [row]


def run_cases(
    cases: Iterable[BenchCase],
    *,
    formulations: Sequence[str] = ("strong",),
    epsilons: Sequence[float] = (0.0,),
    time_limit: float | None = 60.0,
    threads: int | None = None,
    warm_start: str = "auto",
    writer: ResultsWriter | None = None,
    backend: Backend | None = None,
    progress: Callable[[Finished], None] | None = None,
) -> pd.DataFrame:
    """Solve every case at every box ``ε`` with every formulation: one row per solve.

    Parameters
    ----------
    cases
        The instances (:func:`paper_cases`, :func:`rc2_cases`).
    formulations
        Labels checked by :func:`check_formulations` (``seed``, ``strong``, ``setpart``...).
    epsilons
        Box deviations applied to every case.
    time_limit, threads, warm_start
        Options of every solve.
    writer
        Rows already in it are skipped (``--resume``); new rows are appended at once, and the
        file is put in case order at the end (:func:`~rccvrptw.bench.sweep.run_sweep`).
    backend
        Where the solves run (default in this process; :class:`~rccvrptw.bench.sweep.Processes`,
        :class:`~rccvrptw.bench.sweep.Dask`).
    progress
        Called with every finished solve.

    Returns
    -------
    pandas.DataFrame
        The rows solved now, columns :data:`COLUMNS`.
    """
    sweep = paper_sweep(
        cases,
        formulations=formulations,
        epsilons=epsilons,
        time_limit=time_limit,
        threads=threads,
        warm_start=warm_start,
    )
    rows = run_sweep(sweep, writer=writer, backend=backend, progress=progress, threads=threads or 1)
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _solve(data: ProblemData, label: str, *, time_limit: float | None, threads: int | None, warm_start: str) -> Result:
    from rccvrptw.solve import solve

    method, options = method_of(label)
    if threads is not None:
        options["threads"] = threads
    return solve(data, method, time_limit=time_limit, warm_start=warm_start, **options)


def _result_columns(result: Result) -> dict[str, Any]:
    """Status, objective, bound, gap, time, and the warm start and arcs of the method's info."""
    from rccvrptw.bp import BpInfo
    from rccvrptw.milp import MilpInfo

    row: dict[str, Any] = dict(
        status=result.status,
        objective=result.objective,
        bound=result.bound,
        gap=result.gap,
        runtime_s=result.runtime_s,
    )
    info = result.info
    if isinstance(info, MilpInfo):
        row.update(warm_start=info.warm_start, start_objective=info.warm_start_objective, arcs=info.size.arcs)
    elif isinstance(info, BpInfo):
        row.update(warm_start=info.warm_start, start_objective=info.warm_start_objective, arcs=info.arcs)
    return row


def _cap_label(data: ProblemData) -> str:
    caps = sorted({float(c) for c in data.capacity}, reverse=True)
    return "/".join(f"{c:g}" for c in caps)


def proved(frame: pd.DataFrame) -> pd.Series:
    """Per row: proven optimal (status ``optimal``, gap ≤ ``PROVED_GAP``) or proven infeasible."""
    gap = pd.to_numeric(frame["gap"], errors="coerce")
    return (frame["status"] == "infeasible") | ((frame["status"] == "optimal") & (gap <= PROVED_GAP))


def _times(frame: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """proved, runs, median_s and max_s per group of ``by``."""
    work = frame.assign(proved=proved(frame), runtime_s=pd.to_numeric(frame["runtime_s"], errors="coerce").fillna(0.0))
    return work.groupby(by, sort=True).agg(
        proved=("proved", "sum"),
        runs=("proved", "size"),
        median_s=("runtime_s", "median"),
        max_s=("runtime_s", "max"),
    )


def summary_table(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Proved / runs, median and max time per study, regime, formulation, ε and ``K``."""
    frame = _frame(rows)
    return _times(frame, ["study", "regime", "formulation", "epsilon", "vehicles"])


def formulation_table(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Proved / runs, median and max time per study and formulation."""
    return _times(_frame(rows), ["study", "formulation"])


def speedups(rows: pd.DataFrame | Sequence[dict[str, Any]], baseline: str = "seed") -> pd.DataFrame:
    """Per study and formulation: median time of ``baseline`` / median time of the formulation."""
    medians = formulation_table(rows)["median_s"].unstack("formulation")
    out = []
    if baseline in medians:
        for study, row in medians.iterrows():
            base = row[baseline]
            for form, median in row.drop(baseline).dropna().items():
                ratio = base / median if median > 0 else math.inf
                out.append({"study": study, "formulation": form, "ratio": ratio})
    return pd.DataFrame(out, columns=["study", "formulation", "ratio"]).dropna()


def _frame(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> pd.DataFrame:
    frame = as_frame(rows, numeric=("epsilon", "vehicles", "gap", "runtime_s"))
    if "regime" not in frame:
        frame["regime"] = ""
    frame["regime"] = frame["regime"].fillna("").astype(str)
    return frame


def _proved_of(row: dict[str, Any]) -> str:
    return f"{int(row['proved'])}/{int(row['runs'])}".rjust(10)


def summarize(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> str:
    """The summary as text: :func:`summary_table`, :func:`formulation_table`, :func:`speedups`."""
    header = f"{'study':<6}{'regime':<8}{'formulation':<14}{'eps':>5}{'K':>4}{'proved':>10}{'median s':>10}{'max s':>9}"
    lines = [header, "-" * len(header)]
    for r in records(summary_table(rows)):
        lines.append(
            f"{r['study']:<6}{r['regime']:<8}{r['formulation']:<14}{r['epsilon']:>5g}{int(r['vehicles']):>4}"
            f"{_proved_of(r)}{r['median_s']:>10.2f}{r['max_s']:>9.2f}"
        )
    lines += ["", f"{'study':<6}{'formulation':<14}{'proved':>10}{'median s':>10}{'max s':>9}"]
    for r in records(formulation_table(rows)):
        lines.append(f"{r['study']:<6}{r['formulation']:<14}{_proved_of(r)}{r['median_s']:>10.2f}{r['max_s']:>9.2f}")
    for r in records(speedups(rows).set_index("study")):
        lines.append(
            f"study {r['study']}: median time seed / {r['formulation']} = {r['ratio']:.1f}x "
            "(seed capped at its time limit)"
        )
    return "\n".join(lines)
