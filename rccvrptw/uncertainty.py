"""Uncertainty sets for travel times: nominal, box and budget (Γ).

A set is a small validated value carried by :class:`~rccvrptw.ProblemData` as its
``uncertainty``; the instance resolves it once into the per-arc deviation matrix
(``data.deviation``) and the schedule algebra (:mod:`rccvrptw.schedule`) turns it into the
layers every solver uses::

    data = Box(epsilon=5).apply(data)            # every arc in [d̄ − 5, d̄ + 5]
    data = Box.relative(0.1).apply(data)         # ε = 0.1 · d̄ per arc
    data = Budget(2, epsilon=eps_matrix).apply(data)   # at most 2 arcs per route deviate

The worst-case service starts are then computed by one recursion: on ``d̄ + ε`` for the box,
by dynamic programming over (stop, deviations used) for a budget.
See ``docs/uncertainty.md``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rccvrptw.errors import InputError

if TYPE_CHECKING:
    from rccvrptw.calibration import Calibration
    from rccvrptw.problem import ProblemData

__all__ = [
    "Box",
    "Budget",
    "Nominal",
    "UncertaintySet",
    "from_fields",
    "read_epsilon_matrix",
    "uncertainty_set_of",
]

FloatArray = NDArray[np.float64]


def _validate_deviation(
    owner: str, epsilon: ArrayLike | float | None, rho: float | None, nodes: Sequence[int] | None
) -> tuple[float | FloatArray | None, float | None, tuple[int, ...] | None]:
    """Check that exactly one of ``epsilon`` / ``rho`` is given and that it is well formed."""
    if (epsilon is None) == (rho is None):
        raise InputError(f"{owner}: give either epsilon (scalar or matrix) or rho (relative deviation), not both")
    if rho is not None:
        if isinstance(rho, bool) or not isinstance(rho, int | float) or not (math.isfinite(rho) and rho >= 0):
            raise InputError(f"{owner}: rho must be a non-negative finite number (ε = rho · d̄), got {rho!r}")
        if nodes is not None:
            raise InputError(f"{owner}: nodes label the rows of an epsilon matrix; they make no sense with rho")
        return None, float(rho), None
    try:
        arr = np.array(epsilon, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{owner}: epsilon must be a number or a square matrix of numbers ({exc})") from exc
    if arr.ndim == 0:
        value = float(arr)
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{owner}: epsilon must be a non-negative finite number, got {epsilon!r}")
        if nodes is not None:
            raise InputError(f"{owner}: nodes label the rows of an epsilon matrix; a scalar epsilon needs none")
        return value, None, None
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or arr.shape[0] < 2:
        raise InputError(f"{owner}: epsilon must be a scalar or a square matrix, got shape {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < 0)
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise InputError(f"{owner}: epsilon[{i}, {j}] is {arr[i, j]} (must be a non-negative finite number)")
    labels: tuple[int, ...] | None = None
    if nodes is not None:
        labels = tuple(int(v) for v in nodes)
        if len(labels) != arr.shape[0]:
            raise InputError(f"{owner}: {len(labels)} node labels for a {arr.shape[0]} x {arr.shape[0]} epsilon matrix")
        if len(set(labels)) != len(labels):
            raise InputError(f"{owner}: node labels of the epsilon matrix must be distinct")
    arr.setflags(write=False)
    return arr, None, labels


def _deviation_matrix(
    owner: str,
    data: ProblemData,
    epsilon: float | FloatArray | None,
    rho: float | None,
    nodes: tuple[int, ...] | None,
) -> FloatArray:
    """The ``(n+1, n+1)`` deviation matrix of ``data`` (diagonal 0)."""
    size = data.num_customers + 1
    if rho is not None:
        out = rho * np.asarray(data.travel_time, dtype=np.float64)
    elif isinstance(epsilon, float):
        out = np.full((size, size), epsilon)
    else:
        assert epsilon is not None
        if nodes is not None:
            assert data.node_ids is not None
            position = {v: k for k, v in enumerate(nodes)}
            missing = [int(v) for v in data.node_ids if int(v) not in position]
            if missing:
                shown = ", ".join(str(v) for v in missing[:10]) + (" ..." if len(missing) > 10 else "")
                raise InputError(
                    f"{owner}: the epsilon matrix has no row for node(s) {shown} of instance {data.name!r}; "
                    "give a matrix whose node ids cover the instance"
                )
            idx = np.array([position[int(v)] for v in data.node_ids], dtype=np.int64)
            out = np.asarray(epsilon)[np.ix_(idx, idx)].copy()
        else:
            if epsilon.shape != (size, size):
                raise InputError(
                    f"{owner}: epsilon matrix is {epsilon.shape[0]} x {epsilon.shape[1]} but instance "
                    f"{data.name!r} needs {size} x {size} (depot + {size - 1} customers); give a matching "
                    "matrix or one labelled with node ids"
                )
            out = np.array(epsilon, dtype=np.float64)
    np.fill_diagonal(out, 0.0)
    return out


@dataclass(frozen=True)
class Nominal:
    """No uncertainty: travel times are exactly ``d̄``."""

    #: No budget (nothing deviates; as in a box of zero width).
    budget: ClassVar[int | None] = None

    def deviation(self, data: ProblemData) -> FloatArray:
        """The all-zero deviation matrix."""
        size = data.num_customers + 1
        return np.zeros((size, size))

    def fields(self, data: ProblemData) -> dict[str, Any]:
        """``ProblemData`` fields of this set."""
        return {"uncertainty": self}

    def apply(self, data: ProblemData) -> ProblemData:
        """``data`` without uncertainty."""
        return data.replace(uncertainty=self)

    def describe(self) -> str:
        """A short label, e.g. for tables."""
        return "nominal"


@dataclass(frozen=True, eq=False)
class Box:
    """Box uncertainty: every arc may take any time in ``[d̄ − ε, d̄ + ε]`` (clipped at 0).

    Parameters
    ----------
    epsilon
        Deviation: a scalar (the seed paper's constant ε), or an ``(n+1, n+1)`` matrix (row =
        from, node 0 = depot) — or any square matrix labelled by ``nodes``.
    rho
        Relative deviation instead of ``epsilon``: ``ε[i, j] = rho · d̄[i, j]``.
    nodes
        Node ids (as in the instance file) of the rows of an ``epsilon`` matrix; the matrix is
        then matched to an instance by id, so it may cover more nodes than the instance.

    Notes
    -----
    Service starts are non-decreasing in every travel time, so the worst case of both the
    windows and the objective is ``d̄ + ε`` on every arc.
    """

    epsilon: float | FloatArray | None = None
    rho: float | None = None
    nodes: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        eps, rho, nodes = _validate_deviation("Box", self.epsilon, self.rho, self.nodes)
        object.__setattr__(self, "epsilon", eps)
        object.__setattr__(self, "rho", rho)
        object.__setattr__(self, "nodes", nodes)

    @classmethod
    def relative(cls, rho: float) -> Box:
        """The box ``ε = rho · d̄``."""
        return cls(rho=rho)

    @classmethod
    def from_calibration(cls, calibration: Calibration) -> Box:
        """The box given by a calibration's ``ε`` matrix (matched by node id)."""
        return cls(epsilon=calibration.epsilon, nodes=calibration.nodes)

    def deviation(self, data: ProblemData) -> FloatArray:
        """The ``(n+1, n+1)`` matrix ``ε`` for ``data``."""
        return _deviation_matrix("Box", data, self.epsilon, self.rho, self.nodes)

    #: Deviating arcs per route: all of them (``None``: no budget).
    budget: ClassVar[int | None] = None

    def fields(self, data: ProblemData) -> dict[str, Any]:
        """``ProblemData`` fields of this set."""
        return {"uncertainty": self}

    def apply(self, data: ProblemData) -> ProblemData:
        """``data`` with this box as its uncertainty set."""
        return data.replace(uncertainty=self)

    def describe(self) -> str:
        """A short label, e.g. for tables."""
        return f"box({_describe_deviation(self.epsilon, self.rho)})"


@dataclass(frozen=True, eq=False)
class Budget:
    """Budget uncertainty (Bertsimas & Sim): at most ``gamma`` arcs of each route deviate.

    A deviating arc takes up to ``d̄ + ε̂``; the others keep ``d̄`` (or less). ``gamma = 0`` is
    the nominal problem and ``gamma`` at least the number of arcs of a route is the box.

    Parameters
    ----------
    gamma
        The budget ``Γ``, a non-negative integer.
    epsilon, rho, nodes
        The deviation ``ε̂``, as for :class:`Box`.

    References
    ----------
    D. Bertsimas and M. Sim, "The price of robustness", Operations Research 52(1), 2004.
    """

    gamma: int
    epsilon: float | FloatArray | None = None
    rho: float | None = None
    nodes: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        g = self.gamma
        if isinstance(g, bool) or not isinstance(g, int | float | np.integer) or not float(g).is_integer() or g < 0:
            raise InputError(f"Budget: gamma (Γ) must be a non-negative integer, got {g!r}")
        eps, rho, nodes = _validate_deviation("Budget", self.epsilon, self.rho, self.nodes)
        object.__setattr__(self, "gamma", int(g))
        object.__setattr__(self, "epsilon", eps)
        object.__setattr__(self, "rho", rho)
        object.__setattr__(self, "nodes", nodes)

    @classmethod
    def relative(cls, gamma: int, rho: float) -> Budget:
        """The budget set with ``ε̂ = rho · d̄``."""
        return cls(gamma, rho=rho)

    def deviation(self, data: ProblemData) -> FloatArray:
        """The ``(n+1, n+1)`` matrix ``ε̂`` for ``data``."""
        return _deviation_matrix("Budget", data, self.epsilon, self.rho, self.nodes)

    @property
    def budget(self) -> int | None:
        """Deviating arcs per route: ``gamma``."""
        return self.gamma

    def fields(self, data: ProblemData) -> dict[str, Any]:
        """``ProblemData`` fields of this set."""
        return {"uncertainty": self}

    def apply(self, data: ProblemData) -> ProblemData:
        """``data`` with this budget set as its uncertainty set."""
        return data.replace(uncertainty=self)

    def describe(self) -> str:
        """A short label, e.g. for tables."""
        return f"budget(Γ={self.gamma}, {_describe_deviation(self.epsilon, self.rho)})"


#: Any uncertainty set.
UncertaintySet: TypeAlias = Nominal | Box | Budget


def _describe_deviation(epsilon: float | FloatArray | None, rho: float | None) -> str:
    if rho is not None:
        return f"ε={rho:g}·d̄"
    if isinstance(epsilon, float):
        return f"ε={epsilon:g}"
    if epsilon is not None:
        off = np.asarray(epsilon)[~np.eye(np.asarray(epsilon).shape[0], dtype=bool)]
        if off.size and np.all(off == off[0]):
            return f"ε={float(off[0]):g}"  # a constant matrix reads as its value
    return "ε=matrix"


def uncertainty_set_of(data: ProblemData) -> UncertaintySet:
    """The uncertainty set an instance carries (``data.uncertainty``)."""
    return data.uncertainty


def from_fields(epsilon: ArrayLike | float = 0.0, budget: int | None = None) -> UncertaintySet:
    """The set described by a deviation ``ε`` (scalar or matrix) and a budget ``Γ`` (``None``: box).

    This is what ``ProblemData(..., epsilon=..., budget=...)`` and ``data.replace(epsilon=...)``
    mean: ``Γ = 0``, or a box with ``ε = 0`` everywhere, is :class:`Nominal`.
    """
    if budget is not None and (
        isinstance(budget, bool)
        or not isinstance(budget, int | float | np.integer)
        or not float(budget).is_integer()
        or budget < 0
    ):
        raise InputError(f"budget: Γ must be a non-negative integer or None (box), got {budget!r}")
    try:
        eps = np.asarray(epsilon, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"epsilon: expected a number or a square matrix of numbers, got {epsilon!r}") from exc
    if eps.ndim == 0 and not (math.isfinite(float(eps)) and float(eps) >= 0):
        raise InputError(f"epsilon: must be a non-negative finite number, got {epsilon!r}")
    # Γ = 0, or a scalar box of zero width, is nominal (a matrix is checked against the instance first).
    if budget == 0 or (eps.ndim == 0 and float(eps) == 0.0 and budget is None):
        return Nominal()
    value: float | FloatArray = float(eps) if eps.ndim == 0 else eps
    owner = "epsilon"
    try:
        return Box(epsilon=value) if budget is None else Budget(int(budget), epsilon=value)
    except InputError as exc:
        raise InputError(str(exc).replace("Box: ", f"{owner}: ").replace("Budget: ", f"{owner}: ")) from None


def read_epsilon_matrix(path: str | os.PathLike[str]) -> tuple[FloatArray, tuple[int, ...] | None]:
    """Read a deviation matrix from a file.

    Accepted contents: a JSON object with ``"epsilon"`` (a list of rows) and optionally
    ``"nodes"`` (the node ids of the rows, as written by ``rccvrptw calibrate``); a JSON list
    of rows; or plain text, one row per line, numbers separated by spaces or commas (lines
    starting with ``#`` are skipped).

    Returns
    -------
    matrix, nodes
        The matrix and its node ids (``None`` when the file has none: rows are then the depot
        and the customers in instance order).

    Raises
    ------
    InputError
        If the file is missing or does not hold a square matrix of non-negative numbers.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such epsilon matrix file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc})") from exc
    nodes: Any = None
    stripped = text.lstrip()
    if stripped.startswith(("{", "[")):
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"{p}, line {exc.lineno}: invalid JSON ({exc.msg})") from exc
        if isinstance(obj, dict):
            if "epsilon" not in obj:
                raise InputError(f"{p}: JSON object without an 'epsilon' matrix (keys: {', '.join(obj) or 'none'})")
            rows, nodes = obj["epsilon"], obj.get("nodes")
        else:
            rows = obj
    else:
        rows = []
        for lineno, line in enumerate(text.splitlines(), start=1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            try:
                rows.append([float(tok) for tok in line.replace(",", " ").split()])
            except ValueError:
                raise InputError(f"{p}, line {lineno}: expected numbers separated by spaces or commas") from None
    try:
        matrix = np.array(rows, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{p}: the epsilon matrix must be a square table of numbers (rows of equal length)") from None
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise InputError(f"{p}: the epsilon matrix must be square, got shape {matrix.shape}")
    labels: tuple[int, ...] | None = None
    if nodes is not None:
        if not isinstance(nodes, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in nodes):
            raise InputError(f"{p}: 'nodes' must be a list of integer node ids")
        labels = tuple(nodes)
    _validate_deviation(str(p), matrix, None, labels)
    return matrix, labels
