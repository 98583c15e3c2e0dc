"""Per-iteration statistics of the hybrid genetic search, exportable as CSV."""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["IterationRecord", "Statistics"]


@dataclass(frozen=True)
class IterationRecord:
    """One iteration: costs are penalised for the sub-populations, the objective (unpenalised) for ``best``."""

    iteration: int
    runtime_s: float
    best_cost: float
    current_cost: float
    feasible_avg_cost: float
    infeasible_avg_cost: float
    num_feasible: int
    num_infeasible: int
    feasible_share: float
    penalty_time_warp: float
    penalty_capacity: float


@dataclass
class Statistics:
    """Iteration records of one run, plus counters of the compiled local search."""

    records: list[IterationRecord] = field(default_factory=list)
    move_evaluations: int = 0
    local_search_time_s: float = 0.0

    def add(self, record: IterationRecord) -> None:
        """Append one iteration's record."""
        self.records.append(record)

    def __len__(self) -> int:
        return len(self.records)

    @property
    def num_iterations(self) -> int:
        """Iterations recorded."""
        return len(self.records)

    @property
    def move_evaluations_per_second(self) -> float:
        """Local-search move evaluations per second of local-search time."""
        return self.move_evaluations / self.local_search_time_s if self.local_search_time_s > 0 else math.nan

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write one row per iteration (columns as :class:`IterationRecord`), atomically."""
        from rccvrptw.io.atomic import atomic_write_text

        names = [f.name for f in fields(IterationRecord)]
        fh = io.StringIO(newline="")
        w = csv.DictWriter(fh, fieldnames=names)
        w.writeheader()
        for rec in self.records:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in asdict(rec).items()})
        atomic_write_text(path, fh.getvalue())

    def to_dataframe(self) -> pd.DataFrame:
        """The records as a DataFrame."""
        import pandas as pd

        return pd.DataFrame([asdict(r) for r in self.records], columns=[f.name for f in fields(IterationRecord)])
