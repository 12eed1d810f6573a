"""``--trace-format mf4``: trace.mf4 beside trace.csv, the same numbers, the same bytes on a
rerun."""

from __future__ import annotations

import csv
import hashlib
from pathlib import Path

import asammdf
import numpy as np

from hil.recorder import VIRTUAL_EPOCH_S
from hil.resources import scenarios_dir
from hil.scenario import RunOptions, load_scenario, run_scenario


def test_the_mf4_trace_holds_the_csv_trace(tmp_path: Path) -> None:
    digests = []
    for run in range(2):
        out = tmp_path / f"run{run}"
        scenario = load_scenario(scenarios_dir() / "launch_and_shift.yaml")
        result = run_scenario(scenario, out, RunOptions(plots=False, trace_format="mf4"))
        assert result.passed and "trace.mf4" in result.files
        digests.append(hashlib.sha256((out / "trace.mf4").read_bytes()).hexdigest())
    assert digests[0] == digests[1]
    with (tmp_path / "run0" / "trace.csv").open() as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    with asammdf.MDF(tmp_path / "run0" / "trace.mf4") as mdf:
        assert mdf.header.start_time.timestamp() == VIRTUAL_EPOCH_S
        for i, name in enumerate(header[1:], start=1):
            signal = mdf.get(name)
            assert np.array_equal(signal.timestamps, body[:, 0]), name
            assert np.array_equal(signal.samples, body[:, i], equal_nan=True), name
