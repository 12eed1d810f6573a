"""Every check kind resolves the library's vocabulary through a TCU description, and whatever
the description does not declare makes the check (or the scenario) not applicable, with the
missing declaration named.  Small descriptions written here; no run needed (resolution is pure).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from hil.description.loader import load_description
from hil.description.model import TcuDescription
from hil.errors import ScenarioError
from hil.scenario.applicability import Applicability, resolve
from hil.scenario.loader import load_scenario_text
from hil.scenario.model import ConditionCheck, Scenario
from hil.scenario.uds_checks import UdsDidCheck, UdsDtcCheck

ACME = """\
tcu_description: 1
name: acme
capabilities: [upshift, downshift]
status_fields: [gear_actual, limp_home{extra_fields}]
diagnostics:
  sessions: [0x01, 0x03]
  services:
    DiagnosticSessionControl: [0x01, 0x03]
    ReadDTCInformation: [0x02, 0x04]
    ReadDataByIdentifier: []
    WriteDataByIdentifier: []
    ClearDiagnosticInformation: []
  aging_cycles: 2
  dtcs:
    - {{number: 0xD51234, class: ENGINE_MSG_LOST, name: engine timeout, debounce_ms: 100,
        heal_ms: 500{code}}}
    - {{number: 0xD51235, class: ENGINE_MSG_LOST, name: engine CRC, debounce_ms: 40,
        heal_ms: 800}}
    - {{number: 0xD60001, class: WHEEL_SPEED_MSG_LOST, confirmation: "cycles:2",
        debounce_ms: 10}}
    - {{number: 0xD60002, class: BRAKE_MSG_LOST}}
  dids:
    - name: vehicle_speed
      did: 0x2010
      fields: [{{name: speed, type: uint16, scale: 0.0078125, unit: km/h}}]
    - name: gear
      did: 0x2011
      fields:
        - {{name: actual, type: bits, bits: 4}}
        - {{name: target, type: bits, bits: 4}}
    - name: software_version
      did: 0xF195
      fields: [{{name: version, type: ascii, length: 10}}]
    - name: idle_creep
      role: calibration
      did: 0x3100
      write_sessions: [0x03]
      fields: [{{name: torque, type: uint8, scale: 0.5, unit: Nm, min: 0, max: 80}}]
  snapshots:
    - {{record: 0x20, dids: [vehicle_speed, gear]}}
"""

HEAD = """\
scenario: probe
duration_s: 12
timeline:
  - {at_s: 0.0, selector: D}
  - {at_s: 3.0, ignition: off}
  - {at_s: 3.5, ignition: on}
  - {at_s: 5.0, ignition: off}
  - {at_s: 5.5, ignition: on}
  - {at_s: 7.0, ignition: off}
  - {at_s: 7.5, ignition: on}
faults:
  - {can: stop, message: ENG_1, start_s: 1.0, duration_s: 0.5, label: engine lost}
"""


def _description(tmp_path: Path, *, active_dtc: bool = False) -> TcuDescription:
    path = tmp_path / "acme.yaml"
    path.write_text(
        ACME.format(
            extra_fields=", active_dtc" if active_dtc else "",
            code=", status_code: 0x51" if active_dtc else "",
        )
    )
    return load_description(path)


def _resolve(
    checks: str,
    description: TcuDescription | None,
    tmp_path: Path,
    *,
    head: str = HEAD,
    top: str = "",
) -> tuple[Scenario, Applicability]:
    text = head + top + "checks:\n" + textwrap.indent(textwrap.dedent(checks), "  ")
    scenario = load_scenario_text(text, tmp_path / "s.yaml")
    return scenario, resolve(scenario, description)


def _only(applicability: Applicability) -> object:
    assert not applicability.not_applicable, applicability.not_applicable
    (check,) = applicability.checks
    return check


# ------------------------------------------------------------------ uds_dtc
def test_a_fault_class_finds_every_dtc_of_that_class(tmp_path: Path) -> None:
    _, a = _resolve("- {uds_dtc: ENGINE_MSG_LOST}\n", _description(tmp_path), tmp_path)
    check = _only(a)
    assert isinstance(check, UdsDtcCheck)
    assert check.targets == (0xD51234, 0xD51235)
    assert "0xD51234" in check.dtc_text and "0xD51235" in check.dtc_text


def test_a_scenario_names_which_dtc_of_the_class_it_expects(tmp_path: Path) -> None:
    d = _description(tmp_path)
    _, a = _resolve("- {uds_dtc: ENGINE_MSG_LOST, number: 0xD51235}\n", d, tmp_path)
    check = _only(a)
    assert isinstance(check, UdsDtcCheck) and check.targets == (0xD51235,)
    _, a = _resolve("- {name: x, uds_dtc: ENGINE_MSG_LOST, number: 0xD60001}\n", d, tmp_path)
    assert a.not_applicable["x"] == (
        "the TCU description 'acme' declares no DTC 0xD60001 of class ENGINE_MSG_LOST"
    )


def test_a_class_the_description_lacks_is_not_applicable(tmp_path: Path) -> None:
    _, a = _resolve(
        "- {name: x, uds_dtc: CLUTCH1_PRESSURE_LOW}\n", _description(tmp_path), tmp_path
    )
    assert not a.checks
    assert a.not_applicable["x"] == (
        "the TCU description 'acme' declares no DTC of class CLUTCH1_PRESSURE_LOW"
    )


def test_an_unknown_fault_class_is_bad_input(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="'ENGINE_LOST' is not a fault class of the library"):
        _resolve("- {uds_dtc: ENGINE_LOST}\n", None, tmp_path)


# ------------------------------------------------------------------ uds_did and snapshots
def test_uds_did_decodes_with_the_described_layout(tmp_path: Path) -> None:
    d = _description(tmp_path)
    _, a = _resolve("- {uds_did: vehicle_speed, at_least: 1}\n", d, tmp_path)
    check = _only(a)
    assert isinstance(check, UdsDidCheck) and check.did == 0x2010 and check.field == "speed"
    assert check.unit == "km/h" and check.codec is not None
    assert check.codec.decode(bytes((0x10, 0x00))) == {"speed": 32.0}  # 4096 x 1/128
    _, a = _resolve("- {uds_did: gear, field: actual, equals: 3}\n", d, tmp_path)
    check = _only(a)
    assert isinstance(check, UdsDidCheck) and check.codec is not None
    assert check.codec.decode(bytes((0x35,)))["actual"] == 3  # bit fields: actual 3, target 5


def test_uds_did_not_declared_or_without_the_field_is_not_applicable(tmp_path: Path) -> None:
    d = _description(tmp_path)
    checks = """\
    - {name: rpm, uds_did: engine_speed, at_least: 1}
    - {name: gear, uds_did: gear, equals: 1}
    - {name: by number, uds_did: 0x2222, equals: 1}
    """
    _, a = _resolve(checks, d, tmp_path)
    assert a.not_applicable["rpm"] == "the TCU description 'acme' declares no DID engine_speed"
    assert "has 2 numeric fields; the check names none" in a.not_applicable["gear"]
    assert a.not_applicable["by number"] == "the TCU description 'acme' declares no DID 0x2222"


def test_snapshot_checks_take_did_names_and_numbers(tmp_path: Path) -> None:
    d = _description(tmp_path)
    check_text = (
        "- uds_dtc: ENGINE_MSG_LOST\n"
        "  snapshot: {vehicle_speed: [0, 50], gear.actual: [1, 3], '0x2010.speed': [0, 50]}\n"
    )
    _, a = _resolve(check_text, d, tmp_path)
    check = _only(a)
    assert isinstance(check, UdsDtcCheck) and check.didconfig is not None
    assert [(s.did, s.field) for s in check.snapshot] == [
        (0x2010, "speed"),
        (0x2011, "actual"),
        (0x2010, "speed"),
    ]
    assert set(check.didconfig) == {0x2010, 0x2011, 0xF195, 0x3100}


def test_a_snapshot_did_no_record_holds_is_not_applicable(tmp_path: Path) -> None:
    text = "- name: x\n  uds_dtc: ENGINE_MSG_LOST\n  snapshot: {software_version: [0, 1]}\n"
    _, a = _resolve(text, _description(tmp_path), tmp_path)
    assert a.not_applicable["x"] == (
        "the TCU description 'acme' declares no snapshot record holding DID software_version "
        "(0xF195)"
    )


# ------------------------------------------------------------------ dtc: and tcu_active_dtc
def test_dtc_checks_need_the_active_dtc_field(tmp_path: Path) -> None:
    checks = """\
    - {name: set, dtc: ENGINE_MSG_LOST, after_fault: engine lost, within_ms: 500}
    - {name: none, dtc: none}
    - {name: healed, always: tcu_active_dtc == 0, from_s: 9}
    - {name: no limp home, never: tcu_limp_home == 1}
    """
    _, a = _resolve(checks, _description(tmp_path), tmp_path)
    reason = "the TCU description 'acme' declares no status field active_dtc"
    assert a.not_applicable == {"set": reason, "none": reason, "healed": reason}
    assert [c.name for c in a.checks] == ["no limp home"]  # a field the map carries


def test_dtc_class_compares_with_the_described_status_codes(tmp_path: Path) -> None:
    d = _description(tmp_path, active_dtc=True)
    checks = """\
    - {name: set, dtc: ENGINE_MSG_LOST, after_fault: engine lost, within_ms: 500}
    - {name: wheels, dtc: WHEEL_SPEED_MSG_LOST, after_fault: engine lost, within_ms: 500}
    """
    _, a = _resolve(checks, d, tmp_path)
    (check,) = a.checks
    assert isinstance(check, ConditionCheck) and check.expression.text == "tcu_active_dtc == 0x0051"
    assert a.not_applicable["wheels"] == (
        "the TCU description 'acme' gives no status_code for the DTCs of class WHEEL_SPEED_MSG_LOST"
    )


# ------------------------------------------------------------------ calibrated windows
def test_windows_follow_the_described_debounce_heal_and_aging(tmp_path: Path) -> None:
    checks = """\
    - {name: set, uds_dtc: ENGINE_MSG_LOST, after_fault: engine lost, reaction_ms: 200}
    - name: healed
      uds_dtc: ENGINE_MSG_LOST
      status: testFailed
      reported: false
      after_heal: engine lost
      reaction_ms: 300
    - name: aged
      uds_dtc: ENGINE_MSG_LOST
      status: confirmedDTC
      reported: false
      after_aging: engine lost
      reaction_ms: 100
    - name: stored
      uds_dtc: ENGINE_MSG_LOST
      status: confirmedDTC
      from_s: 4.0
      before_aging: engine lost
      reaction_ms: 100
    """
    _, a = _resolve(checks, _description(tmp_path), tmp_path)
    assert not a.not_applicable
    windows = {c.name: (c.start_ns / 1e9, c.end_ns / 1e9) for c in a.checks}  # type: ignore[union-attr]
    # debounce: the longer of the class's two (100 ms) + 200 ms from the fault's start
    assert windows["set"] == (1.0, pytest.approx(1.3))
    # heal: the fault's end + the longer heal time (800 ms) + 300 ms, to the end of the run
    assert windows["healed"] == (pytest.approx(2.6), 12.0)
    # aging 2 cycles: the cycle of the fault ends at 3 s, two clean cycles at 5 s and 7 s
    assert windows["aged"] == (pytest.approx(7.1), 12.0)
    assert windows["stored"] == (4.0, pytest.approx(6.9))
    set_check = next(c for c in a.checks if c.name == "set")
    assert isinstance(set_check, UdsDtcCheck) and set_check.latency


def test_undeclared_calibration_makes_the_window_not_applicable(tmp_path: Path) -> None:
    faults = (
        "  - {can: stop, message: ESP_WHEELS, start_s: 1.0, duration_s: 0.5, label: wheels}\n"
        "  - {can: stop, message: ESP_BRAKE, start_s: 2.0, duration_s: 0.5, label: brake}\n"
    )
    checks = """\
    - {name: brake set, uds_dtc: BRAKE_MSG_LOST, after_fault: brake, reaction_ms: 200}
    - name: wheels confirmed
      uds_dtc: WHEEL_SPEED_MSG_LOST
      status: [testFailed, confirmedDTC]
      after_fault: wheels
      reaction_ms: 200
    - {name: wheels failed, uds_dtc: WHEEL_SPEED_MSG_LOST, after_fault: wheels, reaction_ms: 200,
       status: testFailed}
    """
    _, a = _resolve(checks, _description(tmp_path), tmp_path, head=HEAD + faults)
    assert a.not_applicable["brake set"] == (
        "the TCU description 'acme' declares no debounce_ms for DTC 0xD60002 (BRAKE_MSG_LOST)"
    )
    assert a.not_applicable["wheels confirmed"].startswith(
        "the TCU description 'acme' confirms DTC 0xD60001 after 2 operation cycles"
    )
    assert [c.name for c in a.checks] == ["wheels failed"]


def test_aging_beyond_the_timeline_is_not_applicable(tmp_path: Path) -> None:
    head = HEAD.replace("  - {at_s: 7.0, ignition: off}\n  - {at_s: 7.5, ignition: on}\n", "")
    checks = """\
    - name: aged
      uds_dtc: ENGINE_MSG_LOST
      status: confirmedDTC
      reported: false
      after_aging: engine lost
      reaction_ms: 100
    """
    _, a = _resolve(checks, _description(tmp_path), tmp_path, head=head)
    assert a.not_applicable["aged"] == (
        "the TCU description 'acme' ages a DTC out after 2 operation cycles without the fault; "
        "the scenario's timeline ends 1 cycles after it"
    )


# ------------------------------------------------------------------ requires, none, no description
def test_a_scenario_requiring_an_undeclared_capability_is_not_applicable(tmp_path: Path) -> None:
    checks = "- {name: moving, metric: final_speed_kmh, at_least: 1}\n"
    _, a = _resolve(checks, _description(tmp_path), tmp_path, top="requires: [kickdown]\n")
    reason = (
        "the scenario requires kickdown: the TCU description 'acme' declares no capability kickdown"
    )
    assert a.scenario_reason == reason and a.not_applicable == {"moving": reason}
    _, a = _resolve(checks, _description(tmp_path), tmp_path, top="requires: [upshift]\n")
    assert a.scenario_reason is None and len(a.checks) == 1


def test_an_unknown_capability_is_bad_input(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="requires"):
        checks = "- {metric: final_speed_kmh, at_least: 1}\n"
        _resolve(checks, None, tmp_path, top="requires: [fly]\n")


def test_a_description_with_diagnostics_none_leaves_uds_checks_out(tmp_path: Path) -> None:
    path = tmp_path / "quiet.yaml"
    path.write_text("tcu_description: 1\nname: quiet\ndiagnostics: none\n")
    checks = """\
    - {name: dtc, uds_dtc: ENGINE_MSG_LOST}
    - {name: did, uds_did: vehicle_speed, at_least: 1}
    - {name: moving, metric: final_speed_kmh, at_least: 1}
    """
    _, a = _resolve(checks, load_description(path), tmp_path)
    reason = "the TCU description 'quiet' declares no diagnostics (diagnostics: none)"
    assert a.not_applicable == {"dtc": reason, "did": reason}
    assert [c.name for c in a.checks] == ["moving"]


def test_without_a_description_only_what_the_bench_observes_is_judged(tmp_path: Path) -> None:
    checks = """\
    - {name: dtc, uds_dtc: ENGINE_MSG_LOST}
    - {name: limp, never: tcu_limp_home == 1}
    - {name: moving, metric: final_speed_kmh, at_least: 1}
    - {name: gear, always: gear >= 0}
    """
    _, a = _resolve(checks, None, tmp_path)
    assert set(a.not_applicable) == {"dtc", "limp"}
    assert "no TCU description is given" in a.not_applicable["limp"]
    assert [c.name for c in a.checks] == ["moving", "gear"]


# ------------------------------------------------------------------ timeline requests
WRITE_HEAD = """\
scenario: write
duration_s: 2
timeline:
  - {at_s: 0.1, uds: session, session: extended}
  - {at_s: 0.5, uds: write_did, did: calibration, value: VALUE, label: w}
  - {at_s: 0.6, uds: read_snapshot, dtc: ENGINE_MSG_LOST, record: 0x20, label: snap}
  - {at_s: 0.7, uds: raw, hex: "31 01 02 03", label: routine}
"""


def test_requests_by_name_use_the_described_numbers_and_layout(tmp_path: Path) -> None:
    checks = """\
    - {name: written, uds_response: w, positive: true}
    - {name: snapshot read, uds_response: snap, positive: true}
    - {name: routine refused, uds_response: routine, nrc: serviceNotSupported}
    """
    d = _description(tmp_path)
    _, a = _resolve(checks, d, tmp_path, head=WRITE_HEAD.replace("VALUE", "35.5"))
    by_label = {x.label: x.request for x in a.actions}
    assert by_label["w"] == bytes((0x2E, 0x31, 0x00, 71))  # 35.5 Nm / 0.5
    assert by_label["snap"] == bytes((0x19, 0x04, 0xD5, 0x12, 0x34, 0x20))
    assert not a.not_applicable
    _, a = _resolve(checks, d, tmp_path, head=WRITE_HEAD.replace("VALUE", "out_of_range"))
    assert {x.label: x.request for x in a.actions}["w"] == bytes((0x2E, 0x31, 0x00, 161))


def test_a_write_the_described_did_cannot_carry_is_bad_input(tmp_path: Path) -> None:
    d = _description(tmp_path)
    with pytest.raises(ScenarioError, match=r"line 5: .*81 Nm is outside DID 0x3100 idle_creep"):
        _resolve("[]\n", d, tmp_path, head=WRITE_HEAD.replace("VALUE", "81"))
    with pytest.raises(ScenarioError, match=r"0\.3 Nm is not a step of DID 0x3100"):
        _resolve("[]\n", d, tmp_path, head=WRITE_HEAD.replace("VALUE", "0.3"))


def test_a_refusal_the_described_services_do_not_imply_is_not_applicable(tmp_path: Path) -> None:
    path = tmp_path / "routines.yaml"
    path.write_text(
        "tcu_description: 1\nname: routines\ndiagnostics:\n  services:\n"
        "    RoutineControl: [0x01]\n    ReadDTCInformation: [0x02]\n"
    )
    checks = "- {name: routine refused, uds_response: routine, nrc: serviceNotSupported}\n"
    head = "\n".join(line for line in WRITE_HEAD.splitlines() if "label: w}" not in line) + "\n"
    _, a = _resolve(checks, load_description(path), tmp_path, head=head)
    assert a.not_applicable["routine refused"] == (
        "the TCU description 'routines' declares service 0x31: it need not refuse it"
    )
    assert "snap" not in {x.label for x in a.actions}  # no DTC of the class: not sent


def test_dtc_lists_latched_and_not_reported_resolve_to_status_codes(tmp_path: Path) -> None:
    path = tmp_path / "codes.yaml"
    path.write_text(
        "tcu_description: 1\nname: codes\nstatus_fields: [active_dtc]\n"
        "capabilities: [limp_home]\ndiagnostics:\n  services: {ReadDTCInformation: [0x02]}\n"
        "  dtcs:\n"
        "    - {number: 0x000101, class: CLUTCH2_SLIP, status_code: 0x31, latched: true}\n"
        "    - {number: 0x000102, class: CLUTCH2_PRESSURE_LOW, status_code: 0x32}\n"
        "    - {number: 0x000103, class: VEHICLE_SPEED_IMPLAUSIBLE, status_code: 0x33}\n"
    )
    checks = """\
    - {name: either, dtc: [CLUTCH2_SLIP, CLUTCH2_PRESSURE_LOW, CLUTCH1_SLIP]}
    - {name: latched, dtc: CLUTCH2_SLIP, latched: true, from_s: 5}
    - {name: not latched, dtc: CLUTCH2_PRESSURE_LOW, latched: true, from_s: 5}
    - {name: not blamed, dtc: VEHICLE_SPEED_IMPLAUSIBLE, reported: false}
    - {name: limp, eventually: tcu_active_dtc != 0, requires: [limp_home]}
    - {name: kicks, eventually: tcu_active_dtc != 0, requires: [kickdown]}
    """
    _, a = _resolve(checks, load_description(path), tmp_path)
    by_name = {c.name: c for c in a.checks}
    either, latched, blamed = by_name["either"], by_name["latched"], by_name["not blamed"]
    assert isinstance(either, ConditionCheck) and isinstance(latched, ConditionCheck)
    assert either.expression.text == "tcu_active_dtc == 0x0031 or tcu_active_dtc == 0x0032"
    assert latched.mode == "always" and latched.expression.text == "tcu_active_dtc == 0x0031"
    assert isinstance(blamed, ConditionCheck) and blamed.mode == "never"
    assert "limp" in by_name
    assert (
        "declares no DTC of class CLUTCH2_PRESSURE_LOW latched" in a.not_applicable["not latched"]
    )
    assert a.not_applicable["kicks"] == (
        "the check requires kickdown: the TCU description 'codes' declares no capability kickdown"
    )


def test_below_debounce_applies_only_to_faults_shorter_than_the_debounce(tmp_path: Path) -> None:
    checks = """\
    - name: short loss sets nothing
      uds_dtc: ENGINE_MSG_LOST
      status: testFailedSinceLastClear
      reported: false
      below_debounce: engine lost
      reaction_ms: 10
      to_s: 3
    """
    d = _description(tmp_path)
    short = HEAD.replace("duration_s: 0.5, label", "duration_s: 0.02, label")
    _, a = _resolve(checks, d, tmp_path, head=short)
    (check,) = a.checks
    assert (check.start_ns, check.end_ns) == (1_000_000_000, 3_000_000_000)  # type: ignore[union-attr]
    _, a = _resolve(checks, d, tmp_path)  # 500 ms: longer than the 40 ms debounce of 0xD51235
    assert (
        "lasts 500 ms (+ 10 ms): not shorter than the debounce_ms (40 ms)"
        in (a.not_applicable["short loss sets nothing"])
    )


def test_a_check_may_require_the_kind_of_limp_home(tmp_path: Path) -> None:
    def described(kind: str) -> TcuDescription:
        path = tmp_path / f"{kind}.yaml"
        path.write_text(
            f"tcu_description: 1\nname: {kind}\ncapabilities: [limp_home]\nlimp_home: {kind}\n"
            "status_fields: [limp_home]\ndiagnostics: none\n"
        )
        return load_description(path)

    checks = """\
    - name: drives in limp home
      eventually: tcu_limp_home == 1
      requires: [limp_home: [hold_gear, fixed_gear]]
    """
    _, a = _resolve(checks, described("hold_gear"), tmp_path)
    assert not a.not_applicable
    _, a = _resolve(checks, described("neutral"), tmp_path)
    assert a.not_applicable["drives in limp home"] == (
        "the check requires a limp home that is hold_gear or fixed_gear: the TCU description "
        "'neutral' declares limp_home: neutral"
    )
    with pytest.raises(ScenarioError, match="not one of hold_gear, fixed_gear, neutral"):
        _resolve("- {eventually: gear == 1, requires: [limp_home: parked]}\n", None, tmp_path)


def test_a_status_signal_the_matrix_does_not_carry_is_not_applicable(tmp_path: Path) -> None:
    """A production matrix whose TCU status has no active DTC: the library's dtc: checks load
    and are not applicable there (not bad input)."""
    from hil.resources import dbc_dir

    text = (dbc_dir() / "default_map.yaml").read_text()
    assert "          ActiveDtc: {observe: tcu_active_dtc}\n" in text
    text = text.replace("          ActiveDtc: {observe: tcu_active_dtc}\n", "")
    for name in ("vehicle.dbc", "plant_io.dbc"):
        text = text.replace(f"dbc: {name}", f"dbc: builtin:{name}")
    (tmp_path / "no_dtc_map.yaml").write_text(text)
    checks = """\
    - {name: none, dtc: none}
    - {name: healed, always: tcu_active_dtc == 0 and tcu_state == 1}
    - {name: moving, metric: final_speed_kmh, at_least: 1}
    """
    _, a = _resolve(
        checks,
        _description(tmp_path, active_dtc=True),
        tmp_path,
        top="signal_map: no_dtc_map.yaml\n",
    )
    reason = "the signal map observes no tcu_active_dtc (its TCU map carries no active_dtc)"
    assert a.not_applicable == {"none": reason, "healed": reason}
    assert [c.name for c in a.checks] == ["moving"]


def test_p2_checks_judge_the_described_p2_before_any_session_response(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """clear_and_heal sends no 0x10, so its P2 check judges the P2 the description declares,
    not the tester's 50 ms default: declared 1 ms, the reference's answer misses it."""
    import json

    from hil.cli import main

    root = Path(__file__).resolve().parents[2]
    text = (root / "hil" / "tcu" / "tcu_description.yaml").read_text()
    assert "timing: {p2_ms: 50," in text
    described = tmp_path / "tight_p2.yaml"
    described.write_text(text.replace("timing: {p2_ms: 50,", "timing: {p2_ms: 1,"))
    scenario = str(root / "scenarios" / "diagnostics" / "clear_and_heal.yaml")
    out = tmp_path / "run"
    code = main(["run", scenario, "--no-plots", "--out", str(out),
                 "--tcu-description", str(described)])
    capsys.readouterr()
    checks = {c["name"]: c for c in json.loads((out / "summary.json").read_text())["checks"]}
    p2 = checks["the clear answers within P2 and P2*"]
    assert "within P2 1 ms" in p2["limit"], p2
    assert p2["passed"] is False and code == 1
    assert all(c["passed"] for name, c in checks.items() if name != p2["name"])
