"""UDS in lock-step: the bench reads and clears the DTCs of ``hil tcu --sil`` in its own
process, in virtual time, with the very exchanges (requests, responses, latencies) and frames of
the in-process run."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from hil.scenario import RunOptions, load_scenario, run_scenario
from tests.sil.conftest import hil_env, hil_tcu_argv

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "diagnostics" / "clear_and_heal.yaml"


@pytest.fixture
def address() -> Iterator[str]:
    folder = Path(tempfile.mkdtemp(prefix="uds-sil-", dir="/tmp"))  # a short socket path
    yield f"unix:{folder / 'tcu.sock'}"
    shutil.rmtree(folder, ignore_errors=True)


def test_read_and_clear_dtcs_of_hil_tcu_in_lock_step(address: str, tmp_path: Path) -> None:
    tcu = subprocess.Popen(
        hil_tcu_argv(address),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=hil_env(),
        cwd=ROOT,
    )
    try:
        lockstep = run_scenario(
            # hil tcu is the reference TCU: its description resolves the checks as in-process
            load_scenario(SCENARIO, tcu="external", tcu_description="builtin:reference"),
            tmp_path / "lockstep",
            RunOptions(plots=False, sil=address),
        )
        _, err = tcu.communicate(timeout=60)
    finally:
        if tcu.poll() is None:
            tcu.kill()
            tcu.communicate()
    assert tcu.returncode == 0, err
    assert lockstep.timing["mode"] == "virtual"
    assert lockstep.passed, [(m.name, m.detail) for m in lockstep.failed_checks]
    clear = next(x for x in lockstep.uds_exchanges if x.label == "clear")
    assert clear.final == bytes((0x54,)) and clear.pending_count == 1
    reference = run_scenario(load_scenario(SCENARIO), tmp_path / "ref", RunOptions(plots=False))
    assert [(x.request, x.responses) for x in lockstep.uds_exchanges] == [
        (x.request, x.responses) for x in reference.uds_exchanges
    ]
    for name in ("can.blf", "events.csv"):
        assert (tmp_path / "lockstep" / name).read_bytes() == (tmp_path / "ref" / name).read_bytes()
