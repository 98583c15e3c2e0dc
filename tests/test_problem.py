"""Problem data: construction, validation errors, variants."""

from __future__ import annotations

import numpy as np
import pytest

from rccvrptw import InputError, ProblemData


def _base(**kw: object) -> ProblemData:
    args: dict[str, object] = dict(
        travel_time=[[0, 1, 2], [1, 0, 1], [2, 1, 0]], ready=[0, 0, 5], due=[100, 10, 20], capacity=2, vehicles=1
    )
    args.update(kw)
    return ProblemData(**args)  # type: ignore[arg-type]


def test_defaults_and_shapes() -> None:
    """Demand defaults to one parcel per customer, service time to 0, ε to 0, box budget."""
    d = _base()
    assert d.num_customers == 2 and d.num_vehicles == 1
    assert d.demand.tolist() == [0.0, 1.0, 1.0]
    assert d.service_time.tolist() == [0.0, 0.0, 0.0]
    assert d.epsilon.shape == (3, 3) and not d.epsilon.any()
    assert d.budget is None and d.is_nominal and d.is_box
    assert d.node_ids.tolist() == [0, 1, 2]  # type: ignore[union-attr]


def test_scalar_service_time_is_customers_only() -> None:
    """A scalar service time applies to customers; the depot's stays 0."""
    assert _base(service_time=10).service_time.tolist() == [0.0, 10.0, 10.0]


def test_arrays_are_immutable() -> None:
    """Arrays are read-only and the dataclass is frozen."""
    d = _base()
    with pytest.raises(ValueError):
        d.travel_time[0, 1] = 5.0
    with pytest.raises(AttributeError):
        d.name = "other"  # type: ignore[misc]


def test_input_is_copied() -> None:
    """Changing the caller's array afterwards does not change the instance."""
    m = np.array([[0.0, 1.0], [1.0, 0.0]])
    d = ProblemData(travel_time=m, ready=[0, 0], due=[9, 9], capacity=1, vehicles=1)
    m[0, 1] = 7.0
    assert d.travel_time[0, 1] == 1.0


def test_heterogeneous_fleet() -> None:
    """One capacity per vehicle gives a heterogeneous fleet."""
    d = _base(capacity=[1, 3], vehicles=None)
    assert d.capacity.tolist() == [1.0, 3.0] and d.num_vehicles == 2


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"travel_time": [[0, 1], [1, 0]]}, "expected a vector of length 2"),
        ({"travel_time": [[0, 1, 2], [1, 0, 1]]}, "square"),
        ({"travel_time": [[0, 1, np.nan], [1, 0, 1], [2, 1, 0]]}, "finite"),
        ({"travel_time": [[0, 1, -2], [1, 0, 1], [2, 1, 0]]}, "from node 0 to node 2 is -2"),
        ({"travel_time": [[0, 1, np.inf], [1, 0, 1], [2, 1, 0]]}, "finite"),
        ({"ready": [0, 30, 5]}, "customer 1: ready time 30 is after due time 10"),
        ({"ready": [0, -1, 5]}, "must be non-negative"),
        ({"due": [100, 10]}, "length 3"),
        ({"demand": [0, 5, 1]}, "customer 1: demand 5 exceeds every vehicle capacity"),
        ({"vehicles": 0}, "at least one vehicle"),
        ({"capacity": [], "vehicles": None}, "at least one vehicle"),
        ({"capacity": 0}, "capacity 0"),
        ({"capacity": 2, "vehicles": None}, "needs the number of vehicles"),
        ({"epsilon": -1}, "epsilon"),
        ({"epsilon": np.zeros((2, 2))}, "epsilon matrix is 2 x 2 but instance .* needs 3 x 3"),
        ({"budget": -1}, "budget"),
        ({"budget": 1.5}, "budget"),
        ({"service_time": [0, 1]}, "service_time"),
        ({"node_ids": [0, 1, 1]}, "distinct"),
        ({"travel_time": [[0]]}, "at least one customer"),
    ],
)
def test_validation_errors(kwargs: dict[str, object], message: str) -> None:
    """Bad data raises InputError naming the item and what is wrong."""
    with pytest.raises(InputError, match=message):
        _base(**kwargs)


def test_errors_use_file_labels() -> None:
    """Error messages use the instance file's customer ids."""
    with pytest.raises(InputError, match="customer 42: ready time"):
        _base(node_ids=[0, 41, 42], ready=[0, 0, 25])


def test_from_coordinates() -> None:
    """Travel times are Euclidean distances over speed, optionally rounded."""
    d = ProblemData.from_coordinates([[0, 0], [3, 4]], ready=[0, 0], due=[9, 9], capacity=1, vehicles=1, speed=2)
    assert d.travel_time[0, 1] == pytest.approx(2.5)
    r = ProblemData.from_coordinates([[0, 0], [1, 1]], ready=[0, 0], due=[9, 9], capacity=1, vehicles=1, decimals=1)
    assert r.travel_time[0, 1] == 1.4
    with pytest.raises(InputError, match="speed"):
        ProblemData.from_coordinates([[0, 0], [1, 1]], ready=[0, 0], due=[9, 9], capacity=1, vehicles=1, speed=0)


def test_replace_validates_again() -> None:
    """replace() derives variants and re-validates them."""
    d = _base()
    e = d.replace(epsilon=0.5)
    assert e.epsilon[0, 1] == 0.5 and d.epsilon[0, 1] == 0.0
    f = d.replace(vehicles=3)
    assert f.num_vehicles == 3 and f.capacity.tolist() == [2.0, 2.0, 2.0]
    with pytest.raises(InputError, match="ready time"):
        d.replace(ready=[0, 50, 5])
    with pytest.raises(InputError, match="unknown field"):
        d.replace(colour="red")


def test_summary_mentions_uncertainty() -> None:
    """The one-line summary names fleet and uncertainty set."""
    assert "nominal" in _base().summary()
    assert "box ε=2" in _base(epsilon=2).summary()
    assert "budget Γ=1" in _base(epsilon=2, budget=1).summary()
