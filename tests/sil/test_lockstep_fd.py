"""Lock-step on the CAN FD matrix (dbc/foreign_fd/): the reference TCU in its own process gets
and sends FD frames with BRS, 16-64 bytes and container frames through the protocol, and the
run is the in-process run byte for byte."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path

from hil.resources import dbc_dir
from hil.scenario import RunOptions, load_scenario, run_scenario

from .conftest import SCENARIOS, hil_tcu_argv

Start = Callable[[list[str]], subprocess.Popen[str]]
FD_MAP = dbc_dir() / "foreign_fd" / "fdx_map.yaml"
FD_TCU_MAP = dbc_dir() / "foreign_fd" / "fdx_tcu_map.yaml"


def test_the_fd_matrix_in_lock_step_equals_the_in_process_run(
    address: str, start_process: Start, tmp_path: Path
) -> None:
    tcu = start_process(hil_tcu_argv(address, "--tcu-map", str(FD_TCU_MAP)))
    path = SCENARIOS / "launch_and_shift.yaml"
    scenario = load_scenario(path, signal_map=FD_MAP, tcu_map=FD_TCU_MAP, tcu="external")
    lockstep = run_scenario(scenario, tmp_path / "lockstep", RunOptions(plots=False, sil=address))
    _, tcu_err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, tcu_err
    reference = run_scenario(
        load_scenario(path, signal_map=FD_MAP, tcu_map=FD_TCU_MAP),
        tmp_path / "ref",
        RunOptions(plots=False),
    )
    assert reference.passed
    assert lockstep.metrics == reference.metrics and lockstep.frames == reference.frames
    for name in ("can.blf", "trace.csv", "events.csv"):
        assert (tmp_path / "lockstep" / name).read_bytes() == (tmp_path / "ref" / name).read_bytes()
