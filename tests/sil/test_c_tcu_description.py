"""examples/c_tcu/tcu_description.yaml says what the C example TCU does: it loads, and its DTC
numbers, 16-bit status codes, debounce times and DIDs are the ones compiled into tcu.c (read from
the C source, so a change on one side without the other fails here); and the library's UDS
scenarios judge the C TCU through it, every check applicable and passed."""

from __future__ import annotations

import re
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from hil.description.loader import load_description
from hil.scenario import RunOptions, load_scenario, run_scenario

from .conftest import C_TCU_DIR, SCENARIOS

Start = Callable[[list[str]], subprocess.Popen[str]]

DESCRIPTION = C_TCU_DIR / "tcu_description.yaml"
SOURCE = (C_TCU_DIR / "tcu.c").read_text(encoding="utf-8")


def _table(name: str) -> str:
    match = re.search(rf"{name}\[[^\]]*\] = \{{(.*?)\n\}};", SOURCE, re.S)
    assert match, name
    return match.group(1)


def _dtcs_in_c() -> dict[int, int]:
    """DTC number -> status code, from tcu.c's DTCS table, in its order."""
    dtcs: dict[int, int] = {}
    for hi, ftb in re.findall(r"NET\(0x([0-9A-F]{2}), 0x([0-9A-F]{2})\)", _table("DTCS")):
        dtcs[0xD50000 | int(hi, 16) << 8 | int(ftb, 16)] = int(hi + ftb, 16)
    for number, code in re.findall(r"\{0x([0-9A-F]{6})u, 0x([0-9A-F]{4})u,", _table("DTCS")):
        dtcs[int(number, 16)] = int(code, 16)
    return dtcs


def test_the_description_loads() -> None:
    d = load_description(DESCRIPTION)
    assert d.name == "c_tcu example"
    assert d.diagnostics is not None
    assert d.limp_home == "hold_gear" and "limp_home" in d.capabilities
    assert "traction_control" not in d.capabilities


def test_its_dtcs_are_the_ones_tcu_c_sets() -> None:
    d = load_description(DESCRIPTION)
    assert d.diagnostics is not None
    declared = {e.number: e.status_code for e in d.diagnostics.dtcs}
    assert declared == _dtcs_in_c()
    # none is the reference's
    reference = load_description("builtin:reference")
    assert reference.diagnostics is not None
    assert not set(declared) & {e.number for e in reference.diagnostics.dtcs}
    # a missing and an invalid DTC per message, both of the message's class, debounced by its
    # timeout (RX_TIMEOUT_S, in the order of the table)
    values = re.sub(r"/\*.*?\*/", "", _table("RX_TIMEOUT_S"), flags=re.S)
    timeouts = [float(x) for x in re.findall(r"[0-9.]+", values)]
    network = [e for e in d.diagnostics.dtcs if e.number >> 16 == 0xD5]
    assert len(network) == 2 * len(timeouts)
    for i, e in enumerate(network):
        assert e.debounce_ms == timeouts[i // 2] * 1000, e
        assert e.fault_class == network[i ^ 1].fault_class


def test_its_dids_are_the_ones_tcu_c_serves() -> None:
    d = load_description(DESCRIPTION)
    assert d.diagnostics is not None
    in_c = {int(x, 16) for x in re.findall(r"#define DID_\w+ 0x([0-9A-F]{4})u", SOURCE)}
    assert {e.did for e in d.diagnostics.dids} == in_c
    reference = load_description("builtin:reference")
    assert reference.diagnostics is not None
    assert not in_c & {e.did for e in reference.diagnostics.dids}
    snapshot = re.search(r"SNAPSHOT_RECORD 0x([0-9A-F]{2})u", (C_TCU_DIR / "uds.h").read_text())
    assert snapshot and set(d.diagnostics.snapshots) == {int(snapshot.group(1), 16)}
    calibration = d.did("creep_torque")
    assert calibration is not None and calibration.writable
    assert calibration.write_sessions == frozenset({0x03})


@pytest.mark.parametrize(
    "name",
    [
        "diagnostics/session_and_nrc",
        "diagnostics/aging_over_ignition_cycles",
        "diagnostics/clear_and_heal",
        "diagnostics/debounce",
        "faults/brake_skip_counter",
        "faults/temps_delay",
    ],
)
def test_library_scenarios_judge_the_c_tcu_through_its_description(
    name: str, c_tcu: Path, address: str, start_process: Start, tmp_path: Path
) -> None:
    """The library's UDS scenarios, written in the vocabulary, find the C TCU's own DTCs, DIDs,
    calibration DID, snapshot layout, debounce, heal and aging through its description: every
    check applies and passes."""
    tcu = start_process([str(c_tcu), "--sil", address])
    scenario = load_scenario(
        SCENARIOS / f"{name}.yaml", tcu="external", tcu_description=DESCRIPTION
    )
    result = run_scenario(scenario, tmp_path / "run", RunOptions(plots=False, sil=address))
    _, err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, err
    assert result.aborted is None
    outcomes = {
        c.name: "passed" if c.passed else ("n/a" if c.passed is None else "failed")
        for c in result.checks
    }
    assert set(outcomes.values()) == {"passed"}, outcomes
    assert result.passed
