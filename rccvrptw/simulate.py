"""Monte Carlo execution of a plan under sampled travel times.

:func:`simulate` drives every route of a plan many times with travel times drawn from the
instance's uncertainty set (or resampled from observed traversals). Each vehicle keeps its
sequence and starts every service as early as the window allows,
``start = max(ready, arrival)``, exactly as the evaluator's schedule does; it reports, per
customer and in total, the on-time rate, lateness, the distribution of service starts and of
the total latency, and the idle time spent waiting for windows to open.

The samples are processed as numpy arrays of shape ``(samples, arcs)``; the only Python loop
runs over the positions along a route.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Evaluation, Solution, evaluate
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import TOLERANCE, leg_many
from rccvrptw.uncertainty import Budget

__all__ = ["DISTRIBUTIONS", "SimulationResult", "sample_deviations", "simulate"]

_log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Parametric distributions of the deviation ``z ∈ [−1, 1]`` (travel time ``d̄ + z·ε``).
DISTRIBUTIONS: tuple[str, ...] = ("uniform", "truncnormal", "triangular")

# Samples are processed in chunks of about this many travel times, to bound memory.
_CHUNK_VALUES = 1 << 22


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """What happened to a plan over many sampled executions.

    Attributes
    ----------
    samples
        Number of simulated executions.
    distribution
        ``"uniform"``, ``"truncnormal"``, ``"triangular"``, ``"empirical"`` (observed
        traversals resampled) or ``"given"`` (per-arc samples passed in).
    customers
        One row per visited customer, in route order: ``customer`` (file id), ``route``,
        ``position``, ``ready``, ``due``, ``promised_start`` (the evaluator's worst case),
        ``nominal_start``, ``mean_start``, ``std_start``, one ``start_pXX`` column per
        quantile, ``on_time_rate``, ``mean_lateness``, ``max_lateness``, ``mean_idle_time``.
    per_sample
        One row per execution: ``total_latency``, ``idle_time`` (waiting for windows),
        ``late_customers``, ``total_lateness`` and, with ``return_to_depot``, ``late_returns``.
    summary
        Totals (see :meth:`to_dict`): ``samples``, ``num_customers``, ``num_routes``,
        ``on_time_rate`` (share of customer visits that start by their due time),
        ``all_on_time_rate`` (share of executions without any late customer),
        ``late_customers`` (customers late in at least one execution), ``late_visits``,
        ``mean_latency``, ``std_latency``, ``pXX_latency``, ``max_latency``,
        ``mean_idle_time``, ``mean_lateness``, ``max_lateness``, ``worst_case_latency`` and
        ``nominal_latency`` (from the evaluator), ``worst_case_feasible``, ``promise_kept_rate``.
    """

    samples: int
    distribution: str
    customers: pd.DataFrame = field(repr=False)
    per_sample: pd.DataFrame = field(repr=False)
    summary: dict[str, Any]

    @property
    def on_time_rate(self) -> float:
        """Share of customer visits, over all executions, that start by the due time."""
        return float(self.summary["on_time_rate"])

    @property
    def late_visits(self) -> int:
        """Number of (execution, customer) pairs served after the due time."""
        return int(self.summary["late_visits"])

    @property
    def mean_latency(self) -> float:
        """Mean realised total latency (sum of service starts)."""
        return float(self.summary["mean_latency"])

    def totals(self) -> pd.DataFrame:
        """The summary as a one-row DataFrame."""
        return pd.DataFrame([self.summary])

    def to_dict(self, *, customers: bool = True) -> dict[str, Any]:
        """A JSON-ready dictionary: the summary, plus the per-customer table if asked."""
        out = {k: _plain(v) for k, v in self.summary.items()}
        if customers:
            out["customers"] = [{k: _plain(v) for k, v in row.items()} for row in self.customers.to_dict("records")]
        return out

    def report(self) -> str:
        """A short human-readable summary."""
        s = self.summary
        q = [k for k in s if k.startswith("p") and k.endswith("_latency")]
        lines = [
            f"{s['samples']} samples ({s['distribution']}) of {s['num_customers']} customers "
            f"on {s['num_routes']} routes",
            f"on-time rate: {s['on_time_rate']:.4%} of visits; {s['all_on_time_rate']:.4%} of executions fully "
            f"on time; {s['late_customers']} customer(s) ever late, {s['late_visits']} late visit(s)",
            f"latency: mean {s['mean_latency']:.6g}, std {s['std_latency']:.4g}, "
            + ", ".join(f"{k.split('_')[0]} {s[k]:.6g}" for k in q)
            + f", max {s['max_latency']:.6g}",
            f"promised (worst case) {s['worst_case_latency']:.6g}, nominal {s['nominal_latency']:.6g}",
            f"idle time: mean {s['mean_idle_time']:.6g}; lateness: mean {s['mean_lateness']:.4g}, "
            f"max {s['max_lateness']:.4g}",
        ]
        return "\n".join(lines)


def _plain(v: Any) -> Any:
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating | float):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.bool_):
        return bool(v)
    return v


@dataclass(frozen=True)
class _Plan:
    """Arcs of a plan in position-major order (routes sorted by decreasing length)."""

    routes: tuple[tuple[int, ...], ...]  # sorted by decreasing length
    route_ids: IntArray  # index of each sorted route in the solution
    width: IntArray  # width[k] = routes with a k-th stop
    arc_from: IntArray
    arc_to: IntArray
    arc_route: IntArray  # index into `routes`
    stops: IntArray  # customer of each stop column, position-major
    return_arcs: int  # the last `return_arcs` arcs go back to the depot


def _plan(solution: Solution, return_to_depot: bool) -> _Plan:
    order = sorted(range(solution.num_routes), key=lambda r: (-len(solution.routes[r]), r))
    routes = tuple(solution.routes[r] for r in order)
    length = max(len(r) for r in routes)
    width = np.array([sum(1 for r in routes if len(r) > k) for k in range(length)], dtype=np.int64)
    arc_from: list[int] = []
    arc_to: list[int] = []
    arc_route: list[int] = []
    stops: list[int] = []
    for k in range(length):
        for j in range(int(width[k])):
            route = routes[j]
            arc_from.append(0 if k == 0 else route[k - 1])
            arc_to.append(route[k])
            arc_route.append(j)
            stops.append(route[k])
    if return_to_depot:
        for j, route in enumerate(routes):
            arc_from.append(route[-1])
            arc_to.append(0)
            arc_route.append(j)
    return _Plan(
        routes=routes,
        route_ids=np.array(order, dtype=np.int64),
        width=width,
        arc_from=np.array(arc_from, dtype=np.int64),
        arc_to=np.array(arc_to, dtype=np.int64),
        arc_route=np.array(arc_route, dtype=np.int64),
        stops=np.array(stops, dtype=np.int64),
        return_arcs=len(routes) if return_to_depot else 0,
    )


def sample_deviations(
    rng: np.random.Generator, distribution: str, shape: tuple[int, int], scale: float = 0.5
) -> FloatArray:
    """Deviations ``z ∈ [−1, 1]`` drawn independently, symmetric around 0.

    Parameters
    ----------
    rng
        The generator to draw from.
    distribution
        ``"uniform"``, ``"truncnormal"`` (standard deviation ``scale``, truncated to
        ``[−1, 1]``) or ``"triangular"`` (mode 0).
    shape
        Shape of the result.
    scale
        See ``distribution``.
    """
    if distribution not in DISTRIBUTIONS:
        raise InputError(f"distribution: expected one of {', '.join(DISTRIBUTIONS)}, got {distribution!r}")
    if distribution == "uniform":
        z = rng.random(shape)
        z *= 2.0
        z -= 1.0
        return z
    if distribution == "triangular":
        # The sum of two uniforms on [0, 1], minus 1: the symmetric triangular law with mode 0.
        z = rng.random(shape)
        z += rng.random(shape)
        z -= 1.0
        return z
    # Truncated normal by rejection: with scale 0.5 (bounds at ±2σ) about 95% are accepted,
    # and only the rejected entries are drawn again.
    z = rng.standard_normal(shape)
    z *= scale
    flat = z.reshape(-1)
    bad = np.flatnonzero(np.abs(flat) > 1.0)
    while bad.size:
        flat[bad] = scale * rng.standard_normal(bad.size)
        bad = bad[np.abs(flat[bad]) > 1.0]
    return z


def _scale_to_budget(z: FloatArray, plan: _Plan, gamma: float) -> None:
    """Scale each route's deviations (rows of ``z``, columns = samples) so that ``Σ|z| ≤ Γ``."""
    n_routes = len(plan.routes)
    used = np.zeros((n_routes, z.shape[1]))
    col = 0
    blocks = [*plan.width.tolist(), plan.return_arcs]
    for w in blocks:
        if w:
            used[:w] += np.abs(z[col : col + w])
            col += w
    factor = np.divide(gamma, used, out=np.ones_like(used), where=used > gamma)
    col = 0
    for w in blocks:
        if w:
            z[col : col + w] *= factor[:w]
            col += w


def _empirical_table(observed: pd.DataFrame, data: ProblemData, plan: _Plan) -> list[FloatArray]:
    """Observed times per plan arc (matched by the file's node ids)."""
    missing_cols = [c for c in ("origin", "destination", "travel_time") if c not in observed.columns]
    if missing_cols:
        raise InputError(
            f"distribution: observed traversals need columns origin, destination, travel_time "
            f"(missing: {', '.join(missing_cols)})"
        )
    times = pd.to_numeric(observed["travel_time"], errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan)
    if not np.all(np.isfinite(times)) or np.any(times < 0):
        raise InputError("distribution: observed travel_time values must be finite and non-negative")
    try:
        origin = pd.to_numeric(observed["origin"]).to_numpy(dtype=np.int64)
        destination = pd.to_numeric(observed["destination"]).to_numpy(dtype=np.int64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"distribution: origin and destination must be integer node ids ({exc})") from exc
    order = np.lexsort((destination, origin))
    origin, destination, times = origin[order], destination[order], times[order]
    cuts = np.flatnonzero((np.diff(origin) != 0) | (np.diff(destination) != 0)) + 1
    groups = {
        (int(o[0]), int(d[0])): t
        for o, d, t in zip(np.split(origin, cuts), np.split(destination, cuts), np.split(times, cuts))
    }
    table: list[FloatArray] = []
    for i, j in zip(plan.arc_from.tolist(), plan.arc_to.tolist()):
        key = (data.label(i), data.label(j))
        if key not in groups:
            raise InputError(
                f"distribution: no observed traversal from node {key[0]} to node {key[1]}, an arc of the plan; "
                "observe every arc the plan uses"
            )
        table.append(groups[key])
    return table


def _joint_samples(given: Mapping[tuple[int, int], Any], data: ProblemData, plan: _Plan, samples: int) -> FloatArray:
    """The ``(arcs, samples)`` travel times of the plan's arcs, from per-arc sample vectors."""
    out = np.empty((len(plan.arc_from), samples))
    for a, (i, j) in enumerate(zip(plan.arc_from.tolist(), plan.arc_to.tolist())):
        key = (data.label(i), data.label(j))
        if key not in given:
            raise InputError(
                f"distribution: no samples for the arc from node {key[0]} to node {key[1]}, an arc of the plan"
            )
        try:
            values = np.asarray(given[key], dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"distribution: samples of arc {key} must be numbers ({exc})") from exc
        if values.shape != (samples,):
            raise InputError(
                f"distribution: arc {key} has samples of shape {values.shape}, expected ({samples},): "
                "one travel time per sample"
            )
        if not np.all(np.isfinite(values)) or np.any(values < 0):
            raise InputError(f"distribution: samples of arc {key} must be finite and non-negative")
        out[a] = values
    return out


def _as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed: expected a non-negative integer or a numpy Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


def simulate(
    data: ProblemData,
    solution: Solution | Iterable[Iterable[int]],
    samples: int = 10_000,
    *,
    distribution: str | pd.DataFrame | Mapping[tuple[int, int], Any] = "uniform",
    seed: int | np.random.Generator = 0,
    scale: float = 0.5,
    quantiles: Sequence[float] = (0.05, 0.5, 0.95),
) -> SimulationResult:
    """Execute a plan under sampled travel times and report what customers experience.

    Parameters
    ----------
    data
        The instance; its uncertainty set (``data.uncertainty``) is the set sampled from.
    solution
        The plan: a :class:`~rccvrptw.Solution` or routes of internal customer indices.
        Each route keeps its sequence; services start as early as the window allows.
    samples
        Number of executions (default 10,000).
    distribution
        How each arc's deviation ``z ∈ [−1, 1]`` is drawn (independently per arc and sample),
        the realised time being ``max(0, d̄ + z·ε)``: ``"uniform"`` (default), ``"truncnormal"``
        (normal with standard deviation ``scale`` truncated to ``[−1, 1]``) or
        ``"triangular"`` (mode 0). Under a budget ``Γ`` the deviations of a route whose
        ``Σ|z|`` exceeds ``Γ`` are scaled down to ``Σ|z| = Γ``, so every sample lies in the
        Bertsimas–Sim set. A DataFrame of observed traversals (columns ``origin``,
        ``destination``, ``travel_time``, file node ids) instead resamples each arc's observed
        times (bootstrap), ignoring the uncertainty set. A mapping ``{(origin, destination):
        vector of length samples}`` (file node ids) gives the travel times of every sample
        outright: sample ``s`` uses entry ``s`` of each arc, so several plans can be run on
        exactly the same realisations (common random numbers).
    seed
        Seed or :class:`numpy.random.Generator`; the same seed gives identical results.
    scale
        Standard deviation of ``"truncnormal"`` as a fraction of ``ε`` (default 0.5: bounds
        at ±2σ).
    quantiles
        Quantiles of the service starts and of the total latency to report.

    Returns
    -------
    SimulationResult
        Per-customer table, per-sample table and summary.

    Raises
    ------
    InputError
        Bad ``samples``, ``distribution``, ``scale``, ``quantiles`` or ``seed``; a solution
        with a node that is not a customer or with no customer at all; observed traversals
        missing an arc of the plan.

    Notes
    -----
    The realised service starts are non-decreasing in every travel time, so for samples inside
    the set they never exceed the evaluator's worst case: a plan that is feasible for the set
    has no late customer in any sample.
    """
    samples, qs = _check_options(samples, distribution, scale, quantiles)
    rng = _as_generator(seed)
    evaluation = evaluate(data, solution)
    sol = evaluation.solution
    if sol.num_routes == 0:
        raise InputError("solution: no customer is visited; nothing to simulate")
    away = [v for v, st in enumerate(data.starts) if not st.at_depot and st.onboard]
    if away:
        raise InputError(
            f"simulate: vehicle {away[0]} starts away from the depot with parcels on board; Monte Carlo "
            "simulation drives plans whose trips all leave the depot"
        )
    if not evaluation.feasible:
        _log.debug("simulating a plan that is not feasible for its set: %s", "; ".join(evaluation.reasons[:3]))
    plan = _plan(sol, data.return_to_depot)
    # every trip leaves at its promised time (delayed departures, later trips, later starts)
    departures = np.array([evaluation.routes[int(r)].departure for r in plan.route_ids])
    draw = _travel_sampler(data, plan, distribution, samples, scale, rng)
    ready = data.ready[plan.stops]
    due = data.due[plan.stops]
    # Layout (stops or arcs, samples): every row is contiguous, so each step along the
    # routes works on whole rows.
    start = np.empty((len(plan.stops), samples))
    wait_sum = np.zeros(len(plan.stops))
    idle = np.zeros(samples)
    late_returns = np.zeros(samples, dtype=np.int64) if plan.return_arcs else None
    chunk = max(1, _CHUNK_VALUES // max(len(plan.arc_from), 1))
    for lo in range(0, samples, chunk):
        hi = min(samples, lo + chunk)
        travel = draw(lo, hi)
        back = _execute(data, plan, travel, start[:, lo:hi], wait_sum, idle[lo:hi], departures)
        if late_returns is not None:
            late_returns[lo:hi] = (back > data.due[0] + TOLERANCE).sum(axis=0)
    return _collect(data, evaluation, plan, start, wait_sum, idle, late_returns, ready, due, qs, distribution)


def _check_options(
    samples: int, distribution: object, scale: float, quantiles: Sequence[float]
) -> tuple[int, list[float]]:
    if isinstance(samples, bool) or not isinstance(samples, int | np.integer) or samples < 1:
        raise InputError(f"samples: expected a positive integer, got {samples!r}")
    given = isinstance(distribution, pd.DataFrame | Mapping)
    if not given and not (isinstance(distribution, str) and distribution in DISTRIBUTIONS):
        raise InputError(
            f"distribution: expected one of {', '.join(DISTRIBUTIONS)}, a DataFrame of observed traversals "
            f"or a mapping of per-arc samples, got {distribution!r}"
        )
    if not (isinstance(scale, int | float) and math.isfinite(scale) and scale > 0):
        raise InputError(f"scale: must be a positive number, got {scale!r}")
    qs = [float(q) for q in quantiles]
    if any(not 0 <= q <= 1 for q in qs):
        raise InputError(f"quantiles: each must be in [0, 1], got {list(quantiles)}")
    return int(samples), qs


def _travel_sampler(
    data: ProblemData,
    plan: _Plan,
    distribution: str | pd.DataFrame | Mapping[tuple[int, int], Any],
    samples: int,
    scale: float,
    rng: np.random.Generator,
) -> Callable[[int, int], FloatArray]:
    """``draw(lo, hi)``: realised travel times ``(arcs of the plan, samples lo..hi)``."""
    n_arcs = len(plan.arc_from)
    if isinstance(distribution, Mapping):
        joint = _joint_samples(distribution, data, plan, samples)
        return lambda lo, hi: joint[:, lo:hi]
    if isinstance(distribution, pd.DataFrame):
        table = _empirical_table(distribution, data, plan)

        def resample(lo: int, hi: int) -> FloatArray:
            travel = np.empty((n_arcs, hi - lo))
            for a, obs in enumerate(table):
                travel[a] = obs[rng.integers(0, len(obs), hi - lo)]
            return travel

        return resample
    nominal = data.travel_time[plan.arc_from, plan.arc_to][:, None]
    eps = data.deviation[plan.arc_from, plan.arc_to][:, None]
    gamma = data.uncertainty.gamma if isinstance(data.uncertainty, Budget) else None

    def inside_the_set(lo: int, hi: int) -> FloatArray:
        travel = sample_deviations(rng, str(distribution), (n_arcs, hi - lo), scale)
        if gamma:
            _scale_to_budget(travel, plan, float(gamma))
        travel *= eps
        travel += nominal
        return np.maximum(travel, 0.0, out=travel)

    return inside_the_set


def _execute(
    data: ProblemData,
    plan: _Plan,
    travel: FloatArray,
    start: FloatArray,
    wait_sum: FloatArray,
    idle: FloatArray,
    departures: FloatArray,
) -> FloatArray:
    """Run every route on sampled ``travel`` times: fills ``start``, adds waiting; returns the return times.

    Route ``j`` (in the plan's order) leaves the depot at ``departures[j]``.
    """
    service = data.service_time
    ready = data.ready[plan.stops]
    stop_service = service[plan.stops][:, None]
    size = travel.shape[1]
    leave = np.repeat((departures + float(service[0]))[:, None], size, axis=1)
    wait = np.empty((len(plan.routes), size))
    col = 0
    for w in plan.width.tolist():
        st, ww = leg_many(leave[:w], travel[col : col + w], ready[col : col + w, None], start[col : col + w], wait[:w])
        wait_sum[col : col + w] += ww.sum(axis=1)
        idle += ww.sum(axis=0)
        np.add(st, stop_service[col : col + w], out=leave[:w])
        col += w
    return leave + travel[col:] if plan.return_arcs else leave


def _collect(
    data: ProblemData,
    evaluation: Evaluation,
    plan: _Plan,
    start: FloatArray,
    wait_sum: FloatArray,
    idle: FloatArray,
    late_returns: IntArray | None,
    ready: FloatArray,
    due: FloatArray,
    qs: list[float],
    distribution: str | pd.DataFrame | Mapping[tuple[int, int], Any],
) -> SimulationResult:
    """Statistics of the ``(stops, samples)`` service starts; ``start`` is overwritten."""
    samples = start.shape[1]
    promised = evaluation.service_start[plan.stops]
    stats = _start_statistics(start, due, promised, qs)
    customers = _customer_table(data, evaluation, plan, stats, ready, due, promised, wait_sum / samples, qs)
    per_sample: dict[str, Any] = {
        "total_latency": stats.total_latency,
        "idle_time": idle,
        "late_customers": stats.late_per_sample,
        "total_lateness": stats.lateness_per_sample,
    }
    if late_returns is not None:
        per_sample["late_returns"] = late_returns
    summary = _summary(evaluation, plan, stats, idle, late_returns, qs, _distribution_name(distribution))
    return SimulationResult(
        samples=samples,
        distribution=str(summary["distribution"]),
        customers=pd.DataFrame(customers),
        per_sample=pd.DataFrame(per_sample),
        summary=summary,
    )


@dataclass(frozen=True)
class _StartStatistics:
    """Statistics of the sampled service starts; per-stop arrays are in the plan's position-major order."""

    samples: int
    late_per_customer: IntArray
    late_per_sample: IntArray
    mean_lateness: FloatArray
    max_lateness: FloatArray
    lateness_per_sample: FloatArray
    total_latency: FloatArray
    mean_start: FloatArray
    std_start: FloatArray
    promise_kept: float  # share of (stop, sample) pairs starting no later than promised
    q_start: FloatArray  # (quantiles, stops)


def _start_statistics(start: FloatArray, due: FloatArray, promised: FloatArray, qs: list[float]) -> _StartStatistics:
    """Lateness, latency and start statistics of ``start``, which is overwritten (quantiles last)."""
    n_stops, samples = start.shape
    late = start > (due + TOLERANCE)[:, None]
    late_per_customer = late.sum(axis=1)
    late_per_sample = late.sum(axis=0)
    if late_per_customer.any():
        lateness = start - due[:, None]
        np.maximum(lateness, 0.0, out=lateness)
        mean_lateness = lateness.mean(axis=1)
        max_lateness = lateness.max(axis=1)
        lateness_per_sample = lateness.sum(axis=0)
        del lateness
    else:
        # Within tolerance of the due time everywhere: report the (tiny) excess without a copy.
        max_lateness = np.maximum(start.max(axis=1) - due, 0.0)
        mean_lateness = np.zeros(n_stops)
        lateness_per_sample = np.zeros(samples)
    total_latency = start.sum(axis=0)
    mean_start = start.mean(axis=1)
    std_start = start.std(axis=1)
    promise_kept = float(np.mean(start <= (promised + TOLERANCE)[:, None]))
    # Quantiles last: they partition `start` in place.
    q_start = np.quantile(start, qs, axis=1, overwrite_input=True) if qs else np.empty((0, n_stops))
    return _StartStatistics(
        samples=samples,
        late_per_customer=late_per_customer,
        late_per_sample=late_per_sample,
        mean_lateness=mean_lateness,
        max_lateness=max_lateness,
        lateness_per_sample=lateness_per_sample,
        total_latency=total_latency,
        mean_start=mean_start,
        std_start=std_start,
        promise_kept=promise_kept,
        q_start=q_start,
    )


def _route_positions(plan: _Plan) -> tuple[IntArray, IntArray]:
    """``(position along its route, route index in the solution)`` of each stop, position-major."""
    n_stops = len(plan.stops)
    position = np.empty(n_stops, dtype=np.int64)
    route_col = np.empty(n_stops, dtype=np.int64)
    col = 0
    for k, w in enumerate(plan.width.tolist()):
        position[col : col + w] = k + 1
        route_col[col : col + w] = plan.route_ids[:w]
        col += w
    return position, route_col


def _customer_table(
    data: ProblemData,
    evaluation: Evaluation,
    plan: _Plan,
    stats: _StartStatistics,
    ready: FloatArray,
    due: FloatArray,
    promised: FloatArray,
    mean_idle: FloatArray,
    qs: list[float],
) -> dict[str, Any]:
    """Columns of :attr:`SimulationResult.customers`, customers route by route."""
    position, route_col = _route_positions(plan)
    order = np.lexsort((position, route_col))
    nominal_start = evaluation.nominal_service_start[plan.stops]
    customers: dict[str, Any] = {
        "customer": [data.label(int(c)) for c in plan.stops[order]],
        "route": route_col[order],
        "position": position[order],
        "ready": ready[order],
        "due": due[order],
        "promised_start": promised[order],
        "nominal_start": nominal_start[order],
        "mean_start": stats.mean_start[order],
        "std_start": stats.std_start[order],
    }
    for q, row in zip(qs, stats.q_start):
        customers[_qname("start_p", q)] = row[order]
    customers["on_time_rate"] = 1.0 - stats.late_per_customer[order] / stats.samples
    customers["mean_lateness"] = stats.mean_lateness[order]
    customers["max_lateness"] = stats.max_lateness[order]
    customers["mean_idle_time"] = mean_idle[order]
    return customers


def _distribution_name(distribution: str | pd.DataFrame | Mapping[tuple[int, int], Any]) -> str:
    """``"empirical"`` for observed traversals, ``"given"`` for per-arc samples, else the distribution's name."""
    if isinstance(distribution, pd.DataFrame):
        return "empirical"
    if isinstance(distribution, Mapping):
        return "given"
    return distribution


def _summary(
    evaluation: Evaluation,
    plan: _Plan,
    stats: _StartStatistics,
    idle: FloatArray,
    late_returns: IntArray | None,
    qs: list[float],
    distribution: str,
) -> dict[str, Any]:
    """:attr:`SimulationResult.summary`: on-time rates, latency distribution, idle time, lateness."""
    samples, n_stops = stats.samples, len(plan.stops)
    late_per_customer, late_per_sample, total_latency = (
        stats.late_per_customer,
        stats.late_per_sample,
        stats.total_latency,
    )
    summary: dict[str, Any] = {
        "samples": samples,
        "distribution": distribution,
        "num_customers": n_stops,
        "num_routes": len(plan.routes),
        "on_time_rate": 1.0 - float(late_per_customer.sum()) / (samples * n_stops),
        "all_on_time_rate": float(np.mean(late_per_sample == 0)),
        "late_customers": int(np.count_nonzero(late_per_customer)),
        "late_visits": int(late_per_customer.sum()),
        "mean_late_customers": float(late_per_sample.mean()),
        "mean_latency": float(total_latency.mean()),
        "std_latency": float(total_latency.std()),
    }
    q_total: FloatArray | list[float] = np.quantile(total_latency, qs) if qs else []
    for q, v in zip(qs, q_total):
        summary[_qname("p", q) + "_latency"] = float(v)
    summary["max_latency"] = float(total_latency.max())
    summary["mean_idle_time"] = float(idle.mean())
    summary["mean_lateness"] = float(stats.lateness_per_sample.mean())
    summary["max_lateness"] = float(stats.max_lateness.max())
    summary["worst_case_latency"] = evaluation.total_latency
    summary["nominal_latency"] = evaluation.nominal_total_latency
    summary["worst_case_feasible"] = evaluation.feasible
    summary["promise_kept_rate"] = stats.promise_kept
    if late_returns is not None:
        summary["late_returns"] = int(late_returns.sum())
    return summary


def _qname(prefix: str, q: float) -> str:
    pct = q * 100
    text = f"{pct:g}".replace(".", "_")
    return f"{prefix}{text.zfill(2) if pct < 10 and '_' not in text else text}"
