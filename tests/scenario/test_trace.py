"""The streaming trace writer."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hil.scenario.trace import TraceWriter


def test_rows_are_exact_in_time_and_readable_back(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    with TraceWriter(path, ["a", "b"], flush_interval_ns=10_000_000) as trace:
        trace.write(0, [1.5, 3])
        trace.write(10_000_000, [math.nan, -0.000123456789012])
        assert path.read_text().count("\n") == 3  # flushed at 10 ms, before the close
        trace.write(61_000_000_001, [1e12, 0])
    lines = path.read_text().splitlines()
    assert lines == [
        "time_s,a,b",
        "0.000000000,1.5,3",
        "0.010000000,nan,-0.000123456789",
        "61.000000001,1e+12,0",
    ]
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (3, 3) and math.isnan(data[1, 1])


def test_column_names_must_be_distinct(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        TraceWriter(tmp_path / "t.csv", ["a", "a"])


def test_a_row_has_the_bytes_of_the_text_format(tmp_path: Path) -> None:
    values = [-0.0, math.inf, -math.inf, True, 7, 2**53 + 1, 1e-300, 123456.78901234, -5e-7]
    path = tmp_path / "t.csv"
    with TraceWriter(path, [f"c{i}" for i in range(len(values))]) as trace:
        trace.write(1_500_000_000, values)
    row = path.read_bytes().splitlines()[1]
    text = ",".join("%.10g" % v for v in values)  # noqa: UP031  # the old text writer
    assert row == ("1.500000000," + text).encode()
    assert row.split(b",")[1:5] == [b"-0", b"inf", b"-inf", b"1"]
