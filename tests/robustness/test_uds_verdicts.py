"""UDS verdicts bound to what they judge: a snapshot check to its own read, P2 to the
response's first frame (not the server's flow control), and no segmented functional request."""

from __future__ import annotations

from pathlib import Path

import can
import pytest

from hil.cli import main
from hil.scenario.loader import load_scenario_text
from hil.scenario.runner import RunOptions, run_scenario
from hil.uds.addressing import DEFAULT_ADDRESSING
from hil.uds.tester import UdsTester

ROOT = Path(__file__).resolve().parents[2]
CLEAR_AND_HEAL = ROOT / "scenarios" / "diagnostics" / "clear_and_heal.yaml"
EIGHT_DIDS = (
    "[vehicle_speed, engine_speed, gear, clutch_temperatures, clutch_kiss_points, dtc_count, "
    "calibration, software_version]"
)


def _run(text: str, tmp_path: Path):  # type: ignore[no-untyped-def]
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return run_scenario(load_scenario_text(text, path), tmp_path / "run", RunOptions(plots=False))


def test_a_snapshot_read_after_the_clear_does_not_judge_the_snapshot_check(
    tmp_path: Path,
) -> None:
    """The check reads the snapshot once its DTC is reported; a timeline read after the clear
    (no record any more) answers another question and must not turn the check red."""
    text = CLEAR_AND_HEAL.read_text()
    anchor = "  - {at_s: 8.0, uds: read_dtcs, label: after clear}\n"
    assert anchor in text
    text = text.replace(
        anchor,
        anchor + "  - {at_s: 8.5, uds: read_snapshot, dtc: WHEEL_SPEED_MSG_LOST, label: late}\n",
    )
    result = _run(text, tmp_path)
    by_name = {m.name: m for m in result.checks}
    snapshot = by_name["DTC set, failed and confirmed"]
    assert snapshot.passed, snapshot.detail
    assert "snapshot gear.actual" in snapshot.detail
    assert all(m.passed for m in result.checks), [m.detail for m in result.checks if not m.passed]
    late = [e for e in result.uds_exchanges if e.label == "late"]
    assert len(late) == 1 and late[0].outcome == "positive"  # the late read did happen


def test_latency_of_a_segmented_request_is_measured_to_the_response(tmp_path: Path) -> None:
    """A 17-byte request (first frame, the TCU's flow control, consecutive frames): P2 runs
    from the request's last frame to the response's first frame, as the BLF shows them."""
    text = f"""
scenario: segmented
duration_s: 1.5
timeline:
  - {{at_s: 0.0, selector: D, brake_pressure_bar: 30}}
  - {{at_s: 1.0, uds: read_did, did: {EIGHT_DIDS}, label: eight}}
checks:
  - {{name: eight within P2, uds_response: eight, timing: p2}}
"""
    result = _run(text, tmp_path)
    (exchange,) = [e for e in result.uds_exchanges if e.label == "eight"]
    assert len(exchange.request) == 17 and exchange.outcome == "positive"
    log = list(can.BLFReader(tmp_path / "run" / "can.blf"))
    request = [m for m in log if m.arbitration_id == 0x7E1 and m.data[0] >> 4 in (0x1, 0x2)]
    flow_control = [m for m in log if m.arbitration_id == 0x7E9 and m.data[0] >> 4 == 0x3]
    first = [m for m in log if m.arbitration_id == 0x7E9 and m.data[0] >> 4 in (0x0, 0x1)]
    assert request and flow_control and first
    expected_ms = (first[0].timestamp - request[-1].timestamp) * 1e3
    assert first[0].timestamp > flow_control[0].timestamp
    assert expected_ms > 1.0  # the TCU answers a cycle later: the old reading was 0.000
    assert exchange.latency_ms == pytest.approx(expected_ms, abs=1e-3)
    check = next(m for m in result.checks if m.name == "eight within P2")
    assert check.value == pytest.approx(expected_ms, abs=1e-3)


def test_a_segmented_functional_request_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        f"""scenario: functional
duration_s: 1
timeline:
  - {{at_s: 0.0, selector: D}}
  - {{at_s: 0.5, uds: read_did, did: {EIGHT_DIDS}, functional: true}}
"""
    )
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert f"{path}: line 5" in err[0] and "single frame" in err[0] and "17 bytes" in err[0]
    assert not out.exists()


def test_the_tester_refuses_a_segmented_functional_request() -> None:
    tester = UdsTester(DEFAULT_ADDRESSING, lambda msg: None, lambda: 0)
    tester.submit(bytes(7), functional=True)  # 7 bytes: one single frame
    with pytest.raises(ValueError, match="single frame"):
        tester.submit(bytes(8), functional=True)


WRITE = """scenario: write
duration_s: 1
timeline:
  - {{at_s: 0.0, selector: D}}
  - {{at_s: 0.1, uds: session, session: extended}}
  - {{at_s: 0.5, uds: write_did, did: {did}, value: {value}, label: w}}
checks:
  - {{name: written, uds_response: w, positive: true}}
"""


@pytest.mark.parametrize(
    ("did", "value", "expected"),
    [
        ("calibration", "300", "300 Nm is outside DID 0x0110 creep_torque's range [0, 100] Nm"),
        ("calibration", "-5", "-5 Nm is outside DID 0x0110 creep_torque's range [0, 100]"),
        ("calibration", "35.7", "35.7 Nm is not a step of DID 0x0110 creep_torque's resolution"),
        ("calibration", "1.0e+300", "out of range"),
        ("gear", "1", "DID 0x0102 gear has 2 fields"),
        ("software_version", "1", "write_did needs a numeric DID of the description"),
    ],
)
def test_write_did_values_the_did_cannot_carry_are_bad_input(
    did: str, value: str, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(WRITE.format(did=did, value=value))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: line 6: "), err
    assert expected in err[0], err
    assert not out.exists()


def test_write_did_sends_a_value_in_range_exactly(tmp_path: Path) -> None:
    text = WRITE.format(did="calibration", value="35")
    result = _run(text, tmp_path)
    (exchange,) = [e for e in result.uds_exchanges if e.label == "w"]
    assert exchange.request == bytes((0x2E, 0x01, 0x10, 35)) and exchange.outcome == "positive"
