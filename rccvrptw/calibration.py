"""Calibration: nominal travel times and deviations from observed traversals.

The seed's field protocol drives every edge several times in each direction (ten in the
paper). :func:`calibrate` turns such a log — one row per traversal, columns ``origin``,
``destination``, ``travel_time`` — into the nominal matrix ``d̄`` (the mean per arc) and the
box deviation ``ε`` (the largest absolute deviation from that mean, or a chosen quantile of
the absolute deviations), ready for :class:`~rccvrptw.ProblemData`.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from rccvrptw.errors import InputError
from rccvrptw.problem import ProblemData

__all__ = ["CALIBRATION_METHODS", "Calibration", "calibrate", "read_calibration", "read_samples"]

_log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Ways of turning absolute deviations into ``ε``.
CALIBRATION_METHODS: tuple[str, ...] = ("max", "quantile")

_COLUMNS = ("origin", "destination", "travel_time")


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Calibration:
    """Travel-time estimates per arc between labelled nodes.

    Attributes
    ----------
    nodes
        Node labels (the ids used in the instance file), in matrix order.
    nominal
        ``(m, m)`` mean observed travel time per arc (row = origin); 0 on the diagonal.
    epsilon
        ``(m, m)`` deviation per arc: the largest ``|t - mean|`` (``method="max"``) or its
        ``quantile`` (``method="quantile"``); 0 on the diagonal.
    counts
        ``(m, m)`` number of traversals observed per arc.
    method, quantile
        How ``epsilon`` was computed (``quantile`` is ``None`` for ``"max"``).
    """

    nodes: tuple[int, ...]
    nominal: FloatArray
    epsilon: FloatArray
    counts: IntArray
    method: str = "max"
    quantile: float | None = None

    def __post_init__(self) -> None:
        m = len(self.nodes)
        if len(set(self.nodes)) != m:
            raise InputError("calibration: node labels must be distinct")
        for name in ("nominal", "epsilon", "counts"):
            arr = np.asarray(getattr(self, name))
            if arr.shape != (m, m):
                raise InputError(f"calibration: {name} must be a {m} x {m} matrix, got shape {arr.shape}")
        nominal = np.asarray(self.nominal, dtype=np.float64)
        epsilon = np.asarray(self.epsilon, dtype=np.float64)
        for name, arr in (("nominal", nominal), ("epsilon", epsilon)):
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise InputError(f"calibration: {name} must hold finite non-negative numbers")
        object.__setattr__(self, "nodes", tuple(int(v) for v in self.nodes))
        object.__setattr__(self, "nominal", _readonly(nominal))
        object.__setattr__(self, "epsilon", _readonly(epsilon))
        object.__setattr__(self, "counts", _readonly(np.asarray(self.counts, dtype=np.int64)))

    @property
    def num_nodes(self) -> int:
        """Number of nodes ``m``."""
        return len(self.nodes)

    def matrices_for(self, node_ids: Iterable[int]) -> tuple[FloatArray, FloatArray]:
        """Nominal and ``ε`` matrices re-ordered to ``node_ids`` (e.g. ``data.node_ids``).

        Raises
        ------
        InputError
            If a label of ``node_ids`` was not calibrated.
        """
        position = {v: k for k, v in enumerate(self.nodes)}
        ids = [int(v) for v in node_ids]
        missing = [v for v in ids if v not in position]
        if missing:
            shown = ", ".join(str(v) for v in missing[:10]) + (" ..." if len(missing) > 10 else "")
            raise InputError(
                f"calibration: node(s) {shown} of the instance were not calibrated "
                f"(calibrated nodes: {_short(self.nodes)}); drive those arcs or use matching node ids"
            )
        idx = np.array([position[v] for v in ids], dtype=np.int64)
        sub = np.ix_(idx, idx)
        return self.nominal[sub].copy(), self.epsilon[sub].copy()

    def apply(self, data: ProblemData, *, travel_time: bool = True) -> ProblemData:
        """``data`` with the calibrated ``ε`` (and, by default, the calibrated nominal times).

        The budget ``Γ`` of ``data`` is kept; matrices are matched by ``data.node_ids``.
        """
        assert data.node_ids is not None
        nominal, epsilon = self.matrices_for(data.node_ids)
        if travel_time:
            return data.replace(travel_time=nominal, epsilon=epsilon)
        return data.replace(epsilon=epsilon)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (``nodes``, ``nominal``, ``epsilon``, ``counts``, ``method``...)."""
        return {
            "nodes": list(self.nodes),
            "method": self.method,
            "quantile": self.quantile,
            "nominal": self.nominal.tolist(),
            "epsilon": self.epsilon.tolist(),
            "counts": self.counts.tolist(),
        }

    def to_json(self, *, indent: int | None = 2) -> str:
        """The calibration as JSON text (read back by :func:`read_calibration`)."""
        return json.dumps(self.to_dict(), indent=indent) + "\n"

    @classmethod
    def from_dict(cls, obj: Any, *, source: str = "calibration") -> Calibration:
        """Rebuild a calibration from :meth:`to_dict` output; ``counts`` may be omitted."""
        if not isinstance(obj, dict):
            raise InputError(f"{source}: expected a JSON object with nodes, nominal and epsilon")
        missing = [k for k in ("nodes", "nominal", "epsilon") if k not in obj]
        if missing:
            raise InputError(f"{source}: missing key(s) {missing}; expected nodes, nominal and epsilon")
        try:
            nodes = tuple(_as_int_label(v, source) for v in obj["nodes"])
            nominal = np.array(obj["nominal"], dtype=np.float64)
            epsilon = np.array(obj["epsilon"], dtype=np.float64)
            counts = np.array(obj.get("counts", np.zeros_like(nominal)), dtype=np.int64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{source}: nodes, nominal and epsilon must be numbers ({exc})") from exc
        quantile = obj.get("quantile")
        try:
            return cls(
                nodes=nodes,
                nominal=nominal,
                epsilon=epsilon,
                counts=counts,
                method=str(obj.get("method", "max")),
                quantile=None if quantile is None else float(quantile),
            )
        except InputError as exc:
            raise InputError(f"{source}: {exc}") from exc


def _short(values: Sequence[int]) -> str:
    return ", ".join(str(v) for v in values[:10]) + (" ..." if len(values) > 10 else "")


def _as_int_label(value: Any, source: str) -> int:
    if isinstance(value, bool):
        raise InputError(f"{source}: node label {value!r} is not an integer")
    f = float(value)
    if not f.is_integer():
        raise InputError(f"{source}: node label {value!r} is not an integer")
    return int(f)


def _label_column(samples: pd.DataFrame, name: str) -> NDArray[np.int64]:
    col = pd.to_numeric(samples[name], errors="coerce")
    values = col.to_numpy(dtype=np.float64, na_value=np.nan)
    bad = ~np.isfinite(values) | (values != np.round(values))
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InputError(f"samples: column {name!r}, row {row}: {samples[name].iloc[row]!r} is not an integer node id")
    return values.astype(np.int64)


def calibrate(
    samples: pd.DataFrame,
    *,
    method: Literal["max", "quantile"] | str = "max",
    quantile: float = 0.95,
    nodes: Sequence[int] | None = None,
    min_samples: int = 2,
) -> Calibration:
    """Estimate nominal travel times and deviations from observed traversals.

    Parameters
    ----------
    samples
        One row per traversal with columns ``origin``, ``destination`` (integer node ids, as
        in the instance file) and ``travel_time`` (non-negative). Other columns are ignored.
    method
        ``"max"`` (default): ``ε`` is the largest absolute deviation from the arc's mean, so
        every observation lies in ``[d̄ − ε, d̄ + ε]``. ``"quantile"``: ``ε`` is the
        ``quantile`` of the absolute deviations (linear interpolation), a less conservative
        bound that ignores rare outliers.
    quantile
        Level in ``(0, 1]`` for ``method="quantile"``.
    nodes
        Node ids the matrices are built for, in this order (e.g. ``data.node_ids``). Every arc
        between two of them must be observed; rows touching other nodes are ignored. Default:
        every node seen in ``samples``, sorted.
    min_samples
        Least number of traversals per arc (default 2: one traversal says nothing about its
        deviation).

    Returns
    -------
    Calibration
        ``nominal`` (mean per arc), ``epsilon`` and ``counts`` matrices over ``nodes``.

    Raises
    ------
    InputError
        Missing or malformed columns, negative or non-finite times, self-loops, arcs not
        observed or observed fewer than ``min_samples`` times, a bad ``method``/``quantile``.

    References
    ----------
    The field protocol (ten drives per edge and direction, nominal = mean, observed deviations
    give ``ε``) is the seed paper's; see ``docs/uncertainty.md``.
    """
    _check_options(method, quantile, min_samples)
    origin, destination, times = _traversals(samples)
    labels = _node_labels(origin, destination, nodes)
    m = len(labels)
    arc, t = _arcs_between(labels, origin, destination, times)
    counts = np.bincount(arc, minlength=m * m).astype(np.int64)
    _check_coverage(counts, labels, min_samples)
    sums = np.bincount(arc, weights=t, minlength=m * m)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
    q_used = None if method == "max" else float(quantile)
    eps = _deviation_per_arc(arc, np.abs(t - mean[arc]), m * m, q_used)
    # Floating-point sums can leave a tiny negative mean of zero times; clip before validation.
    nominal = np.maximum(mean, 0.0).reshape(m, m)
    epsilon = eps.reshape(m, m)
    np.fill_diagonal(nominal, 0.0)
    np.fill_diagonal(epsilon, 0.0)
    return Calibration(
        nodes=tuple(int(v) for v in labels),
        nominal=nominal,
        epsilon=epsilon,
        counts=counts.reshape(m, m),
        method=str(method),
        quantile=q_used,
    )


def _check_options(method: str, quantile: float, min_samples: int) -> None:
    """Raise :class:`InputError` for a bad ``method``, ``quantile`` or ``min_samples``."""
    if method not in CALIBRATION_METHODS:
        raise InputError(f"method: expected one of {', '.join(CALIBRATION_METHODS)}, got {method!r}")
    if method == "quantile" and not (isinstance(quantile, int | float) and 0 < quantile <= 1):
        raise InputError(f"quantile: must be in (0, 1], got {quantile!r}")
    if isinstance(min_samples, bool) or not isinstance(min_samples, int) or min_samples < 1:
        raise InputError(f"min_samples: must be an integer >= 1, got {min_samples!r}")


def _traversals(samples: pd.DataFrame) -> tuple[IntArray, IntArray, FloatArray]:
    """``(origin, destination, travel_time)`` of every traversal, checked."""
    if not isinstance(samples, pd.DataFrame):
        raise InputError(f"samples: expected a pandas DataFrame, got {type(samples).__name__}")
    missing = [c for c in _COLUMNS if c not in samples.columns]
    if missing:
        raise InputError(
            f"samples: missing column(s) {', '.join(missing)}; expected origin, destination, travel_time "
            f"(found: {', '.join(str(c) for c in samples.columns) or 'none'})"
        )
    if len(samples) == 0:
        raise InputError("samples: no traversals given")
    origin = _label_column(samples, "origin")
    destination = _label_column(samples, "destination")
    times = pd.to_numeric(samples["travel_time"], errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan)
    bad = ~np.isfinite(times) | (times < 0)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"samples: row {row}: travel_time {samples['travel_time'].iloc[row]!r} must be a finite non-negative number"
        )
    loops = origin == destination
    if loops.any():
        row = int(np.flatnonzero(loops)[0])
        raise InputError(f"samples: row {row}: origin and destination are both node {origin[row]}; drop self-loops")
    return origin, destination, times


def _node_labels(origin: IntArray, destination: IntArray, nodes: Sequence[int] | None) -> IntArray:
    """The node ids of the matrices: ``nodes`` (checked) or every node seen, sorted."""
    if nodes is None:
        labels = np.unique(np.concatenate([origin, destination]))
    else:
        labels = np.array([_as_int_label(v, "nodes") for v in nodes], dtype=np.int64)
        if len(np.unique(labels)) != len(labels):
            raise InputError("nodes: labels must be distinct")
    if len(labels) < 2:
        raise InputError("samples: need traversals between at least two nodes")
    return labels


def _arcs_between(
    labels: IntArray, origin: IntArray, destination: IntArray, times: FloatArray
) -> tuple[IntArray, FloatArray]:
    """Flat arc index ``i·m + j`` over ``labels`` and time of each traversal between two of them."""
    m = len(labels)
    position = {int(v): k for k, v in enumerate(labels)}
    lookup_o = np.array([position.get(int(v), -1) for v in origin], dtype=np.int64)
    lookup_d = np.array([position.get(int(v), -1) for v in destination], dtype=np.int64)
    keep = (lookup_o >= 0) & (lookup_d >= 0)
    if not keep.all():
        _log.debug("calibrate: ignoring %d traversal(s) that touch nodes outside `nodes`", int((~keep).sum()))
    return lookup_o[keep] * m + lookup_d[keep], times[keep]


def _check_coverage(counts: IntArray, labels: IntArray, min_samples: int) -> None:
    """Raise :class:`InputError` naming the first arc traversed fewer than ``min_samples`` times."""
    m = len(labels)
    off_diag = ~np.eye(m, dtype=bool).ravel()
    short = off_diag & (counts < min_samples)
    if short.any():
        k = int(np.flatnonzero(short)[0])
        i, j = divmod(k, m)
        n_short = int(short.sum())
        what = "never observed" if counts[k] == 0 else f"observed {counts[k]} time(s)"
        raise InputError(
            f"samples: arc from node {labels[i]} to node {labels[j]} is {what}, need at least {min_samples} "
            f"traversals per arc ({n_short} arc(s) short); drive every arc in both directions"
        )


def _deviation_per_arc(arc: IntArray, dev: FloatArray, size: int, quantile: float | None) -> FloatArray:
    """``ε`` per flat arc: the largest absolute deviation, or its ``quantile`` (linear interpolation)."""
    eps = np.zeros(size)
    if quantile is None:
        np.maximum.at(eps, arc, dev)
    else:
        frame = pd.DataFrame({"arc": arc, "dev": dev})
        per_arc = frame.groupby("arc", sort=True)["dev"].quantile(quantile)
        eps[per_arc.index.to_numpy(dtype=np.int64)] = per_arc.to_numpy(dtype=np.float64)
    return eps


def read_samples(path: str | os.PathLike[str], **read_csv_kwargs: Any) -> pd.DataFrame:
    """Read a traversal log from CSV (header with ``origin,destination,travel_time``).

    Extra keyword arguments go to :func:`pandas.read_csv` (e.g. ``sep=";"``).

    Raises
    ------
    InputError
        If the file cannot be read or lacks one of the three columns.
    """
    p = Path(path)
    try:
        frame = pd.read_csv(p, **read_csv_kwargs)
    except FileNotFoundError:
        raise InputError(f"{p}: no such samples file") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise InputError(f"{p}: cannot read samples as CSV ({exc})") from exc
    frame.columns = [str(c).strip() for c in frame.columns]
    missing = [c for c in _COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(
            f"{p}: missing column(s) {', '.join(missing)}; the header must name origin, destination, travel_time "
            f"(found: {', '.join(frame.columns) or 'none'})"
        )
    return frame


def read_calibration(path: str | os.PathLike[str]) -> Calibration:
    """Read a calibration JSON file written by ``rccvrptw calibrate`` or :meth:`Calibration.to_json`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such calibration file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc})") from exc
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{p}, line {exc.lineno}: invalid JSON ({exc.msg})") from exc
    return Calibration.from_dict(obj, source=str(p))
