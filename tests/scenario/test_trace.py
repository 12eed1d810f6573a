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
