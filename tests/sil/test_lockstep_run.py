"""launch_and_shift in lock-step against the reference TCU in its own process (`hil tcu --sil`):
the verdict, and the same frames, log and metrics as the in-process run, byte for byte."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from hil.scenario import RunOptions, load_scenario, run_scenario

from .conftest import SCENARIOS, hil_tcu_argv

Start = Callable[[list[str]], subprocess.Popen[str]]


def test_reference_tcu_in_its_own_process_equals_the_in_process_run(
    address: str, start_process: Start, tmp_path: Path
) -> None:
    tcu = start_process(hil_tcu_argv(address))  # the TCU first: it retries until the bench is up
    scenario = load_scenario(SCENARIOS / "launch_and_shift.yaml", tcu="external")
    lockstep = run_scenario(scenario, tmp_path / "lockstep", RunOptions(plots=False, sil=address))
    _, tcu_err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, tcu_err
    assert "bench ended the run at t = 10.000 s" in tcu_err

    reference = run_scenario(
        load_scenario(SCENARIOS / "launch_and_shift.yaml"),
        tmp_path / "ref",
        RunOptions(plots=False),
    )
    assert lockstep.passed, [m.name for m in lockstep.failed_checks]
    assert lockstep.timing["mode"] == "virtual"
    assert lockstep.timing["lockstep"]["steps"] == 1_000  # its 10 ms grid: a STEP per cycle
    assert lockstep.metrics == reference.metrics
    assert lockstep.frames == reference.frames
    for name in ("can.blf", "trace.csv", "events.csv"):
        assert (tmp_path / "lockstep" / name).read_bytes() == (tmp_path / "ref" / name).read_bytes()


def test_hil_run_cli_with_the_bench_first(
    address: str, start_process: Start, tmp_path: Path
) -> None:
    out = tmp_path / "run"
    bench = start_process(
        [
            sys.executable,
            "-m",
            "hil",
            "run",
            str(SCENARIOS / "launch_and_shift.yaml"),
            "--tcu",
            "external",
            "--sil",
            address,
            "--tcu-description",  # the client is the reference TCU: judge it by its own
            "builtin:reference",
            "--out",
            str(out),
            "--no-plots",
        ]
    )
    assert bench.stderr is not None
    line = bench.stderr.readline()  # the bench says when it listens: then start the TCU
    assert line.startswith("hil run: waiting for the external TCU on " + address), line
    tcu = start_process(hil_tcu_argv(address))
    stdout, stderr = bench.communicate(timeout=120)
    tcu.communicate(timeout=60)
    assert bench.returncode == 0, stdout + stderr
    assert tcu.returncode == 0
    assert "PASSED" in stdout and "TCU external" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] and summary["timing"]["mode"] == "virtual"
    assert not Path(address.removeprefix("unix:")).exists()  # the socket file is cleaned up
