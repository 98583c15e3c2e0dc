"""Problem data of the robust cumulative CVRP with time windows.

:class:`ProblemData` is immutable and validated once, at construction. Node 0 is the depot,
nodes ``1..n`` are the customers; ``node_ids`` keeps the numbering of the source file so that
solutions can be written back in the user's own ids.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rccvrptw.errors import InputError
from rccvrptw.objective import Objective
from rccvrptw.schedule import TOLERANCE
from rccvrptw.uncertainty import Box, Budget, Nominal, UncertaintySet, from_fields

__all__ = ["ProblemData", "VehicleStart"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def _as_float_vector(
    name: str, value: ArrayLike | float, size: int, *, allow_scalar: bool = True, per: str = "depot + customers"
) -> FloatArray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers, got {value!r}") from exc
    if arr.ndim == 0:
        if not allow_scalar:
            raise InputError(f"{name}: expected a vector of length {size}, got a scalar")
        arr = np.full(size, float(arr))
    if arr.shape != (size,):
        raise InputError(f"{name}: expected a vector of length {size} ({per}), got shape {arr.shape}")
    return arr


def _check_finite_nonnegative(name: str, arr: FloatArray, labels: IntArray, what: str = "node") -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.argwhere(bad)[0]
        raise InputError(f"{name}: {_describe(idx, labels, what)} is {arr[tuple(idx)]} (must be a finite number)")
    neg = arr < 0
    if neg.any():
        idx = np.argwhere(neg)[0]
        raise InputError(f"{name}: {_describe(idx, labels, what)} is {arr[tuple(idx)]:g} (must be non-negative)")


def _describe(idx: NDArray[Any], labels: IntArray, what: str) -> str:
    if len(idx) == 2:
        return f"entry from node {labels[idx[0]]} to node {labels[idx[1]]}"
    i = int(idx[0])
    if what == "vehicle":
        return f"vehicle {i}"
    return "depot" if i == 0 and what == "node" else f"{_node_name(i, labels)}"


def _node_name(i: int, labels: IntArray) -> str:
    return "depot" if i == 0 else f"customer {labels[i]}"


@dataclass(frozen=True, eq=False, init=False)
class VehicleStart:
    """Where, when and with what a vehicle begins its shift (default: at the depot at time 0, empty).

    This is the state a re-plan starts from, and lets an operator plan a second wave.

    Parameters
    ----------
    time
        When the vehicle is ready to leave its position (finite, ``>= 0``).
    travel_time
        ``None`` (default): the vehicle is at the depot. Otherwise it stands at a free position
        (e.g. a customer just served, now left out of the instance), given by its nominal
        travel times to every node of the instance (a vector of length ``n+1``, depot first).
    deviation
        ``ε`` of the legs from that free position (same shape). By default: zero on a nominal
        instance, the instance's ε when it is the same on every arc; it must be given when the
        instance's ε differs by arc.
    onboard
        Customers (internal indices ``1..n``) whose parcels are already on board. The vehicle
        serves all of them on its first trip; away from the depot, its first trip serves only
        them (it cannot load before it is back).

    Notes
    -----
    A vehicle away from the depot with nothing on board first drives back (its worst-case
    time ``time + travel_time[0] + deviation[0]``) and reloads before its first trip; that
    drive is not part of the objective.
    """

    time: float
    travel_time: FloatArray | None
    deviation: FloatArray | None
    onboard: tuple[int, ...]

    def __init__(
        self,
        time: float = 0.0,
        travel_time: ArrayLike | None = None,
        deviation: ArrayLike | None = None,
        onboard: Sequence[int] = (),
    ) -> None:
        set_ = object.__setattr__
        set_(self, "time", time)
        set_(self, "travel_time", travel_time)
        set_(self, "deviation", deviation)
        set_(self, "onboard", onboard)
        self._validate()

    def _validate(self) -> None:
        t = self.time
        if isinstance(t, bool) or not isinstance(t, int | float | np.floating | np.integer):
            raise InputError(f"start: time must be a number, got {t!r}")
        if not (math.isfinite(float(t)) and t >= 0):
            raise InputError(f"start: time must be a finite number >= 0, got {t!r}")
        object.__setattr__(self, "time", float(t))
        try:
            onboard = tuple(int(c) for c in self.onboard)
        except (TypeError, ValueError) as exc:
            raise InputError(f"start: onboard must be customer indices, got {self.onboard!r}") from exc
        if len(set(onboard)) != len(onboard):
            raise InputError(f"start: onboard lists a customer twice: {list(onboard)}")
        object.__setattr__(self, "onboard", onboard)
        if self.travel_time is None and self.deviation is not None:
            raise InputError("start: a deviation row needs the travel_time row of a free position")
        for name in ("travel_time", "deviation"):
            row = getattr(self, name)
            if row is not None:
                try:
                    arr = np.array(row, dtype=np.float64)
                except (TypeError, ValueError) as exc:
                    raise InputError(f"start: {name} must be numbers, got {row!r}") from exc
                if arr.ndim != 1 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
                    raise InputError(f"start: {name} must be a vector of finite numbers >= 0 (one per node)")
                object.__setattr__(self, name, _readonly(arr))

    @property
    def at_depot(self) -> bool:
        """Whether the vehicle starts at the depot."""
        return self.travel_time is None

    @property
    def is_default(self) -> bool:
        """At the depot at time 0 with nothing on board (today's problem)."""
        return self.at_depot and self.time == 0.0 and not self.onboard

    def key(self) -> tuple[object, ...]:
        """A hashable summary (equal keys: interchangeable starts)."""
        rows = tuple(None if r is None else r.tobytes() for r in (self.travel_time, self.deviation))
        return (self.time, *rows, self.onboard)


def _resize_per_vehicle(fields: dict[str, Any], changes: dict[str, Any]) -> None:
    """For ``replace(vehicles=K)``: per-vehicle fields that are the same for all vehicles become scalars."""
    for name in ("reload_time", "shift_end"):
        if name not in changes:
            values = np.asarray(fields[name], dtype=np.float64)
            if values.size and not np.all(values == values.flat[0]):
                raise InputError(f"vehicles: resizing a fleet with per-vehicle {name} needs explicit values")
            fields[name] = float(values.flat[0])
    if "starts" not in changes:
        if not all(st.is_default for st in fields["starts"]):
            raise InputError("vehicles: resizing a fleet whose vehicles start mid-shift needs explicit starts")
        fields["starts"] = None


@dataclass(frozen=True, eq=False, init=False)
class ProblemData:
    """An instance of the (robust) cumulative capacitated VRP with time windows.

    Parameters
    ----------
    travel_time
        Nominal travel times ``d̄[i, j]``, an ``(n+1, n+1)`` non-negative matrix (row = from),
        node 0 the depot. Asymmetric matrices are allowed; the diagonal is ignored.
    ready, due
        Time windows ``[r_i, u_i]``, vectors of length ``n+1``. Service at customer ``i`` may
        start no earlier than ``ready[i]`` and no later than ``due[i]``. ``due[0]`` is the
        depot's horizon, used only when ``return_to_depot`` is set.
    capacity
        One capacity per vehicle (heterogeneous fleets allowed), or a scalar together with
        ``vehicles``.
    service_time
        Service time ``srv[i]``, added when leaving ``i``; a vector of length ``n+1`` or a
        scalar for every customer (the depot's is then 0). Default 0, e.g. when it is already
        folded into the travel-time rows.
    demand
        Demand ``q_i`` per node (default 1 parcel per customer; the depot's entry is ignored).
    vehicles
        Number of vehicles when ``capacity`` is a scalar.
    uncertainty
        The travel-time uncertainty set: :class:`~rccvrptw.Nominal` (default),
        :class:`~rccvrptw.Box` or :class:`~rccvrptw.Budget`, with a scalar, per-arc or relative
        deviation. It is resolved once against this instance (``deviation``).
    epsilon, budget
        Shorthand for ``uncertainty``: a box deviation ``ε`` (scalar or ``(n+1, n+1)``
        matrix) and, optionally, a budget ``Γ`` (at most ``Γ`` arcs of a route deviate;
        ``None`` is the box). Give either these or ``uncertainty``.
    return_to_depot
        If true, every route must be back at the depot by ``due[0]``; by default (as in the
        seed paper) the return trip is free and unconstrained.
    name
        Instance name, for reports.
    node_ids
        Labels of the nodes in the source file (default ``0..n``). Solutions are read and
        written with these labels.
    coordinates
        Optional ``(n+1, 2)`` coordinates, kept for plotting.
    objective
        What a plan is scored on: an :class:`~rccvrptw.objective.Objective` (default
        ``Objective()``, latency alone, as in the seed paper).
    priority
        Weight of each node's service start in the latency term (scalar or one per node,
        finite and >= 0; default 1; the depot's is ignored).
    max_trips
        Trips a vehicle may make within its shift, reloading at the depot between them
        (default 1, the seed's problem). Trip ``t+1`` leaves the depot at the worst-case
        return of trip ``t`` plus the vehicle's ``reload_time``; capacity applies per trip.
    reload_time
        Time to reload at the depot between trips (scalar or one per vehicle, finite, >= 0).
    shift_end
        Per vehicle (scalar or one per vehicle, default ``inf``): every return to the depot
        that is followed by another trip, and with ``return_to_depot`` the last one, must be by
        ``min(due[0], shift_end)``.
    starts
        One :class:`VehicleStart` per vehicle (default: all at the depot at time 0, empty).

    Notes
    -----
    Use :meth:`from_coordinates` to build an instance from points and :meth:`replace` to
    derive variants (another fleet, another ``epsilon``...): the variant is validated again.
    """

    travel_time: FloatArray
    ready: FloatArray
    due: FloatArray
    capacity: FloatArray
    service_time: FloatArray
    demand: FloatArray
    uncertainty: UncertaintySet
    return_to_depot: bool
    name: str
    node_ids: IntArray
    coordinates: FloatArray | None
    objective: Objective
    priority: FloatArray
    max_trips: int
    reload_time: FloatArray
    shift_end: FloatArray
    starts: tuple[VehicleStart, ...]
    _deviation: FloatArray = dataclasses.field(repr=False)
    _worst: FloatArray = dataclasses.field(repr=False)

    def __init__(
        self,
        travel_time: ArrayLike,
        ready: ArrayLike,
        due: ArrayLike,
        capacity: ArrayLike | float,
        service_time: ArrayLike | float = 0.0,
        demand: ArrayLike | float = 1.0,
        epsilon: ArrayLike | float | None = None,
        budget: int | None = None,
        return_to_depot: bool = False,
        name: str = "instance",
        node_ids: ArrayLike | None = None,
        coordinates: ArrayLike | None = None,
        vehicles: int | None = None,
        uncertainty: UncertaintySet | None = None,
        objective: Objective | None = None,
        priority: ArrayLike | float = 1.0,
        max_trips: int = 1,
        reload_time: ArrayLike | float = 0.0,
        shift_end: ArrayLike | float = math.inf,
        starts: Sequence[VehicleStart] | None = None,
    ) -> None:
        if uncertainty is not None and (epsilon is not None or budget is not None):
            raise InputError("uncertainty: give either an uncertainty set or epsilon/budget, not both")
        if uncertainty is None:
            uncertainty = from_fields(0.0 if epsilon is None else epsilon, budget)
        elif not isinstance(uncertainty, Nominal | Box | Budget):
            raise InputError(
                f"uncertainty: expected Nominal(), Box(...) or Budget(...), got {type(uncertainty).__name__}"
            )
        raw = dict(
            travel_time=travel_time,
            ready=ready,
            due=due,
            capacity=capacity,
            service_time=service_time,
            demand=demand,
            uncertainty=uncertainty,
            return_to_depot=return_to_depot,
            name=name,
            node_ids=node_ids,
            coordinates=coordinates,
            objective=Objective() if objective is None else objective,
            priority=priority,
            max_trips=max_trips,
            reload_time=reload_time,
            shift_end=shift_end,
            starts=starts,
        )
        if not isinstance(raw["objective"], Objective):
            raise InputError(f"objective: expected an Objective(...), got {type(objective).__name__}")
        for key, value in raw.items():
            object.__setattr__(self, key, value)
        self._validate(vehicles)

    def _validate(self, vehicles: int | None) -> None:
        try:
            d = np.asarray(self.travel_time, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"travel_time: expected a square matrix of numbers ({exc})") from exc
        if d.ndim != 2 or d.shape[0] != d.shape[1]:
            raise InputError(f"travel_time: expected a square (n+1) x (n+1) matrix, got shape {d.shape}")
        size = d.shape[0]
        if size < 2:
            raise InputError("travel_time: the instance needs a depot and at least one customer")
        ids = np.arange(size, dtype=np.int64) if self.node_ids is None else np.asarray(self.node_ids)
        if ids.shape != (size,):
            raise InputError(f"node_ids: expected {size} labels (depot + customers), got shape {ids.shape}")
        if not np.issubdtype(ids.dtype, np.integer):
            raise InputError("node_ids: labels must be integers")
        ids = ids.astype(np.int64)
        if len(set(ids.tolist())) != size:
            raise InputError("node_ids: labels must be distinct")
        _check_finite_nonnegative("travel_time", d, ids)

        ready = _as_float_vector("ready", self.ready, size, allow_scalar=False)
        due = _as_float_vector("due", self.due, size, allow_scalar=False)
        service = _as_float_vector("service_time", self.service_time, size)
        if np.ndim(self.service_time) == 0:
            service[0] = 0.0  # a scalar service time is the customers'; the depot's stays 0
        demand = _as_float_vector("demand", self.demand, size)
        demand[0] = 0.0
        priority = _as_float_vector("priority", self.priority, size)
        priority[0] = 0.0
        checked = (
            ("ready", ready),
            ("due", due),
            ("service_time", service),
            ("demand", demand),
            ("priority", priority),
        )
        for name, arr in checked:
            _check_finite_nonnegative(name, arr, ids)
        for i in range(size):
            if ready[i] > due[i]:
                raise InputError(
                    f"{_node_name(i, ids)}: ready time {ready[i]:g} is after due time {due[i]:g}; "
                    "a time window needs ready <= due"
                )

        if self.capacity is None:
            raise InputError("capacity: missing; give one capacity per vehicle or a scalar with vehicles=K")
        try:
            cap = np.array(self.capacity, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"capacity: expected numbers, got {self.capacity!r}") from exc
        if cap.ndim == 0:
            if vehicles is None:
                raise InputError("vehicles: a scalar capacity needs the number of vehicles (vehicles=K)")
            if isinstance(vehicles, bool) or int(vehicles) != vehicles or vehicles < 1:
                raise InputError(f"vehicles: need at least one vehicle, got {vehicles!r}")
            cap = np.full(int(vehicles), float(cap))
        elif vehicles is not None and int(vehicles) != cap.shape[0]:
            raise InputError(f"vehicles={vehicles} but {cap.shape[0]} capacities were given")
        if cap.ndim != 1 or cap.shape[0] < 1:
            raise InputError(f"capacity: need at least one vehicle, got {cap.shape[0] if cap.ndim == 1 else cap.shape}")
        if not np.all(np.isfinite(cap)) or np.any(cap <= 0):
            k = int(np.argmax(~np.isfinite(cap) | (cap <= 0)))
            raise InputError(f"capacity: vehicle {k} has capacity {cap[k]:g} (must be a positive finite number)")
        max_cap = float(cap.max())
        over = np.flatnonzero(demand > max_cap + TOLERANCE)
        if over.size:
            i = int(over[0])
            raise InputError(
                f"customer {ids[i]}: demand {demand[i]:g} exceeds every vehicle capacity (largest {max_cap:g})"
            )

        coords = self.coordinates
        if coords is not None:
            coords = np.asarray(coords, dtype=np.float64)
            if coords.shape != (size, 2):
                raise InputError(f"coordinates: expected shape ({size}, 2), got {coords.shape}")
            coords = _readonly(coords)

        d = d.copy()
        np.fill_diagonal(d, 0.0)
        set_ = object.__setattr__
        set_(self, "travel_time", _readonly(d))
        set_(self, "node_ids", _readonly(ids))
        set_(self, "name", str(self.name))
        eps = np.array(self.uncertainty.deviation(self), dtype=np.float64)
        _check_finite_nonnegative("epsilon", eps, ids)
        np.fill_diagonal(eps, 0.0)
        if isinstance(self.uncertainty, Budget) and self.uncertainty.gamma == 0:
            eps[:] = 0.0
        worst = d + eps
        np.fill_diagonal(worst, 0.0)
        set_(self, "_deviation", _readonly(eps))
        set_(self, "_worst", _readonly(worst))
        set_(self, "ready", _readonly(ready))
        set_(self, "due", _readonly(due))
        set_(self, "service_time", _readonly(service))
        set_(self, "demand", _readonly(demand))
        set_(self, "priority", _readonly(priority))
        set_(self, "capacity", _readonly(cap))
        set_(self, "return_to_depot", bool(self.return_to_depot))
        set_(self, "coordinates", coords)
        self._validate_fleet_plan(size, ids)

    def _validate_fleet_plan(self, size: int, ids: IntArray) -> None:
        """Trips, reload times, shift ends and vehicle starts (after the rest is validated)."""
        k = self.num_vehicles
        trips = self.max_trips
        if isinstance(trips, bool) or not isinstance(trips, int | np.integer) or trips < 1:
            raise InputError(f"max_trips: a vehicle makes at least one trip; got {trips!r} (give an integer >= 1)")
        set_ = object.__setattr__
        set_(self, "max_trips", int(trips))
        reload = _as_float_vector("reload_time", self.reload_time, k, per="one per vehicle")
        vehicles = np.arange(k, dtype=np.int64)
        _check_finite_nonnegative("reload_time", reload, vehicles, what="vehicle")
        shift = _as_float_vector("shift_end", self.shift_end, k, per="one per vehicle")
        if np.any(np.isnan(shift)) or np.any(shift < 0):
            v = int(np.argmax(np.isnan(shift) | (shift < 0)))
            raise InputError(f"shift_end: vehicle {v} has {shift[v]} (must be a time >= 0, or inf)")
        set_(self, "reload_time", _readonly(reload))
        set_(self, "shift_end", _readonly(shift))
        set_(self, "starts", self._checked_starts(size, ids))
        if self.objective.delayed_departure and not self.is_single_wave:
            raise InputError(
                "objective: delayed departures need every vehicle at the depot at time 0 with one trip "
                "(max_trips=1, default starts)"
            )

    def _checked_starts(self, size: int, ids: IntArray) -> tuple[VehicleStart, ...]:
        k = self.num_vehicles
        given = self.starts
        if given is None:
            return tuple(VehicleStart() for _ in range(k))
        starts = tuple(given)
        if len(starts) != k:
            raise InputError(f"starts: expected one VehicleStart per vehicle ({k}), got {len(starts)}")
        out = []
        owner: dict[int, int] = {}
        off = self._deviation[~np.eye(size, dtype=bool)]
        constant = float(off[0]) if off.size and np.all(off == off[0]) else None
        for v, st in enumerate(starts):
            if not isinstance(st, VehicleStart):
                raise InputError(f"starts: vehicle {v}: expected a VehicleStart, got {type(st).__name__}")
            for c in st.onboard:
                if not 1 <= c < size:
                    raise InputError(f"starts: vehicle {v}: onboard {c} is not a customer index (valid: 1..{size - 1})")
                if c in owner:
                    raise InputError(
                        f"starts: customer {ids[c]} is on board vehicles {owner[c]} and {v}; a parcel is on one vehicle"
                    )
                owner[c] = v
            load = float(self.demand[list(st.onboard)].sum())
            if load > float(self.capacity[v]) + TOLERANCE:
                raise InputError(
                    f"starts: vehicle {v} has {load:g} on board, above its capacity {float(self.capacity[v]):g}"
                )
            if st.travel_time is not None:
                if st.travel_time.shape != (size,):
                    raise InputError(
                        f"starts: vehicle {v}: travel_time needs one entry per node ({size}), "
                        f"got shape {st.travel_time.shape}"
                    )
                if st.deviation is None:
                    if constant is None:
                        raise InputError(
                            f"starts: vehicle {v} stands at a free position and the instance's ε differs by arc: "
                            "give the deviation of its legs (VehicleStart(deviation=...))"
                        )
                    dev = np.full(size, constant)
                    dev[0] = constant
                    st = VehicleStart(st.time, st.travel_time, dev, st.onboard)
                elif st.deviation.shape != (size,):
                    raise InputError(
                        f"starts: vehicle {v}: deviation needs one entry per node ({size}), "
                        f"got shape {st.deviation.shape}"
                    )
                if self.is_nominal:  # a zero budget or a zero box: no leg deviates
                    st = VehicleStart(st.time, st.travel_time, np.zeros(size), st.onboard)
            out.append(st)
        return tuple(out)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_coordinates(
        cls,
        coordinates: ArrayLike,
        ready: ArrayLike,
        due: ArrayLike,
        capacity: ArrayLike | float,
        *,
        speed: float = 1.0,
        decimals: int | None = None,
        **kwargs: Any,
    ) -> ProblemData:
        """Build an instance whose travel times are Euclidean distances divided by ``speed``.

        Parameters
        ----------
        coordinates
            ``(n+1, 2)`` points, depot first.
        speed
            Travel speed (distance units per time unit), must be positive.
        decimals
            Round travel times to this many decimals; ``None`` (default) keeps them unrounded.
        **kwargs
            Any other :class:`ProblemData` field (``service_time``, ``demand``, ``vehicles``...).
        """
        pts = np.asarray(coordinates, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise InputError(f"coordinates: expected shape (n+1, 2), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise InputError("coordinates: all coordinates must be finite numbers")
        if not (math.isfinite(speed) and speed > 0):
            raise InputError(f"speed: must be a positive number, got {speed!r}")
        diff = pts[:, None, :] - pts[None, :, :]
        d = np.sqrt((diff**2).sum(axis=2)) / speed
        if decimals is not None:
            d = np.round(d, decimals)
        return cls(travel_time=d, ready=ready, due=due, capacity=capacity, coordinates=pts, **kwargs)

    def replace(self, **changes: Any) -> ProblemData:
        """Return a copy with some fields changed; the copy is validated again.

        ``vehicles=K`` together with a scalar ``capacity`` (or alone, reusing the largest
        current capacity when the fleet is homogeneous) resizes the fleet. ``epsilon`` and
        ``budget`` are shorthand for a new ``uncertainty`` (the one not given is kept).
        """
        vehicles = changes.pop("vehicles", None)
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if not f.name.startswith("_")}
        if "epsilon" in changes or "budget" in changes:
            if "uncertainty" in changes:
                raise InputError("replace: give either uncertainty or epsilon/budget, not both")
            eps = changes.pop("epsilon", self.deviation)
            # A nominal instance given an ε becomes a box unless a budget is given too.
            budget = changes.pop("budget", None if isinstance(self.uncertainty, Nominal) else self.budget)
            changes["uncertainty"] = from_fields(eps, budget)
        unknown = set(changes) - set(fields)
        if unknown:
            raise InputError(
                f"replace: unknown field(s) {sorted(unknown)}; known: {sorted([*fields, 'epsilon', 'budget'])}"
            )
        fields.update(changes)
        if vehicles is not None:
            _resize_per_vehicle(fields, changes)
        if vehicles is not None and np.ndim(fields["capacity"]) != 0:
            caps = np.asarray(fields["capacity"], dtype=np.float64)
            if caps.size and np.all(caps == caps[0]):
                fields["capacity"] = float(caps[0])
            else:
                raise InputError("vehicles: resizing a heterogeneous fleet needs explicit capacities")
        return ProblemData(**fields, vehicles=vehicles)

    def subset(self, customers: Sequence[int], *, starts: Sequence[VehicleStart] | None = None) -> ProblemData:
        """The instance restricted to ``customers`` (internal indices), e.g. those not served yet.

        Node labels, windows, demands, priorities and the resolved ``ε`` of the kept nodes are
        kept; so are the fleet and its per-vehicle data. ``starts`` are given in the *new*
        instance's indices (the default keeps the current starts, re-indexed; a parcel on
        board for a customer left out is an error).
        """
        keep = [int(c) for c in customers]
        n = self.num_customers
        if any(not 1 <= c <= n for c in keep) or len(set(keep)) != len(keep):
            raise InputError(f"subset: expected distinct customer indices in 1..{n}, got {list(customers)}")
        nodes = [0, *keep]
        where = {old: new for new, old in enumerate(nodes)}
        if starts is None:
            moved = []
            for v, st in enumerate(self.starts):
                lost = [self.label(c) for c in st.onboard if c not in where]
                if lost:
                    raise InputError(f"subset: vehicle {v} has parcels on board for customer(s) {lost} left out")
                rows = [None if r is None else r[nodes] for r in (st.travel_time, st.deviation)]
                moved.append(VehicleStart(st.time, rows[0], rows[1], tuple(where[c] for c in st.onboard)))
            starts = moved
        grid = np.ix_(nodes, nodes)
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if not f.name.startswith("_")}
        fields.update(
            travel_time=self.travel_time[grid],
            ready=self.ready[nodes],
            due=self.due[nodes],
            service_time=self.service_time[nodes],
            demand=self.demand[nodes],
            priority=self.priority[nodes],
            node_ids=self.node_ids[nodes],
            coordinates=None if self.coordinates is None else self.coordinates[nodes],
            uncertainty=from_fields(self._deviation[grid], self.budget) if not self.is_nominal else Nominal(),
            starts=starts,
        )
        return ProblemData(**fields)

    # ------------------------------------------------------------------ derived data
    @property
    def num_customers(self) -> int:
        """Number of customers ``n``."""
        return int(self.travel_time.shape[0] - 1)

    @property
    def num_vehicles(self) -> int:
        """Number of vehicles ``K``."""
        return int(self.capacity.shape[0])

    @property
    def customers(self) -> range:
        """Internal indices of the customers, ``1..n``."""
        return range(1, self.num_customers + 1)

    @property
    def deviation(self) -> FloatArray:
        """``ε`` per arc, resolved from the uncertainty set (all zero when nominal)."""
        return self._deviation

    @property
    def epsilon(self) -> FloatArray:
        """Alias of :attr:`deviation`, the paper's ``ε``."""
        return self._deviation

    @property
    def budget(self) -> int | None:
        """``Γ`` of a budget set; ``None`` for a box or the nominal set."""
        return self.uncertainty.budget

    @property
    def is_nominal(self) -> bool:
        """True when no travel time can deviate (``ε = 0`` or ``Γ = 0``)."""
        return not np.any(self._deviation)

    @property
    def is_box(self) -> bool:
        """True for box uncertainty (no budget): the worst case is ``d̄ + ε`` on every arc."""
        return self.uncertainty.budget is None

    @property
    def worst_travel_time(self) -> FloatArray:
        """``d̄ + ε``: the travel time of a deviating arc (``d̄`` when nominal)."""
        return self._worst

    @property
    def latency_only(self) -> bool:
        """Whether the objective is the seed paper's: unweighted latency, every route leaving at 0."""
        return self.objective.is_latency and bool(np.all(self.priority[1:] == 1.0))

    @property
    def is_single_wave(self) -> bool:
        """The seed's problem: one trip per vehicle, every vehicle at the depot at time 0 and empty.

        (Shift ends earlier than the depot's due time count only with ``return_to_depot``.)
        """
        shifts_bind = self.return_to_depot and bool(np.any(self.shift_end < self.due[0]))
        return self.max_trips == 1 and all(st.is_default for st in self.starts) and not shifts_bind

    @property
    def interchangeable(self) -> bool:
        """Whether vehicles differ in capacity only (same start, and reload times and shift ends where they matter).

        Plans for such a fleet need not say which vehicle drives which route.
        """
        first = self.starts[0].key()
        horizons = np.minimum(self.shift_end, self.due[0])
        return (
            all(st.key() == first and not st.onboard for st in self.starts)
            and (self.max_trips == 1 or bool(np.all(self.reload_time == self.reload_time[0])))
            and ((self.max_trips == 1 and not self.return_to_depot) or bool(np.all(horizons == horizons[0])))
        )

    def vehicle_horizon(self, vehicle: int) -> float:
        """By when vehicle ``vehicle`` must be back at the depot (``min(due[0], shift_end)``)."""
        return min(float(self.due[0]), float(self.shift_end[vehicle]))

    @property
    def horizon(self) -> float:
        """The depot's due time."""
        return float(self.due[0])

    def label(self, i: int) -> int:
        """The source-file label of internal node ``i``."""
        assert self.node_ids is not None
        return int(self.node_ids[i])

    def index_of(self, label: int) -> int:
        """The internal index of the node labelled ``label`` in the source file."""
        assert self.node_ids is not None
        hits = np.flatnonzero(self.node_ids == int(label))
        if hits.size == 0:
            raise InputError(f"customer {label}: no such node in instance {self.name!r}")
        return int(hits[0])

    @property
    def vehicle_types(self) -> tuple[tuple[float, int], ...]:
        """Distinct capacities with their vehicle counts, largest capacity first.

        Vehicles differ only in capacity, so a fleet is fully described by these pairs.
        """
        caps, counts = np.unique(self.capacity, return_counts=True)
        return tuple((float(c), int(k)) for c, k in zip(caps[::-1], counts[::-1]))

    @property
    def vehicles_by_capacity(self) -> tuple[int, ...]:
        """Vehicle indices, largest capacity first (ties by index)."""
        return tuple(sorted(range(self.num_vehicles), key=lambda k: (-float(self.capacity[k]), k)))

    def __repr__(self) -> str:
        return f"ProblemData({self.summary()})"

    def summary(self) -> str:
        """One line describing the instance."""
        caps = np.unique(self.capacity)
        fleet = (
            f"{self.num_vehicles} vehicles of capacity {caps[0]:g}"
            if caps.size == 1
            else f"{self.num_vehicles} vehicles, capacities {', '.join(f'{c:g}' for c in self.capacity)}"
        )
        if self.is_nominal:
            unc = "nominal"
        else:
            eps = np.unique(self._deviation[~np.eye(self._deviation.shape[0], dtype=bool)])
            e = f"ε={eps[0]:g}" if eps.size == 1 else "per-arc ε"
            unc = f"box {e}" if self.budget is None else f"budget Γ={self.budget}, {e}"
        text = f"{self.name}: {self.num_customers} customers, {fleet}, {unc}"
        if self.max_trips > 1:
            reload = np.unique(self.reload_time)
            each = f"{reload[0]:g}" if reload.size == 1 else "per-vehicle"
            text += f", up to {self.max_trips} trips per vehicle (reload {each})"
        if not all(st.is_default for st in self.starts):
            text += ", vehicles starting mid-shift"
        if not self.latency_only:
            weighted = "" if np.all(self.priority[1:] == 1.0) else ", customer priorities"
            text += f", objective {self.objective.describe()}{weighted}"
        return text

    def customer_demands(self) -> Sequence[float]:
        """Demands of customers ``1..n`` as a list."""
        return [float(x) for x in self.demand[1:]]
