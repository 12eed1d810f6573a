"""The C example TCU's own diagnostics in lock-step: its fault memory in its own numbering (U1505-81
for a corrupt ESP_BRAKE, not the reference's U0129-87), its own DIDs, snapshot and extended data
over multi-frame ISO-TP, sessions and the NRCs of ISO 14229-1, and the 16-bit code TCU_STATUS
shows."""

from __future__ import annotations

import csv
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from hil.scenario import RunOptions, load_scenario, run_scenario

from .conftest import C_TCU_DESCRIPTION, SCENARIOS

Start = Callable[[list[str]], subprocess.Popen[str]]

SCENARIO = """\
scenario: c_tcu_uds
duration_s: 9
tcu: {type: external}
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.5, uds: raw, hex: "2E FD 20 23", label: write in default}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
  - {at_s: 1.2, uds: raw, hex: "10 03", label: extended}
  - {at_s: 1.3, uds: raw, hex: "2E FD 20 23", label: write}
  - {at_s: 1.4, uds: raw, hex: "22 FD 20 F1 89", label: read back}
  - {at_s: 1.5, uds: raw, hex: "2E FD 20 FF", label: out of range}
  - {at_s: 1.6, uds: raw, hex: "31 01 02 03", label: routine}
  - {at_s: 1.7, uds: raw, hex: "19 03", label: sub-function}
  - {at_s: 1.8, uds: raw, hex: "22 01", label: length}
  - {at_s: 1.9, uds: raw, hex: "22 01 00", label: reference DID}
  - {at_s: 3.5, uds: raw, hex: "11 01", label: reset}
  - {at_s: 5.0, uds: raw, hex: "19 02 FF", label: dtcs}
  - {at_s: 5.1, uds: raw, hex: "19 04 D5 05 81 20", label: snapshot}
  - {at_s: 5.2, uds: raw, hex: "19 06 D5 05 81 FF", label: extended data}
  - {at_s: 5.3, uds: raw, hex: "22 FD 10 FD 11 FD 12 FD 15", label: dids}
  - {at_s: 8.0, uds: raw, hex: "14 FF FF FF", label: clear}
  - {at_s: 8.1, uds: raw, hex: "19 02 FF", label: after clear, functional: true}
faults:
  - can: skip_counter
    message: ESP_BRAKE
    step: 5
    start_s: 4.0
    duration_s: 2.0
    label: counter jumps
checks:
  - name: own DTC failed and confirmed
    uds_dtc: 0xD50581
    status: [testFailed, confirmedDTC]
    after_fault: counter jumps
    within_ms: 300
    poll_ms: 20
  - name: the status shows its code
    eventually: tcu_active_dtc == 0x0581
    after_fault: counter jumps
    within_ms: 300
  - name: healed
    always: tcu_active_dtc == 0
    from_s: 6.5
  - {uds_response: write in default, nrc: 0x7F}
  - {uds_response: extended, positive: true}
  - {uds_response: write, positive: true}
  - {uds_response: out of range, nrc: requestOutOfRange}
  - {uds_response: routine, nrc: serviceNotSupported}
  - {uds_response: sub-function, nrc: subFunctionNotSupported}
  - {uds_response: length, nrc: 0x13}
  - {uds_response: reference DID, nrc: 0x31}
  - {uds_response: reset, nrc: conditionsNotCorrect}
  - {uds_response: clear, positive: true}
"""


def _responses(run: Path) -> dict[str, str]:
    with (run / "events.csv").open(encoding="utf-8", newline="") as f:
        return {
            row["message"][4:]: row["response"]
            for row in csv.DictReader(f)
            if row["message"].startswith("UDS ")
        }


def test_c_tcu_serves_uds_on_its_own_numbers(
    c_tcu: Path, address: str, start_process: Start, tmp_path: Path
) -> None:
    path = tmp_path / "c_tcu_uds.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    tcu = start_process([str(c_tcu), "--sil", address])
    options = RunOptions(plots=False, sil=address)
    result = run_scenario(load_scenario(path), tmp_path / "run", options)
    _, err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, err
    assert [c.name for c in result.failed_checks] == []
    got = _responses(tmp_path / "run")
    # its own DTC, failed and confirmed; snapshot record 0x20: four DIDs, decoded by hand
    assert got["dtcs"] == "59 02 FF D5 05 81 2F"
    snap = bytes.fromhex(got["snapshot"])
    assert snap[:7] == bytes.fromhex("59 04 D5 05 81 2F 20") and snap[7] == 4
    assert snap[8:10] == b"\xfd\x10" and 15.0 < int.from_bytes(snap[10:12], "big") / 100 < 45.0
    assert snap[12:14] == b"\xfd\x11" and 1000 < int.from_bytes(snap[14:16], "big") < 4000
    assert snap[16:18] == b"\xfd\x12" and snap[18] >> 4 in (2, 3, 4)
    assert snap[19:21] == b"\xfd\x13" and len(snap) == 25
    # occurrence counter 1, aging counter 0
    assert got["extended data"] == "59 06 D5 05 81 2F 01 01 02 00"
    assert got["read back"] == "62 FD 20 23 F1 89 " + b"CTCU 1.1.0".hex(" ").upper()
    assert got["dids"].startswith("62 FD 10 ") and got["dids"].endswith(" FD 15 01")
    assert got["extended"] == "50 03 00 32 01 F4"  # P2 50 ms, P2* 5000 ms
    assert got["after clear"] == "59 02 FF"
    assert result.diagnostics is not None
    assert [d["dtc"] for d in result.diagnostics["dtcs_read"]] == ["0xD50581"]


@pytest.mark.parametrize(
    ("name", "dtc", "passing"),
    [
        # the clutch commands stop reaching the plant: clutch 1's pressure falls short of its
        # command and it slips although commanded locked, limp home, the engine held off its
        # limiter with nothing to drive
        (
            "faults/clutch_cmd_stop",
            "0x17A192 0x17A400",
            ["TCU leaves normal operation", "engine limited while the drive is lost"],
        ),
        ("faults/line_pressure_loss", "0x17A392", ["no clutch tie-up"]),
        # the ESP's speed frozen: blamed (it disagrees with wheels and output), the schedule
        # goes on (the controller shifts on the output speed)
        (
            "faults/vehicle_speed_frozen",
            "0x17C264",
            ["the schedule goes on (1-2, 2-3, 3-4)", "never limp home"],
        ),
        (
            "faults/wheel_speeds_stuck",
            "0x17C164",
            ["the ESP vehicle speed is not blamed (it agrees with the output speed)"],
        ),
        # shaft 1 reads high: limp home on the even shaft
        ("faults/shaft1_speed_offset", "0x17C364", ["drives on the even shaft only"]),
        # a weak clutch 2 slips in 2nd: limp home on the odd shaft
        ("faults/clutch2_weak", "0x17A500", ["drives on the odd shaft at the end"]),
        # clutch 1 holds no pressure: launch in 2nd on clutch 2
        (
            "faults/clutch1_stuck_open",
            "0x17A192",
            ["moving on clutch 2", "clutch 1 never transmits"],
        ),
        # 2nd does not engage: its fork is given up, 1-3 on one shaft
        ("faults/sync_fail_gear2", "0x17D371", ["second gear never drives", "third gear reached"]),
        # Shaft2Speed sends its Error code: the message is invalid, not missing
        ("faults/shaft2_speed_dropout", "0xD51181", ["no shift while the speed is missing"]),
    ],
)
def test_c_tcu_reports_faults_in_its_own_numbering(
    name: str,
    dtc: str,
    passing: list[str],
    c_tcu: Path,
    address: str,
    start_process: Start,
    tmp_path: Path,
) -> None:
    tcu = start_process([str(c_tcu), "--sil", address])
    scenario = load_scenario(
        SCENARIOS / f"{name}.yaml", tcu="external", tcu_description=C_TCU_DESCRIPTION
    )
    result = run_scenario(scenario, tmp_path / "run", RunOptions(plots=False, sil=address))
    _, err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, err
    assert result.diagnostics is not None
    assert [d["dtc"] for d in result.diagnostics["dtcs_read"]] == dtc.split()
    by_name = {c.name: c for c in result.checks}
    for check in passing:
        assert by_name[check].passed, check
