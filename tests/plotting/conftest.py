"""Plots render off-screen (Agg) in tests; every test's pyplot figures are closed after it."""

from __future__ import annotations

from collections.abc import Iterator

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from rccvrptw import ProblemData


@pytest.fixture(autouse=True)
def _close_figures() -> Iterator[None]:
    """Close the figures a test opened through pyplot."""
    yield
    plt.close("all")


@pytest.fixture(scope="session")
def square5() -> ProblemData:
    """Five customers around the depot with demands 1..3 and tight-ish windows; 3 vehicles of 4, box ε = 1."""
    pts = np.array([[0.0, 0.0], [3.0, 0.0], [6.0, 0.0], [0.0, 4.0], [0.0, 8.0], [-5.0, -5.0]])
    return ProblemData.from_coordinates(
        pts,
        ready=[0, 0, 10, 0, 0, 0],
        due=[100, 50, 50, 50, 50, 50],
        capacity=4,
        vehicles=3,
        demand=[0, 1, 2, 1, 3, 2],
        epsilon=1.0,
        name="square5",
    )
