"""TSPTW and Solomon readers: parsing, fleet options, and errors naming file and line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rccvrptw import InputError, InstanceFormatError
from rccvrptw.io import detect_format, parse_solomon, parse_tsptw, read_instance
from tests.conftest import PB_DIR, SOLOMON_DIR

DATA = Path(__file__).parent / "data"

TSPTW = """3
0 5 7
15 10 12
17 12 10
0 100
5 30
0 50
"""

SOLOMON = """TINY

VEHICLE
NUMBER     CAPACITY
  2         30

CUSTOMER
CUST NO.  XCOORD.   YCOORD.    DEMAND   READY TIME  DUE DATE   SERVICE   TIME

    0      0          0          0          0        100          0
    5      3          4         10          2         40         10
    9      0          1         20          0         50         10
"""


def test_parse_tsptw() -> None:
    """Matrix rows and windows are read as given (service folded into the matrix)."""
    d = parse_tsptw(TSPTW, vehicles=2, capacity=1, name="t")
    assert d.num_customers == 2 and d.num_vehicles == 2
    assert d.travel_time[1, 2] == 12 and d.travel_time[1, 1] == 0  # diagonal ignored
    assert d.ready.tolist() == [0, 5, 0] and d.due.tolist() == [100, 30, 50]
    assert d.service_time.tolist() == [0, 0, 0] and d.demand.tolist() == [0, 1, 1]


def test_tsptw_comment_lines() -> None:
    """Lines starting with '#' are comments anywhere in a TSPTW file, a trailing one included."""
    plain = parse_tsptw(TSPTW, vehicles=2, capacity=1)
    trailing = parse_tsptw(TSPTW + "# Sum of service times: 1234\n", vehicles=2, capacity=1)
    commented = "# López-Ibáñez\n" + TSPTW.replace("0 100\n", "  # windows\n0 100\n")
    anywhere = parse_tsptw(commented, vehicles=2, capacity=1)
    for d in (trailing, anywhere):
        assert np.array_equal(d.travel_time, plain.travel_time) and np.array_equal(d.due, plain.due)
    d = read_instance(DATA / "tsptw-comments.txt", vehicles=2, capacity=3)
    assert d.name == "tsptw-comments" and d.num_customers == 3
    assert d.travel_time[2].tolist() == [17, 12, 0, 9] and d.ready.tolist() == [0, 5, 0, 10]
    assert detect_format((DATA / "tsptw-comments.txt").read_text()) == "tsptw"


def test_tsptw_comment_lines_keep_line_numbers() -> None:
    """Errors after comment lines still name the line of the file."""
    with pytest.raises(InstanceFormatError, match=r"c.txt, line 5: expected a number, found 'abc'"):
        parse_tsptw("# one\n3\n0 5 7\n# two\n15 10 abc\n17 12 10\n0 100\n5 30\n0 50\n", source="c.txt")
    with pytest.raises(InstanceFormatError, match=r"c.txt, line 9: unexpected content"):
        parse_tsptw(TSPTW + "# fine\n1 2\n", vehicles=1, capacity=1, source="c.txt")


def test_tsptw_needs_fleet() -> None:
    """TSPTW files have no fleet: vehicles and capacity are required."""
    with pytest.raises(InputError, match="give vehicles and capacity"):
        parse_tsptw(TSPTW)
    with pytest.raises(InputError, match="give capacity"):
        parse_tsptw(TSPTW, vehicles=2)


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("", None, "empty file"),
        ("x\n", 1, "number of nodes"),
        ("3\n0 5 7\n15 10\n17 12 10\n0 100\n5 30\n0 50\n", 3, "matrix row 1 has 2 entries"),
        ("3\n0 5 7\n15 10 abc\n17 12 10\n0 100\n5 30\n0 50\n", 3, "expected a number, found 'abc'"),
        ("3\n0 5 7\n15 10 12\n17 12 10\n0 100\n50 30\n0 50\n", 6, "customer 1: ready time 50 is after due time 30"),
        ("3\n0 5 7\n15 10 12\n17 12 10\n0 100\n5 30\n", 6, "file ends early"),
        ("3\n0 5 7\n15 10 12\n17 12 10\n0 100\n5 30\n0 50\n1 2\n", 8, "unexpected content"),
    ],
)
def test_tsptw_errors(text: str, line: int | None, message: str) -> None:
    """Malformed TSPTW text gives one error naming the file and the line."""
    with pytest.raises(InstanceFormatError, match=message) as info:
        parse_tsptw(text, vehicles=1, capacity=9, source="bad.txt")
    where = f"bad.txt, line {line}:" if line else "bad.txt:"
    assert str(info.value).startswith(where)


def test_negative_matrix_entry_names_file() -> None:
    """Value errors found by the problem data still name the file."""
    with pytest.raises(InputError, match=r"bad.txt: travel_time: entry from node 1 to node 2 is -12"):
        parse_tsptw(TSPTW.replace("15 10 12", "15 10 -12"), vehicles=1, capacity=9, source="bad.txt")


def test_parse_solomon() -> None:
    """Euclidean unrounded travel times, fleet and ids from the file."""
    d = parse_solomon(SOLOMON)
    assert d.name == "TINY" and d.num_vehicles == 2 and d.capacity[0] == 30
    assert d.node_ids.tolist() == [0, 5, 9]  # type: ignore[union-attr]
    assert d.travel_time[0, 1] == 5.0 and d.travel_time[1, 2] == pytest.approx(np.sqrt(18))
    assert d.service_time.tolist() == [0, 10, 10] and d.demand.tolist() == [0, 10, 20]
    assert d.coordinates is not None


def test_solomon_rounding_and_overrides() -> None:
    """Rounding is explicit; vehicles and capacity override the file."""
    d = parse_solomon(SOLOMON, rounding="truncate", decimals=1, vehicles=5, capacity=40)
    assert d.travel_time[1, 2] == 4.2 and d.num_vehicles == 5 and d.capacity[0] == 40
    assert parse_solomon(SOLOMON, rounding="round", decimals=0).travel_time[1, 2] == 4.0
    with pytest.raises(InputError, match="decimals"):
        parse_solomon(SOLOMON, rounding="round")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (SOLOMON.replace("VEHICLE", "VEHICLES_MISSING").replace("CUSTOMER", "X"), "expected 'VEHICLE'"),
        (SOLOMON.replace("  2         30", "  2"), "expected 'number capacity'"),
        (SOLOMON.replace("    9      0          1         20", "    9      0          1"), "expected 7 columns"),
        (SOLOMON.replace("2         40", "50         40"), "customer 5: ready time 50 is after due time 40"),
        (SOLOMON.replace(" 20          0 ", " 99          0 "), "demand 99 exceeds every vehicle capacity"),
    ],
)
def test_solomon_errors(text: str, message: str) -> None:
    """Malformed Solomon text gives one clear error naming the file."""
    with pytest.raises(InputError, match=message) as info:
        parse_solomon(text, source="s.txt")
    assert str(info.value).startswith("s.txt")


def test_detect_format() -> None:
    """Format detection by content."""
    assert detect_format(TSPTW) == "tsptw"
    assert detect_format(SOLOMON) == "solomon"
    assert detect_format('{"nodes": []}') == "json"
    with pytest.raises(InputError, match="cannot tell the format"):
        detect_format("hello world\n")


def test_read_bundled_files() -> None:
    """Every bundled RC2 file reads; sizes match the benchmark README."""
    files = sorted(PB_DIR.glob("rc_*.txt"))
    assert len(files) == 30
    sizes = {f.name: read_instance(f, vehicles=6, capacity=10).num_customers for f in files}
    assert sizes["rc_205.1.txt"] == 13 and sizes["rc_204.1.txt"] == 45
    for f in sorted(SOLOMON_DIR.glob("RC20*.txt")):
        d = read_instance(f)
        assert d.num_customers == 100 and d.capacity[0] == 1000 and d.num_vehicles == 25


def test_read_errors(tmp_path: Path) -> None:
    """Missing files and unknown formats are input errors."""
    with pytest.raises(InputError, match="no such file"):
        read_instance(tmp_path / "nope.txt")
    with pytest.raises(InputError, match="is a directory"):
        read_instance(tmp_path)
    with pytest.raises(InputError, match="format 'xml'"):
        read_instance(PB_DIR / "rc_207.4.txt", "xml")
