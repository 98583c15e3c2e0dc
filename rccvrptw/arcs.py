"""Arcs that no feasible plan can use, and ready times tightened through predecessors.

Preprocessing shared by the exact methods (the strong MILP and branch-and-price); it reads
the worst-case travel times of the schedule algebra (:mod:`rccvrptw.schedule`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rccvrptw.problem import ProblemData
from rccvrptw.schedule import TOLERANCE, tables, within

__all__ = ["ArcSet", "eliminate_arcs"]


@dataclass(frozen=True)
class ArcSet:
    """Arcs kept by :func:`eliminate_arcs` and the tightened ready times.

    Attributes
    ----------
    arcs
        ``(i, j)`` pairs, depot ``0`` included (``(0, j)`` departures, ``(i, 0)`` returns).
    ready
        Tightened ready times per node (a valid lower bound on every service start).
    removed
        Number of customer-to-customer arcs eliminated.
    """

    arcs: tuple[tuple[int, int], ...]
    ready: tuple[float, ...]
    removed: int


def eliminate_arcs(data: ProblemData, *, tighten: bool = True) -> ArcSet:
    """Arcs that some feasible plan may use, and ready times tightened through predecessors.

    An arc ``i → j`` between customers is dropped when even leaving ``i`` at its earliest
    possible service start misses ``j``'s window under the worst case
    (``r_i + srv_i + d_ij > u_j``, with ``d`` the worst case of the set when one deviation
    can apply), or when ``q_i + q_j`` exceeds the largest capacity. Ready times are raised
    to ``min`` over the remaining predecessors of ``r_i + srv_i + d̄_ij`` (nominal: a lower
    bound for every layer), repeated until stable.
    """
    n = data.num_customers
    # (lowest, highest) travel time an arc can take in the worst-case layer.
    tab = tables(data, "worst")
    low, high = tab.base, tab.deviated
    s = data.service_time
    due = data.due
    q = data.demand
    cap = float(data.capacity.max())
    ready = np.array(data.ready, dtype=np.float64)
    ready[0] = 0.0
    keep = np.ones((n + 1, n + 1), dtype=bool)
    np.fill_diagonal(keep, False)
    for i in range(1, n + 1):
        for j in range(1, n + 1):
            if i != j and not within(q[i] + q[j], cap):
                keep[i, j] = False
    if tighten:
        for _ in range(n + 1):
            changed = False
            for j in range(1, n + 1):
                for i in range(1, n + 1):
                    if keep[i, j] and not within(ready[i] + s[i] + high[i, j], due[j]):
                        keep[i, j] = False
                        changed = True
            for j in range(1, n + 1):
                preds = [i for i in range(0, n + 1) if keep[i, j]]
                if not preds:
                    continue
                earliest = min(
                    (float(s[0] + low[0, j]) if i == 0 else float(ready[i] + s[i] + low[i, j])) for i in preds
                )
                if earliest > ready[j] + TOLERANCE and within(earliest, due[j]):
                    ready[j] = earliest
                    changed = True
            if not changed:
                break
    removed = int(n * (n - 1) - keep[1:, 1:].sum())
    arcs = [(0, j) for j in range(1, n + 1)]
    arcs += [(i, j) for i in range(1, n + 1) for j in range(1, n + 1) if keep[i, j]]
    arcs += [(i, 0) for i in range(1, n + 1)]
    return ArcSet(arcs=tuple(arcs), ready=tuple(float(r) for r in ready), removed=removed)
