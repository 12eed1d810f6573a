"""UDS in scenarios: timeline requests, checks that pass and checks that fail naming the DTC
and the status seen, reports (events.csv, summary.json, BLF), bad input, determinism."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import can
import pytest

from hil.cli import main
from hil.scenario.loader import load_scenario_text
from hil.scenario.runner import RunOptions, run_scenario

ROOT = Path(__file__).resolve().parents[2]

DRIVE = """
scenario: uds_probe
duration_s: 4
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
  - {at_s: 3.5, uds: read_dtcs, mask: 0xFF, label: all}
  - {at_s: 3.6, uds: read_did, did: [gear, software_version], label: gear and version}
faults:
  - {can: stop, message: ESP_WHEELS, start_s: 2.0, duration_s: 0.5, label: wheels lost}
checks:
"""


def _run(text: str, tmp_path: Path, name: str = "run"):  # type: ignore[no-untyped-def]
    scenario = load_scenario_text(text, tmp_path / "scenario.yaml")
    (tmp_path / "scenario.yaml").write_text(text)
    return run_scenario(scenario, tmp_path / name, RunOptions(plots=False))


def test_checks_pass_and_reports_carry_every_exchange(tmp_path: Path) -> None:
    text = (
        DRIVE
        + """
  - name: set
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: wheels lost
    within_ms: 300
    poll_ms: 20
  - name: gear
    uds_did: gear
    field: actual
    stat: max
    at_least: 1
    from_s: 3.0
  - {name: all read, uds_response: all, positive: true}
"""
    )
    result = _run(text, tmp_path)
    by_name = {m.name: m for m in result.checks}
    assert all(m.passed for m in by_name.values() if m.name in ("set", "gear", "all read"))
    assert 50 <= (by_name["set"].value or 0) <= 200  # debounce 50 ms after a 60 ms timeout
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    dtcs = summary["diagnostics"]["dtcs_read"]
    wheels = [d for d in dtcs if d["name"] == "WHEEL_SPEED_MSG_LOST"]
    assert wheels and wheels[0]["code"] == "U0121-87" and wheels[0]["first_status"] == "0x2F"
    assert "confirmedDTC" in wheels[0]["last_status_bits"]
    assert wheels[0]["fault_class"] == "WHEEL_SPEED_MSG_LOST"  # as the description says
    with (tmp_path / "run" / "events.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["message"].startswith("UDS")]
    assert len(rows) == summary["diagnostics"]["exchanges"] == len(result.uds_exchanges)
    gear = next(r for r in rows if r["message"] == "UDS gear and version")
    assert gear["request"] == "22 01 02 F1 95" and gear["response"].startswith("62 01 02")
    assert float(gear["latency_ms"]) <= 50.0
    # the BLF holds every UDS frame both ways; none counted as rejected or foreign
    log = list(can.BLFReader(tmp_path / "run" / "can.blf"))
    requests = [m for m in log if m.arbitration_id == 0x7E1 and not m.is_rx]
    responses = [m for m in log if m.arbitration_id == 0x7E9 and m.is_rx]
    assert len(requests) >= len(rows) and len(responses) >= len(rows)
    vehicle = summary["frames"]["vehicle"]
    assert vehicle["diagnostic"] == len(responses) and vehicle["rejected"] == 0
    assert vehicle["foreign"] == 0


def test_failed_dtc_checks_name_the_dtc_and_the_status_seen(tmp_path: Path) -> None:
    text = (
        DRIVE
        + """
  - name: wrong status
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: warningIndicatorRequested
    from_s: 2.0
  - name: must not be set
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: confirmedDTC
    reported: false
    from_s: 2.0
  - name: never set
    uds_dtc: CLUTCH1_SLIP
    from_s: 1.0
  - name: any
    uds_dtc: any
    status: confirmedDTC
    reported: false
  - name: bad snapshot
    uds_dtc: WHEEL_SPEED_MSG_LOST
    from_s: 2.0
    snapshot: {gear.actual: [5, 6]}
  - {name: DID limit, uds_did: dtc_count, equals: 7, from_s: 3.0}
  - {name: wrong NRC expected, uds_response: all, nrc: 0x31}
"""
    )
    result = _run(text, tmp_path)
    m = {c.name: c for c in result.checks}
    assert not result.passed
    assert not m["wrong status"].passed
    assert (
        "U0121-87 (0xC12187) WHEEL_SPEED_MSG_LOST never reported with 0x80"
        in m["wrong status"].detail
    )
    assert "last status seen 0x2" in m["wrong status"].detail
    assert not m["must not be set"].passed
    assert "WHEEL_SPEED_MSG_LOST reported with status 0x2F" in m["must not be set"].detail
    assert not m["never set"].passed and "not reported at all" in m["never set"].detail
    assert not m["any"].passed and "WHEEL_SPEED_MSG_LOST reported" in m["any"].detail
    assert not m["bad snapshot"].passed and "snapshot gear.actual" in m["bad snapshot"].detail
    assert not m["DID limit"].passed and m["DID limit"].value == 1.0
    assert not m["wrong NRC expected"].passed and m["wrong NRC expected"].detail == "positive"
    junit = (tmp_path / "run" / "junit.xml").read_text()
    assert "WHEEL_SPEED_MSG_LOST" in junit


def test_uds_runs_are_deterministic(tmp_path: Path) -> None:
    text = (
        DRIVE
        + """
  - {name: set, uds_dtc: WHEEL_SPEED_MSG_LOST, from_s: 2.0}
"""
    )
    first = _run(text, tmp_path, "a")
    second = _run(text, tmp_path, "b")
    assert first.passed and second.passed
    assert (tmp_path / "a" / "can.blf").read_bytes() == (tmp_path / "b" / "can.blf").read_bytes()
    assert (tmp_path / "a" / "events.csv").read_bytes() == (
        tmp_path / "b" / "events.csv"
    ).read_bytes()


BAD = [
    ("  - {at_s: 1.0, uds: read_dtc}\n", "'read_dtc' is not one of raw, read_dtcs"),
    ("  - {at_s: 1.0, uds: read_did, did: 0xZZ12}\n", "is not hex"),
    ("  - {at_s: 1.0, uds: read_did, did: '12GZ'}\n", "DID '12GZ' is not hex"),
    ("  - {at_s: 1.0, uds: raw, hex: '19 0'}\n", "not a whole number of hex bytes"),
    ("  - {at_s: 1.0, uds: read_dtcs, mask: [confirmed, loud]}\n", "unknown DTC status bit 'loud'"),
    ("  - {at_s: 1.0, uds: read_snapshot, dtc: NO_SUCH}\n", "'NO_SUCH' is not a DTC name"),
    ("  - {at_s: 1.0, uds: session, session: sleepy}\n", "'sleepy' is not one of"),
    ("  - {at_s: 1.0, uds: clear, mask: 1}\n", "unknown key 'mask'"),
]


@pytest.mark.parametrize(("entry", "expected"), BAD)
def test_bad_uds_timeline_entries(
    entry: str, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("scenario: bad\nduration_s: 2\ntimeline:\n" + entry)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and expected in err[0], err
    assert not (tmp_path / "out").exists()


BAD_CHECKS = [
    ("", "  - {uds_did: 0xQQ, equals: 1}\n", "is not hex"),
    ("", "  - {uds_response: nothing, positive: true}\n", "no timeline UDS request labelled"),
    ("", "  - {uds_dtc: CLUTCH1_SLIP, status: 0}\n", "no bit set"),
    ("", "  - {uds_dtc: CLUTCH1_SLIP, after: gear == 1}\n", "not after:"),
    ("diagnostics: {request_id: 0x900}\n", "  - {uds_dtc: CLUTCH1_SLIP}\n", "not a 11-bit id"),
    ("diagnostics: {bus: chassis}\n", "  - {uds_dtc: CLUTCH1_SLIP}\n", "no bus named 'chassis'"),
]


@pytest.mark.parametrize(("top", "check", "expected"), BAD_CHECKS)
def test_bad_uds_checks(
    top: str, check: str, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(f"scenario: bad\nduration_s: 2\n{top}checks:\n{check}")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and expected in err[0], err


def test_a_scenario_may_move_the_diagnostics_address(tmp_path: Path) -> None:
    """The bench's tester on other ids finds no server there: the request times out (the
    reference TCU keeps the contract's ids), and nothing crashes or is counted as garbage."""
    text = """
scenario: moved
duration_s: 2
diagnostics: {request_id: 0x7E0, response_id: 0x7E8, functional_id: 0x7DF}
timeline:
  - {at_s: 0.5, uds: read_dtcs, label: read}
checks:
  - {uds_response: read, positive: true}
"""
    result = _run(text, tmp_path)
    (exchange,) = result.uds_exchanges
    assert exchange.outcome == "timeout" and exchange.request == bytes((0x19, 0x02, 0x2F))
    assert not result.passed
    log = list(can.BLFReader(tmp_path / "run" / "can.blf"))
    assert [m.arbitration_id for m in log if m.arbitration_id in (0x7E0, 0x7E1)] == [0x7E0]


def test_switching_the_ignition_needs_a_map_that_sends_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(
        "scenario: bad\nduration_s: 2\nsignal_map: "
        f"{ROOT / 'dbc' / 'foreign' / 'mqb_map.yaml'}\n"
        "timeline:\n  - {at_s: 1.0, ignition: off}\n"
    )
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sends no terminal 15" in err[0], err
