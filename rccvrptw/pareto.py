r"""Pareto fronts of two objective terms: :func:`pareto`.

Two methods, chosen by the solver that runs them:

**The ε-constraint method, exact** (``bp``, ``milp``, ``enumerate``). With ``points=None``
(the whole front) it walks from ``A``, the least ``f1``: each step minimises ``f1`` subject to
the limit ``f2 ≤ L`` (``Objective.limits``), ``L`` a step (``resolution``
times ``A``'s ``f2``) below the last point's ``f2``, until no plan meets the limit. A point
minimises ``f1`` among the plans of no more ``f2``; a plan of equal ``f1`` and less ``f2`` is
what the next step finds, and dominated points are dropped, so the walk finds every
non-dominated point at least a step apart in ``f2`` — with one solve per point. A point is
*proven* when its solve proved optimality and the solve after it ended. ``within`` stops the
walk where ``f1`` leaves a window above its optimum. With ``points=N`` both ends are
lexicographic optima (``A``: least ``f1``, then least ``f2`` at that ``f1``; ``B`` the other way
round) and ``N − 2`` evenly spaced limits between them each give the point just below
(minimise ``f1``, then ``f2`` at that ``f1``); a point is proven when both its solves were.

**Weighted sums, approximate** (``hgs``, the only choice beyond the exact methods' size). The
plans of ``(1 − w) f1/s1 + w f2/s2`` for ``points`` evenly spaced ``w`` (the ends included;
``s1, s2`` the ranges found by the ends), non-dominated ones kept, each flagged unproven.
Weighted sums find only the convex hull's points of a front.

A robustness axis (``objectives=("latency", "epsilon")``) is the price of robustness: the
latency optimum for each box deviation in ``values``; a point is dominated by one of larger
ε and no higher latency.

References
----------
Haimes, Y. Y., Lasdon, L. S. & Wismer, D. A. (1971). On a bicriterion formulation of the
problems of integrated system identification and system optimization (the ε-constraint
method). Mavrotas, G. (2009). Effective implementation of the ε-constraint method in
multi-objective mathematical programming problems (lexicographic ends, non-dominated points).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution
from rccvrptw.objective import LIMIT_RTOL, TERMS, Objective
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result
from rccvrptw.solve import AUTO_EXACT_LIMIT, choose_method, solve

__all__ = ["ROBUSTNESS", "Front", "FrontPoint", "pareto"]

#: The robustness axis: a box deviation ε on every arc (the price of robustness).
ROBUSTNESS = ("epsilon",)

#: Methods that prove optimality: the ε-constraint method runs on them.
_EXACT = ("bp", "milp", "enumerate")


@dataclass(frozen=True)
class FrontPoint:
    """One plan of a front: its two objective values, every term, and how sure it is.

    Attributes
    ----------
    values
        ``{f1: …, f2: …}``.
    terms
        Every term of the plan (:attr:`rccvrptw.evaluate.Evaluation.terms`).
    proven
        Every solve behind it proved optimality (the point is Pareto-optimal).
    result
        The last solve's result (its plan, evaluation and status).
    runtime_s
        Seconds of the solves behind it.
    """

    values: dict[str, float]
    terms: dict[str, float]
    proven: bool
    result: Result
    runtime_s: float

    @property
    def solution(self) -> Solution:
        """The point's plan."""
        assert self.result.solution is not None
        return self.result.solution


@dataclass(frozen=True)
class Front:
    """A front: its non-dominated points sorted by the first objective, and how it was found.

    ``complete`` is false when the time limit stopped the walk before it reached the far end.
    """

    objectives: tuple[str, str]
    points: tuple[FrontPoint, ...]
    method: str
    exact: bool
    complete: bool
    runtime_s: float
    messages: tuple[str, ...] = field(default=())

    def to_frame(self) -> pd.DataFrame:
        """One row per point: both objectives, every term, ``proven``, status, time and the plan's routes (JSON)."""
        f1, f2 = self.objectives
        rows = []
        for k, p in enumerate(self.points):
            res = p.result
            row: dict[str, object] = {"point": k, f1: p.values[f1], f2: p.values[f2]}
            row.update({f"term_{t}": p.terms[t] for t in TERMS})
            row.update(
                proven=p.proven,
                status=res.status,
                method=res.method,
                runtime_s=round(p.runtime_s, 3),
                routes=json.dumps(res.solution.to_labels(res.data) if res.solution is not None else []),
            )
            rows.append(row)
        return pd.DataFrame(rows)


def pareto(
    data: ProblemData,
    objectives: Sequence[str] = ("latency", "idle"),
    *,
    points: int | None = None,
    values: Sequence[float] | None = None,
    method: str = "auto",
    time_limit: float | None = None,
    resolution: float = 1e-3,
    within: float | None = None,
    on_point: Callable[[Front], None] | None = None,
) -> Front:
    """The front of two objective terms of ``data`` (both minimised).

    Parameters
    ----------
    data
        The instance: its fleet, windows, uncertainty set and priorities. Its objective's
        weights are replaced by the two objectives; its limits, if any, stay.
    objectives
        Two of :data:`rccvrptw.objective.TERMS`, or ``("latency", "epsilon")`` for the price
        of robustness.
    points
        Exact methods: ``None`` (default) for every non-dominated point, or ``N ≥ 2`` points
        (the ends and ``N − 2`` limits between). Weighted sums: the number of weights (default 11).
    values
        The ε values of a robustness front (required there, refused otherwise).
    method
        ``"auto"``: the exact method :func:`rccvrptw.solve.choose_method` picks, or HGS beyond the
        exact methods' size; or ``"bp"``, ``"milp"``, ``"enumerate"``, ``"hgs"``.
    time_limit
        Seconds for the whole front (``None``: none; required for HGS). Each solve gets what
        is left; when it runs out the front so far is returned with ``complete=False``.
    resolution
        Exact fronts with ``points=None``: the step of the walk, as a fraction of ``f2`` at the
        first end (points closer than that in ``f2`` are not told apart).
    within
        Exact fronts: only the points whose ``f1`` is at most ``(1 + within)`` times its
        optimum (``0.05``: 5 % above it), walked from ``A`` without solving for ``B`` — the
        part of the front an operator weighs, and much quicker when ``f2`` alone is hard to
        minimise (idle time is). ``complete`` then means the window was covered.
    on_point
        Called with the front so far after each new point (e.g. to save it as it grows).

    Returns
    -------
    Front
        Non-dominated points sorted by ``f1``, each with its plan.

    Raises
    ------
    InputError
        For an unknown or repeated objective, a bad ``points``/``values``/``resolution``, a
        method that cannot run the front, or delayed departures (a limit excludes them).
    """
    pair = _check_objectives(objectives)
    _check_options(data, pair, points, values, method, time_limit, resolution)
    if within is not None and not (isinstance(within, int | float) and math.isfinite(within) and within > 0):
        raise InputError(f"within: expected a positive fraction such as 0.05, got {within!r}")
    if within is not None and (points is not None or pair[1] in ROBUSTNESS):
        raise InputError("within: walks the exact front point by point; it cannot be combined with points or values")
    clock = _Clock(time_limit)
    if pair[1] in ROBUSTNESS:
        assert values is not None
        return _robustness_front(data, pair, values, method, clock, on_point)
    chosen = _method_for(data, method)
    if chosen in _EXACT:
        return _EpsilonConstraint(data, pair, chosen, clock, on_point).run(points, resolution, within)
    return _weighted_sums(data, pair, chosen, clock, 11 if points is None else points, on_point)


# ---------------------------------------------------------------------- checks


def _check_objectives(objectives: Sequence[str]) -> tuple[str, str]:
    if isinstance(objectives, str) or len(objectives) != 2:
        raise InputError(f"objectives: expected two terms such as ('latency', 'idle'), got {objectives!r}")
    f1, f2 = objectives
    known = (*TERMS, *ROBUSTNESS)
    for name in (f1, f2):
        if name not in known:
            raise InputError(f"objectives: unknown {name!r}; known: {', '.join(known)}")
    if f1 == f2:
        raise InputError(f"objectives: two different terms needed, got {f1!r} twice")
    if f1 in ROBUSTNESS:
        raise InputError(f"objectives: put the robustness axis second, e.g. ('latency', {f1!r})")
    return f1, f2


def _check_options(
    data: ProblemData,
    pair: tuple[str, str],
    points: int | None,
    values: Sequence[float] | None,
    method: str,
    time_limit: float | None,
    resolution: float,
) -> None:
    if not isinstance(data, ProblemData):
        raise InputError(f"pareto: expected ProblemData, got {type(data).__name__}")
    if points is not None and (isinstance(points, bool) or not isinstance(points, int) or points < 2):
        raise InputError(f"points: expected an integer >= 2 (or None for the whole front), got {points!r}")
    if time_limit is not None and not (isinstance(time_limit, int | float) and time_limit > 0):
        raise InputError(f"time_limit: must be a positive number of seconds, got {time_limit!r}")
    if not (isinstance(resolution, int | float) and 0 < resolution < 1):
        raise InputError(f"resolution: expected a fraction in (0, 1), got {resolution!r}")
    if data.objective.delayed_departure:
        raise InputError("pareto: delayed departures cannot be combined with the limits of the ε-constraint method")
    if method not in ("auto", *_EXACT, "hgs"):
        raise InputError(f"method: expected auto, {', '.join(_EXACT)} or hgs for a front, got {method!r}")
    if pair[1] in ROBUSTNESS:
        if values is None or len(values) < 2:
            raise InputError("values: a robustness front needs at least two ε values, e.g. values=[0, 2.5, 5]")
        if any(not (isinstance(v, int | float) and math.isfinite(v) and v >= 0) for v in values):
            raise InputError(f"values: ε values must be finite numbers >= 0, got {list(values)!r}")
        if points is not None:
            raise InputError("points: a robustness front has one point per ε value; give values= instead")
    elif values is not None:
        raise InputError("values: only a robustness front (objectives=('latency', 'epsilon')) takes ε values")
    if method == "hgs" and time_limit is None:
        raise InputError("time_limit: a front by HGS needs a time limit (it never proves a point)")


def _method_for(data: ProblemData, method: str) -> str:
    """The method of the front: ``auto`` is the exact one :func:`choose_method` picks, else HGS."""
    if method != "auto":
        return method
    if data.num_customers > AUTO_EXACT_LIMIT:
        return "hgs"
    chosen, _ = choose_method(data.replace(objective=Objective(idle=1.0, limits={"idle": 0.0})))
    return chosen


class _Clock:
    """What is left of the front's time limit."""

    def __init__(self, limit: float | None) -> None:
        self.limit = limit
        self.t0 = time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def left(self) -> float | None:
        """Seconds left (``None``: no limit); at least a millisecond while any remains."""
        return None if self.limit is None else self.limit - self.elapsed()

    def out(self) -> bool:
        """Whether the limit has run out."""
        left = self.left()
        return left is not None and left <= 0.0


def _weights(f1: str, f2: str, w1: float, w2: float) -> Objective:
    weight = {t: (w1 if t == f1 else w2 if t == f2 else 0.0) for t in TERMS}
    return Objective(weight["latency"], weight["idle"], weight["distance"], weight["duration"])


def _non_dominated(points: list[FrontPoint], pair: tuple[str, str], larger_second: bool = False) -> list[FrontPoint]:
    """The points no other point dominates (``f1`` minimised; ``f2`` minimised, or maximised for robustness)."""
    f1, f2 = pair
    sign = -1.0 if larger_second else 1.0

    def dominates(a: FrontPoint, b: FrontPoint) -> bool:  # values within the limits' slack are equal
        a1, a2, b1, b2 = a.values[f1], sign * a.values[f2], b.values[f1], sign * b.values[f2]
        t1, t2 = _tolerance(b1), _tolerance(b2)
        return a1 <= b1 + t1 and a2 <= b2 + t2 and (a1 < b1 - t1 or a2 < b2 - t2)

    kept = [p for p in points if not any(dominates(q, p) for q in points if q is not p)]
    unique: dict[tuple[float, float], FrontPoint] = {}
    for p in kept:
        unique.setdefault((p.values[f1], p.values[f2]), p)
    return sorted(unique.values(), key=lambda p: (p.values[f1], sign * p.values[f2]))


# ---------------------------------------------------------------------- the ε-constraint method


class _EpsilonConstraint:
    """The exact front: a walk of limits on ``f2`` from ``A``, or a grid between lexicographic ends."""

    def __init__(
        self,
        data: ProblemData,
        pair: tuple[str, str],
        method: str,
        clock: _Clock,
        on_point: Callable[[Front], None] | None,
    ) -> None:
        self.data, self.pair, self.method, self.clock, self.on_point = data, pair, method, clock, on_point
        self.points: list[FrontPoint] = []
        self.messages: list[str] = []

    def run(self, points: int | None, resolution: float, within: float | None) -> Front:
        if points is None:
            return self.walk(resolution, within)
        f1, f2 = self.pair
        a = self.lexicographic(f1, f2, {})
        if not isinstance(a, FrontPoint):
            return self.front(complete=False)
        b = self.lexicographic(f2, f1, {})
        if not isinstance(b, FrontPoint):
            return self.front(complete=False)
        low, high = b.values[f2], a.values[f2]
        if high - low <= _tolerance(high):
            return self.front(complete=True)
        return self.front(complete=self.grid([float(v) for v in np.linspace(low, high, points)[1:-1][::-1]]))

    def walk(self, resolution: float, within: float | None) -> Front:
        """Every point, from ``A``: minimise ``f1`` under ``f2 ≤`` the last point's ``f2`` minus a step.

        One solve per point, no second stage: a point ``P`` minimises ``f1`` among plans with
        ``f2 ≤ f2(P)``, and a plan of the same ``f1`` and less ``f2`` (which would dominate it)
        is what the next solve finds; the front keeps the non-dominated ones. So a point is
        proven once its own solve proved optimality *and* the next solve ended (with a plan,
        or proving there is none). The walk ends when no plan meets the next limit.
        """
        f1, f2 = self.pair
        last = self.single({})
        if not isinstance(last, int):
            return self.front(complete=False)
        start = self.points[last]
        window = {} if within is None else {f1: start.values[f1] * (1.0 + within) + _tolerance(start.values[f1])}
        step = resolution * start.values[f2]  # every term is >= 0: the f2 range is at most f2(A)
        while True:
            limit = self.points[last].values[f2] - max(step, 2.0 * _tolerance(self.points[last].values[f2]))
            following = _NO_PLAN if limit < 0.0 else self.single({**window, f2: limit})
            if following is _STOPPED:
                return self.front(complete=False)
            self.settle(last)
            if following is _NO_PLAN:
                return self.front(complete=True)
            assert isinstance(following, int)
            last = following

    def single(self, limits: dict[str, float]) -> int | object:
        """Minimise ``f1`` under ``limits``: the index of the new point (unproven until settled), or a sentinel."""
        f1, f2 = self.pair
        res = self.solve(_weights(f1, f2, 1.0, 0.0), limits, None)
        if not isinstance(res, Result):
            return res
        self.points.append(self.point(res, False, res.runtime_s))
        return len(self.points) - 1

    def settle(self, index: int) -> None:
        """Point ``index`` is proven when its own solve was: the solve after it has ended."""
        point = self.points[index]
        self.points[index] = dataclasses.replace(point, proven=point.result.status == "optimal")
        if self.on_point is not None:
            self.on_point(self.front(complete=False))

    def point(self, res: Result, proven: bool, runtime: float) -> FrontPoint:
        assert res.evaluation is not None
        terms = res.evaluation.terms
        f1, f2 = self.pair
        return FrontPoint({f1: terms[f1], f2: terms[f2]}, terms, proven, res, runtime)

    def grid(self, limits: Sequence[float]) -> bool:
        f1, f2 = self.pair
        return all(isinstance(self.lexicographic(f1, f2, {f2: float(limit)}), FrontPoint) for limit in limits)

    def lexicographic(self, first: str, second: str, limits: dict[str, float]) -> FrontPoint | object:
        """Minimise ``first`` under ``limits``, then ``second`` with ``first`` at its optimum.

        Returns the point, :data:`_NO_PLAN` when no plan meets ``limits`` (proven), or
        :data:`_STOPPED` when the clock or a solver stopped without a plan.
        """
        one = self.solve(_weights(first, second, 1.0, 0.0), limits, None)
        if not isinstance(one, Result):
            return one
        best = one.objective
        assert best is not None and one.solution is not None
        two = self.solve(_weights(first, second, 0.0, 1.0), {**limits, first: best + _tolerance(best)}, one.solution)
        final = two if isinstance(two, Result) else one
        proven = one.status == "optimal" and isinstance(two, Result) and two.status == "optimal"
        runtime = one.runtime_s + (two.runtime_s if isinstance(two, Result) else 0.0)
        point = self.point(final, proven, runtime)
        self.points.append(point)
        if self.on_point is not None:
            self.on_point(self.front(complete=False))
        return point

    def solve(self, weights: Objective, limits: dict[str, float], start: Solution | None) -> Result | object:
        """One solve under the front's clock: its result with a plan, :data:`_NO_PLAN` or :data:`_STOPPED`."""
        if self.clock.out():
            self.messages.append("time limit reached")
            return _STOPPED
        left = self.clock.left()
        objective = weights.limited(**{**self.data.objective.limits, **limits})
        data = self.data.replace(objective=objective)
        if start is not None and self.method != "enumerate":
            res = solve(data, self.method, time_limit=left, warm_start=start)
        else:
            res = solve(data, self.method, time_limit=left)
        if res.solution is not None:
            return res
        if res.status == "infeasible":
            return _NO_PLAN
        self.messages.append(f"{objective.describe()}: {res.status} ({res.message})")
        return _STOPPED

    def front(self, *, complete: bool) -> Front:
        return Front(
            objectives=self.pair,
            points=tuple(_non_dominated(self.points, self.pair)),
            method=self.method,
            exact=True,
            complete=complete,
            runtime_s=self.clock.elapsed(),
            messages=tuple(self.messages),
        )


#: What :meth:`_EpsilonConstraint.lexicographic` returns when no plan meets the limits (proven).
_NO_PLAN = object()
#: ... and when the clock (or a solver's own limit) stopped it without a plan.
_STOPPED = object()


def _tolerance(value: float) -> float:
    """The slack of a limit at ``value`` (the evaluator's :data:`~rccvrptw.objective.LIMIT_RTOL`, tenfold)."""
    return 10.0 * LIMIT_RTOL * max(1.0, abs(value))


# ---------------------------------------------------------------------- weighted sums and robustness


def _weighted_sums(
    data: ProblemData,
    pair: tuple[str, str],
    method: str,
    clock: _Clock,
    points: int,
    on_point: Callable[[Front], None] | None,
) -> Front:
    """HGS on ``points`` weightings of the two terms, scaled by the ends' ranges."""
    f1, f2 = pair
    found: list[FrontPoint] = []
    messages: list[str] = []
    share = None if clock.limit is None else clock.limit / points

    def run(objective: Objective) -> FrontPoint | None:
        if clock.out():
            messages.append("time limit reached")
            return None
        left = clock.left()
        limit = left if share is None or left is None else min(share, left)
        res = solve(data.replace(objective=objective.limited(**data.objective.limits)), method, time_limit=limit)
        if res.evaluation is None or not res.evaluation.feasible:
            messages.append(f"{objective.describe()}: {res.status} ({res.message})")
            return None
        terms = res.evaluation.terms
        point = FrontPoint({f1: terms[f1], f2: terms[f2]}, terms, False, res, res.runtime_s)
        found.append(point)
        if on_point is not None:
            on_point(_front(found, pair, method, clock, False, messages))
        return point

    a, b = run(_weights(f1, f2, 1.0, 0.0)), run(_weights(f1, f2, 0.0, 1.0))
    if a is None or b is None:
        return _front(found, pair, method, clock, False, messages)
    s1 = max(b.values[f1] - a.values[f1], 1e-9)
    s2 = max(a.values[f2] - b.values[f2], 1e-9)
    complete = True
    for w in np.linspace(0.0, 1.0, points)[1:-1]:
        if run(_weights(f1, f2, (1.0 - w) / s1, w / s2)) is None:
            complete = False
            break
    return _front(found, pair, method, clock, complete, messages)


def _front(
    found: list[FrontPoint], pair: tuple[str, str], method: str, clock: _Clock, complete: bool, messages: list[str]
) -> Front:
    return Front(pair, tuple(_non_dominated(found, pair)), method, False, complete, clock.elapsed(), tuple(messages))


def _robustness_front(
    data: ProblemData,
    pair: tuple[str, str],
    values: Sequence[float],
    method: str,
    clock: _Clock,
    on_point: Callable[[Front], None] | None,
) -> Front:
    """The latency optimum for each ε in ``values`` (a box on every arc); robustness is maximised."""
    f1, f2 = pair
    found: list[FrontPoint] = []
    messages: list[str] = []
    complete = True
    base = data.replace(objective=_weights(f1, f1, 1.0, 0.0).limited(**data.objective.limits))
    for eps in sorted(float(v) for v in values):
        if clock.out():
            messages.append("time limit reached")
            complete = False
            break
        left = clock.left()
        variant = base.replace(epsilon=eps, budget=None)
        res = solve(variant, _method_for(variant, method) if method == "auto" else method, time_limit=left)
        if res.evaluation is None or not res.evaluation.feasible:
            messages.append(f"epsilon {eps:g}: {res.status} ({res.message})")
            continue
        terms = res.evaluation.terms
        found.append(FrontPoint({f1: terms[f1], f2: eps}, terms, res.status == "optimal", res, res.runtime_s))
        if on_point is not None:
            on_point(Front(pair, tuple(_non_dominated(found, pair, True)), res.method, True, False, clock.elapsed()))
    chosen = found[0].result.method if found else method
    exact = chosen in _EXACT
    points = tuple(_non_dominated(found, pair, larger_second=True))
    return Front(pair, points, chosen, exact, complete, clock.elapsed(), tuple(messages))
