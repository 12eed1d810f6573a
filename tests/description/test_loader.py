"""Reading descriptions: every key of docs/tcu-description.md, its defaults, and one line naming
file, line and key for each kind of bad description."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.description.loader import load_description
from hil.errors import DescriptionError

MINIMAL = """\
tcu_description: 1
name: acme
diagnostics:
  services:
    DiagnosticSessionControl: [0x01, 0x03]
    ReadDTCInformation: [0x02, 0x04]
    ReadDataByIdentifier: []
"""

FULL = """\
tcu_description: 1
name: acme
capabilities: [upshift, kickdown]
limp_home: fixed_gear
status_fields: [gear_actual, tcu_state]
diagnostics:
  sessions: [0x01, 0x03, 0x40]
  services:
    DiagnosticSessionControl: [0x01, 0x03, 0x40]
    ReadDTCInformation: [0x02, 0x04, 0x06]
    ReadDataByIdentifier: []
    WriteDataByIdentifier: []
  timing: {p2_ms: 25, p2_star_ms: 2000, s3_ms: null}
  aging_cycles: 40
  status_availability_mask: 0x09
  dtc_defaults: {debounce_ms: 100, heal_ms: 500, confirmation: "cycles:2"}
  dtcs:
    - {number: 0xD51234, class: ENGINE_MSG_LOST, name: engine timeout, warning_lamp: true}
    - {number: 0xD51235, class: ENGINE_MSG_LOST, debounce_ms: 20, confirmation: immediate}
    - {number: 0x074692, class: CLUTCH1_PRESSURE_LOW, latched: true, status_code: 0x31}
  dids:
    - name: vehicle_speed
      did: 0x2010
      fields: [{name: speed, type: uint16, scale: 0.0078125, unit: km/h}]
    - name: gear
      did: 0x2011
      fields:
        - {name: actual, type: bits, bits: 4}
        - {name: target, type: bits, bits: 4}
        - {name: temp, type: int8, offset: -40}
    - name: software_version
      did: 0xF195
      fields: [{name: version, type: ascii, length: 10}]
    - name: idle_creep
      role: calibration
      did: 0x3100
      write_sessions: [0x40]
      fields: [{name: torque, type: uint8, unit: Nm, min: 0, max: 80}]
  snapshots:
    - {record: 0x20, dids: [vehicle_speed, 0x2011]}
"""


def _write(tmp_path: Path, text: str, name: str = "acme.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_defaults(tmp_path: Path) -> None:
    d = load_description(_write(tmp_path, MINIMAL))
    assert d.name == "acme" and d.capabilities == frozenset() and d.limp_home is None
    assert d.status_fields == frozenset()
    diag = d.diagnostics
    assert diag is not None
    assert diag.sessions == {0x01, 0x03}  # from the session control sub-functions
    assert (diag.p2_ms, diag.p2_star_ms, diag.s3_ms) == (50.0, 5000.0, 5000.0)
    assert diag.aging_cycles is None and diag.status_availability_mask == 0xFF
    assert diag.dtcs == () and diag.dids == () and dict(diag.snapshots) == {}
    assert d.serves(0x19, 0x04) and not d.serves(0x19, 0x06) and d.serves(0x22)


def test_every_key(tmp_path: Path) -> None:
    d = load_description(_write(tmp_path, FULL))
    diag = d.diagnostics
    assert diag is not None
    assert d.capabilities == {"upshift", "kickdown"} and d.limp_home == "fixed_gear"
    assert d.status_fields == {"gear_actual", "tcu_state"}
    assert diag.sessions == {0x01, 0x03, 0x40}
    assert (diag.p2_ms, diag.p2_star_ms, diag.s3_ms) == (25.0, 2000.0, None)
    assert diag.aging_cycles == 40 and diag.status_availability_mask == 0x09
    timeout, crc = d.dtcs_for("ENGINE_MSG_LOST")
    assert (timeout.number, timeout.name) == (0xD51234, "engine timeout")
    assert timeout.warning_lamp
    assert (timeout.debounce_ms, timeout.heal_ms, timeout.confirm_cycles) == (100.0, 500.0, 2)
    assert (crc.debounce_ms, crc.confirmation, crc.warning_lamp) == (20.0, "immediate", False)
    (pressure,) = d.dtcs_for("CLUTCH1_PRESSURE_LOW")
    assert pressure.latched and pressure.status_code == 0x31
    gear = d.did("gear")
    assert gear is not None and gear.size == 2
    assert gear.codec().decode(bytes([0x35, 60])) == {"actual": 3.0, "target": 5.0, "temp": 20.0}
    version = d.did("software_version")
    assert version is not None and version.codec().decode(b"ACME 1.0.0") == {
        "version": "ACME 1.0.0"
    }
    calibration = d.did("calibration")
    assert calibration is not None and calibration.name == "idle_creep"
    assert calibration.writable and calibration.write_sessions == {0x40}
    assert (calibration.fields[0].minimum, calibration.fields[0].maximum) == (0.0, 80.0)
    assert d.snapshot_dids(0x20) == (0x2010, 0x2011)


def test_diagnostics_none(tmp_path: Path) -> None:
    d = load_description(_write(tmp_path, "tcu_description: 1\nname: x\ndiagnostics: none\n"))
    assert d.diagnostics is None


def _error(tmp_path: Path, text: str) -> str:
    path = _write(tmp_path, text)
    with pytest.raises(DescriptionError) as caught:
        load_description(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{path}: line ")
    return message[len(str(path)) + 2 :]


def _replace(old: str, new: str) -> str:
    assert old in FULL
    return FULL.replace(old, new, 1)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            _replace("class: CLUTCH1_PRESSURE_LOW", "class: CLUTCH1_PRESSURE_LO"),
            "line 20: diagnostics.dtcs[2].class: 'CLUTCH1_PRESSURE_LO' is not a fault class "
            "(did you mean 'CLUTCH1_PRESSURE_LOW'?); see docs/tcu-description.md",
        ),
        (
            _replace("- name: vehicle_speed", "- name: vehicle_spd"),
            "line 22: diagnostics.dids[0].name: 'vehicle_spd' is not a DID name of the library "
            "(did you mean 'vehicle_speed'?); see docs/tcu-description.md",
        ),
        (
            _replace("    WriteDataByIdentifier: []", "    ReadDtcInformation: []"),
            "line 12: diagnostics.services: unknown key 'ReadDtcInformation' (did you mean "
            "'ReadDTCInformation'?); expected one of ClearDiagnosticInformation, "
            "CommunicationControl, ControlDTCSetting, DiagnosticSessionControl, ECUReset, "
            "InputOutputControlByIdentifier, ReadDTCInformation, ReadDataByIdentifier, "
            "RoutineControl, SecurityAccess, TesterPresent, WriteDataByIdentifier",
        ),
        (
            _replace("[upshift, kickdown]", "[upshift, kick_down]"),
            "line 3: capabilities[1]: 'kick_down' is not a capability (did you mean "
            "'kickdown'?); see docs/tcu-description.md",
        ),
        (
            _replace("number: 0x074692", "number: 0xD51234"),
            "line 20: diagnostics.dtcs[2].number: DTC 0xD51234 given twice (first on line 18)",
        ),
        (
            _replace("min: 0, max: 80", "min: 0, max: 300"),
            "line 38: diagnostics.dids[3].fields[0].max: 300 does not fit a uint8 with scale 1 "
            "and offset 0 (0 to 255)",
        ),
        (
            _replace("{name: temp, type: int8, offset: -40}",
                     "{name: temp, type: int8, offset: -40, min: -200}"),
            "line 30: diagnostics.dids[1].fields[2].min: -200 does not fit a int8 with scale 1 "
            "and offset -40 (-168 to 87)",
        ),
        (
            _replace("did: 0x3100", "did: 0x2010"),
            "line 36: diagnostics.dids[3].did: DID 0x2010 given twice (first on line 23)",
        ),
        (
            _replace("dids: [vehicle_speed, 0x2011]", "dids: [vehicle_speed, 0x2099]"),
            "line 40: diagnostics.snapshots[0].dids[1]: DID 0x2099 is not in dids (its layout "
            "decodes the record)",
        ),
        (
            _replace("limp_home: fixed_gear", "limp_home: stop"),
            "line 4: limp_home: 'stop' is not a limp-home kind; see docs/tcu-description.md",
        ),
        (
            _replace('confirmation: "cycles:2"', "confirmation: twice"),
            "line 16: diagnostics.dtc_defaults.confirmation: 'twice' is not 'immediate' or "
            "'cycles:N' (N from 1 to 255)",
        ),
        (
            _replace("write_sessions: [0x40]", "write_sessions: [0x02]"),
            "line 37: diagnostics.dids[3].write_sessions[0]: session 0x02 is not one of the "
            "declared sessions",
        ),
        (
            _replace("fields: [{name: speed, type: uint16", "fields: [{name: speed, type: uint12"),
            "line 24: diagnostics.dids[0].fields[0].type: 'uint12' is not one of uint8, uint16, "
            "uint32, int8, int16, int32, ascii, bits (did you mean 'uint32'?)",
        ),
        (
            _replace("{name: actual, type: bits, bits: 4}", "{name: actual, type: bits, bits: 40}"),
            "line 28: diagnostics.dids[1].fields[0].bits: 40 is above the maximum 32",
        ),
        (
            _replace("- {name: actual, type: bits", "- {name: actuel, type: bits"),
            "line 28: diagnostics.dids[1].fields: the library reads gear.actual: give it a "
            "numeric field 'actual'",
        ),
        (
            _replace("CLUTCH1_PRESSURE_LOW, latched: true, status_code: 0x31",
                     "CLUTCH1_PRESSURE_LOW, latched: true, status_code: 0x31}\n"
                     "    - {number: 0x074693, class: CLUTCH2_PRESSURE_LOW, status_code: 0x31"),
            "line 21: diagnostics.dtcs[3].status_code: status code 0x31 given twice (first on "
            "line 20)",
        ),
        (_replace("tcu_description: 1", "tcu_description: 2"),
         "line 1: tcu_description: 2 is not supported (expected 1)"),
        (_replace("aging_cycles: 40", "aging_cycle: 40"),
         "line 14: diagnostics: unknown key 'aging_cycle' (did you mean 'aging_cycles'?); "
         "expected one of aging_cycles, dids, dtc_defaults, dtcs, odx, services, sessions, "
         "snapshots, status_availability_mask, timing"),
    ],
)  # fmt: skip
def test_bad_description(tmp_path: Path, text: str, expected: str) -> None:
    assert _error(tmp_path, text) == expected


def test_missing_file_and_unknown_builtin(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError, match="no such file"):
        load_description(tmp_path / "nope.yaml")
    with pytest.raises(DescriptionError, match=r"builtin:nope: no such shipped TCU description"):
        load_description("builtin:nope")


def test_relative_to_a_scenario(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    _write(tmp_path / "sub", MINIMAL, "tcu.yaml")
    d = load_description("tcu.yaml", relative_to=tmp_path / "sub" / "scenario.yaml")
    assert d.source == str(tmp_path / "sub" / "tcu.yaml")


def test_the_schema_knows_the_codecs_integer_types() -> None:
    """The description's schema (hil.config, below hil.description) spells the integer field
    types out; they are the layout codec's, name for name."""
    from hil.config.description import INTEGER_TYPES
    from hil.description.codec import INTEGER_FORMATS

    assert set(INTEGER_TYPES) == set(INTEGER_FORMATS)
