"""Reruns are byte-identical: three lock-step runs of launch_and_shift against the same external
TCU (the reference one in its own process, and the C example) give the same summary metrics,
frame counts and CAN log, timestamps included."""

from __future__ import annotations

import hashlib
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from hil.scenario import RunOptions, load_scenario, run_scenario

from .conftest import SCENARIOS, hil_tcu_argv

Start = Callable[[list[str]], subprocess.Popen[str]]


@pytest.mark.parametrize("tcu", ["hil tcu --sil", "c_tcu"])
def test_three_runs_in_a_row_are_byte_identical(
    tcu: str, request: pytest.FixtureRequest, address: str, start_process: Start, tmp_path: Path
) -> None:
    argv = (
        hil_tcu_argv(address)
        if tcu == "hil tcu --sil"
        else [str(request.getfixturevalue("c_tcu")), "--sil", address]
    )
    scenario = load_scenario(SCENARIOS / "launch_and_shift.yaml", tcu="external")
    runs = []
    for i in range(3):
        process = start_process(argv)
        result = run_scenario(scenario, tmp_path / f"run{i}", RunOptions(plots=False, sil=address))
        assert process.wait(timeout=60) == 0
        assert result.aborted is None
        blf = hashlib.sha256((tmp_path / f"run{i}" / "can.blf").read_bytes()).hexdigest()
        runs.append((result.metrics, result.frames, blf))
    assert runs[0][0]["shifts"], "the TCU did not drive"
    assert runs[1] == runs[0] and runs[2] == runs[0]
