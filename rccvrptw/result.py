"""The result of a solve, the same type for every method (MILP, enumeration, heuristic)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from rccvrptw.evaluate import Evaluation, Solution
from rccvrptw.problem import ProblemData

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["STATUSES", "Result", "Status"]

Status = Literal["optimal", "feasible", "infeasible", "no_solution", "error"]
#: ``optimal``: proven within the requested gap; ``feasible``: stopped with an incumbent;
#: ``infeasible``: proven to have no solution; ``no_solution``: stopped without one;
#: ``error``: the solver failed.
STATUSES: tuple[Status, ...] = ("optimal", "feasible", "infeasible", "no_solution", "error")


@dataclass(frozen=True, eq=False)
class Result:
    """Outcome of :func:`rccvrptw.solve`.

    Attributes
    ----------
    status
        One of :data:`STATUSES`.
    objective
        Worst-case total latency of the returned solution, as recomputed by the evaluator
        (``None`` without a solution).
    bound
        Proven lower bound on the optimum (``None`` when the method proves none).
    gap
        ``(objective − bound) / |objective|`` (``None`` when either is missing).
    runtime_s
        Wall time of the solve, seconds.
    solution, evaluation
        The plan and its evaluation (``None`` without a solution).
    message
        Why the solve ended as it did (e.g. the infeasibility reason).
    statistics
        Per-iteration statistics of a heuristic (``None`` for exact methods).
    info
        Typed, method-specific information (a frozen dataclass of the method, e.g.
        :class:`rccvrptw.hgs.HgsInfo`: iterations, compile time; branch-and-price: nodes,
        columns, bound history); ``None`` when the method has none.
    """

    data: ProblemData = field(repr=False)
    status: Status
    method: str
    objective: float | None = None
    bound: float | None = None
    runtime_s: float = 0.0
    solution: Solution | None = None
    evaluation: Evaluation | None = field(default=None, repr=False)
    formulation: str | None = None
    solver: str | None = None
    message: str = ""
    statistics: Any = field(default=None, repr=False)
    info: Any = field(default=None, repr=False)

    def __str__(self) -> str:
        return self.summary()

    @property
    def gap(self) -> float | None:
        """Relative gap between objective and bound."""
        if self.objective is None or self.bound is None:
            return None
        if self.objective == 0:
            return 0.0 if abs(self.bound) < 1e-9 else math.inf
        return max(0.0, (self.objective - self.bound) / abs(self.objective))

    def is_feasible(self) -> bool:
        """True when a feasible solution was found."""
        return self.evaluation is not None and self.evaluation.feasible

    def cost(self) -> float:
        """The objective, or ``inf`` without a solution."""
        return math.inf if self.objective is None else self.objective

    @property
    def routes(self) -> list[list[int]]:
        """Routes with customer ids as numbered in the instance file (depot excluded)."""
        return [] if self.solution is None else self.solution.to_labels(self.data)

    def schedule(self) -> pd.DataFrame:
        """Per-customer schedule (arrival, waiting, service start, window) as a DataFrame."""
        import pandas as pd

        if self.evaluation is None:
            return pd.DataFrame()
        return self.evaluation.schedule()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the format of ``rccvrptw solve --output``)."""
        ev = self.evaluation

        def num(x: float | None) -> float | None:
            return None if x is None or not math.isfinite(x) else float(x)

        out: dict[str, Any] = {
            "instance": self.data.name,
            "method": self.method,
            "formulation": self.formulation,
            "solver": self.solver,
            "status": self.status,
            "objective": num(self.objective),
            "terms": {k: num(v) for k, v in ev.terms.items()} if ev else {},
            "objective_weights": self.data.objective.to_dict(),
            "bound": num(self.bound),
            "gap": num(self.gap),
            "runtime_s": float(self.runtime_s),
            "num_customers": self.data.num_customers,
            "vehicles": self.data.num_vehicles,
            "capacity": [float(c) for c in self.data.capacity],
            "epsilon": float(self.data.epsilon.max()),
            "budget": self.data.budget,
            "return_to_depot": self.data.return_to_depot,
            "routes": self.routes,
            "route_vehicle": [r.vehicle for r in ev.routes] if ev else [],
            "route_trip": [r.trip for r in ev.routes] if ev else [],
            "latency": {str(k): v for k, v in ev.latency().items()} if ev else {},
            "nominal_total_latency": num(ev.nominal_total_latency) if ev else None,
            "idle_time": num(ev.idle_time) if ev else None,
            "route_idle_time": [r.idle_time for r in ev.routes] if ev else [],
            "departures": [r.departure for r in ev.routes] if ev else [],
            "feasible": bool(ev.feasible) if ev else False,
            "message": self.message,
        }
        return out

    def _terms_note(self) -> str:
        """The objective's terms, after the objective, when the objective is not latency alone."""
        ev = self.evaluation
        if ev is None or self.data.latency_only:
            return ""
        terms = ", ".join(f"{k} {v:.4f}" for k, v in ev.terms.items())
        return f" ({self.data.objective.describe()}: {terms})"

    def _compile_note(self) -> str:
        compile_s = getattr(self.info, "compile_s", 0.0)
        return f" (of which {compile_s:.1f} s compiling, first run only)" if compile_s >= 0.5 else ""

    def summary(self) -> str:
        """Readable report: status, objective, bound, gap, time and every route's schedule."""

        def fmt(x: float | None, spec: str = ".4f") -> str:
            return "-" if x is None else format(x, spec)

        gap = self.gap
        lines = [
            f"instance   {self.data.summary()}",
            f"method     {self.method}"
            + (f" ({self.formulation} formulation)" if self.formulation else "")
            + (f", solver {self.solver}" if self.solver else ""),
            f"status     {self.status}" + (f": {self.message}" if self.message else ""),
            f"objective  {fmt(self.objective)}" + self._terms_note(),
            f"bound      {fmt(self.bound)}",
            f"gap        {'-' if gap is None else f'{100 * gap:.4f} %'}",
            f"time       {self.runtime_s:.2f} s{self._compile_note()}",
        ]
        ev = self.evaluation
        if ev is not None:
            used = len({r.vehicle for r in ev.routes})
            count = (
                f"{len(ev.routes)} used of {self.data.num_vehicles}"
                if self.data.is_single_wave
                else f"{len(ev.routes)} trips by {used} of {self.data.num_vehicles} vehicles"
            )
            lines.append(
                f"routes     {count}, "
                f"idle time {ev.idle_time:.2f} (worst case; nominal {ev.nominal_idle_time:.2f}), "
                f"nominal latency {ev.nominal_total_latency:.4f}"
            )
            for k, r in enumerate(ev.routes):
                trip = "" if self.data.is_single_wave else f", trip {r.trip}"
                lines.append(
                    f"  route {k} (vehicle {r.vehicle}{trip}, load {r.load:g}/{r.capacity:g}, "
                    f"latency {r.latency:.2f}, idle {r.idle_time:.2f}"
                    + (f", departs at {r.departure:g}" if r.departure else "")
                    + ")"
                )
                lines.append("    customer    arrival       wait      start   window")
                for pos, c in enumerate(r.customers):
                    lines.append(
                        f"    {self.data.label(c):>8} {r.arrival[pos]:>10.2f} {r.waiting[pos]:>10.2f} "
                        f"{r.service_start[pos]:>10.2f}   [{self.data.ready[c]:g}, {self.data.due[c]:g}]"
                    )
            if ev.reasons:
                lines.append("infeasible: " + "; ".join(ev.reasons))
        return "\n".join(lines)
