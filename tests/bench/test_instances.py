"""Bundled benchmark instances: package data, the one copy ``benchmarks/`` links to, read without the checkout."""

from __future__ import annotations

from pathlib import Path

import pytest

from rccvrptw import InputError
from rccvrptw.bench.instances import (
    RC2_FOLDER,
    SOLOMON_FOLDER,
    bundled,
    rc2_names,
    read_rc2,
    read_solomon,
    solomon_fleet,
)
from rccvrptw.io import read_instance

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"
ORIGINALS = {RC2_FOLDER: BENCHMARKS / "solomon_rc2" / "potvin_bengio", SOLOMON_FOLDER: BENCHMARKS / "solomon"}


@pytest.mark.parametrize("folder", [RC2_FOLDER, SOLOMON_FOLDER])
def test_benchmarks_folder_is_the_bundled_copy(folder: str) -> None:
    """The checkout's benchmarks/ folders are links to the package data: one copy of each file."""
    original = ORIGINALS[folder]
    if not original.exists():
        pytest.skip("needs the source checkout's benchmarks/")
    assert original.is_symlink()
    assert original.resolve() == Path(str(bundled(folder))).resolve()
    assert len([f for f in original.iterdir() if f.suffix in (".txt", ".csv")]) >= 30


def test_bundled_instances_read_like_the_files() -> None:
    """The bundled RC2 and Solomon instances equal what read_instance makes of the originals."""
    assert len(rc2_names()) == 30 and rc2_names()[0] == "rc_201.1"
    data = read_rc2("rc_207.4", vehicles=6, capacity=10)
    assert data.name == "rc_207.4" and data.num_customers == 5 and data.num_vehicles == 6
    fleet = solomon_fleet()
    assert len(fleet) == 56 and fleet["C101"] == 10
    solomon = read_solomon("c101", vehicles=fleet["C101"])
    original = ORIGINALS[RC2_FOLDER] / "rc_207.4.txt"
    if original.is_file():
        assert (read_instance(original, vehicles=6, capacity=10).travel_time == data.travel_time).all()
        from_file = read_instance(ORIGINALS[SOLOMON_FOLDER] / "C101.txt", vehicles=10)
        assert (from_file.travel_time == solomon.travel_time).all() and from_file.name == solomon.name


def test_a_folder_given_by_the_caller_is_used(tmp_path: Path) -> None:
    """``directory=`` reads from the caller's folder; missing files and empty folders are input errors."""
    (tmp_path / "rc_299.1.txt").write_bytes(bundled(RC2_FOLDER).joinpath("rc_207.4.txt").read_bytes())
    assert rc2_names(tmp_path) == ["rc_299.1"]
    assert read_rc2("rc_299.1", vehicles=2, capacity=5, directory=tmp_path).name == "rc_299.1"
    with pytest.raises(InputError, match=r"rc_207\.4"):
        read_rc2("rc_207.4", vehicles=2, capacity=5, directory=tmp_path)
    with pytest.raises(InputError, match="no rc_2"):
        rc2_names(tmp_path / "..")
    with pytest.raises(InputError, match="vrptw_bks"):
        solomon_fleet(tmp_path)
