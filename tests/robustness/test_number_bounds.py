"""One number rule for every input file (plant.input_numbers): a 400-digit integer, 1e300,
1e-320, NaN and inf are one ``error:`` line naming the file (and the line where YAML has one),
exit 2, nothing written -- in a signal map, a TCU map, a calibration, a vehicle file, a
scenario, a campaign, a DBC and a log to replay."""

from __future__ import annotations

import re
from pathlib import Path

import can
import pytest

from hil.can.codec import BusDatabase
from hil.cli import main
from hil.errors import DbcError
from plant.input_numbers import number_problem

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "coast_down.yaml"
HOSTILE = {
    "400-digits": "9" * 400,
    "1e300": "1.0e+300",
    "1e-320": "1.0e-320",
    "nan": ".nan",
    "inf": "-.inf",
}
EXPECTED = {
    "400-digits": "999999999999... (400 digits) is out of range",
    "1e300": "the number 1e+300 is out of range",
    "1e-320": "is out of range",
    "nan": "nan is not a finite number",
    "inf": "-inf is not a finite number",
}
MAP_EXPECTED = {  # the maps are read by hil.config's schema, in the scenario's wording
    "400-digits": "the number 9999999999",
    "1e300": "the number 1.0e+300 is out of range",
    "1e-320": "is out of range",
    "nan": "expected a finite number, got nan",
    "inf": "expected a finite number, got -inf",
}


def _refused(argv: list[str], out: Path, capsys: pytest.CaptureFixture[str]) -> str:
    code = main([*argv, "--out", str(out), "--no-plots"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert "Traceback" not in err[0]
    assert not out.exists()
    return err[0]


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


@pytest.mark.parametrize("kind", HOSTILE)
def test_a_signal_map_safe_value(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (ROOT / "dbc" / "default_map.yaml").read_text()
    text = re.sub(r"dbc: (\w+\.dbc)", r"dbc: builtin:\1", text)
    needle = "TorqueRequest: {input: engine_torque_request_nm, safe: 0.0}"
    assert needle in text
    text = text.replace(needle, needle.replace("0.0", HOSTILE[kind]))
    path = tmp_path / "map.yaml"
    path.write_text(text)
    err = _refused(["run", str(SCENARIO), "--signal-map", str(path)], tmp_path / "out", capsys)
    line = _line_of(text, "TorqueRequest")
    entry = "buses.vehicle.receive.TCU_ENG_REQ.signals.TorqueRequest.safe"
    assert f"{path}: line {line}: {entry}: " in err and MAP_EXPECTED[kind] in err, err


@pytest.mark.parametrize("kind", ["400-digits", "nan"])
def test_a_tcu_map_number(kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "hil" / "tcu" / "default_tcu_map.yaml").read_text()
    text = re.sub(r"dbc: (\w+\.dbc)", r"dbc: builtin:\1", text)
    assert "\nversion: 1\n" in text
    text = text.replace("\nversion: 1\n", f"\nversion: {HOSTILE[kind]}\n")
    path = tmp_path / "tcu_map.yaml"
    path.write_text(text)
    err = _refused(["run", str(SCENARIO), "--tcu-map", str(path)], tmp_path / "out", capsys)
    expected = {"400-digits": "the number 9999999999", "nan": "nan is not supported (expected 1)"}
    assert f"{path}: line {_line_of(text, 'version:')}: version: " in err, err
    assert "out of range" in err or "not supported" in err
    assert expected[kind] in err, err


def _scenario_with(tmp_path: Path, tcu_or_vehicle: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(
        "scenario: numbers\nduration_s: 1\n"
        + tcu_or_vehicle
        + "\ntimeline:\n  - {at_s: 0.0, selector: D}\n"
    )
    return path


@pytest.mark.parametrize("kind", HOSTILE)
def test_a_calibration_number(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (ROOT / "hil" / "tcu" / "calibrations" / "paper_dsg.yaml").read_text()
    assert "  kiss_point_bar: 0.8\n" in text
    text = text.replace("  kiss_point_bar: 0.8\n", f"  kiss_point_bar: {HOSTILE[kind]}\n")
    cal = tmp_path / "cal.yaml"
    cal.write_text(text)
    scenario = _scenario_with(tmp_path, "tcu: {calibration: cal.yaml}")
    err = _refused(["run", str(scenario)], tmp_path / "out", capsys)
    assert f"{cal}: line {_line_of(text, 'kiss_point_bar')}: " in err and EXPECTED[kind] in err


@pytest.mark.parametrize("written", ["1.0e300", "'0.8'"])
def test_a_calibration_number_yaml_reads_as_text(
    written: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """YAML reads 1.0e300 (no sign) and a quoted number as text: the line says how to write
    it, as the scenario loader does, not only 'expected a number'."""
    text = (ROOT / "hil" / "tcu" / "calibrations" / "paper_dsg.yaml").read_text()
    text = text.replace("  kiss_point_bar: 0.8\n", f"  kiss_point_bar: {written}\n")
    cal = tmp_path / "cal.yaml"
    cal.write_text(text)
    scenario = _scenario_with(tmp_path, "tcu: {calibration: cal.yaml}")
    err = _refused(["run", str(scenario)], tmp_path / "out", capsys)
    assert f"{cal}: clutch.kiss_point_bar: expected a number" in err
    assert "write it without quotes" in err
    assert "1.0e+3, not 1e3 or 1.0e3" in err


@pytest.mark.parametrize("kind", HOSTILE)
def test_a_vehicle_file_number(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (ROOT / "plant" / "vehicles" / "paper_dsg.yaml").read_text()
    match = re.search(r"^  mass_kg: .*$", text, re.M)
    assert match is not None
    text = text.replace(match.group(0), f"  mass_kg: {HOSTILE[kind]}")
    vehicle = tmp_path / "car.yaml"
    vehicle.write_text(text)
    scenario = _scenario_with(tmp_path, "vehicle: car.yaml")
    err = _refused(["run", str(scenario)], tmp_path / "out", capsys)
    assert str(vehicle) in err and EXPECTED[kind] in err
    assert f"line {_line_of(text, 'mass_kg')}: " in err


@pytest.mark.parametrize("kind", ["400-digits", "1e300", "1e-320"])
def test_a_scenario_number(kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = _scenario_with(tmp_path, f"seed: {HOSTILE[kind]}")
    err = _refused(["run", str(scenario)], tmp_path / "out", capsys)
    assert f"{scenario}: line 3: seed: the number" in err and "out of range" in err


@pytest.mark.parametrize("kind", ["400-digits", "1e300"])
def test_a_campaign_number(kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    campaign = tmp_path / "c.yaml"
    base = ROOT / "scenarios" / "faults" / "clutch_cmd_stop.yaml"
    campaign.write_text(
        f"campaign: numbers\nbase: {base}\nseed: {HOSTILE[kind]}\n"
        "parameters:\n  s:\n    path: duration_s\n    values: [1, 2]\n"
    )
    out = tmp_path / "out"
    assert main(["campaign", str(campaign), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{campaign}: line 3: seed: the number" in err[0], err
    assert not out.exists()


DBC = (
    'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: A\n\nBO_ 256 M: 8 A\n'
    ' SG_ S : 0|8@1+ ({scale},0) [0|{maximum}] "" A\n'
)


@pytest.mark.parametrize(
    ("scale", "maximum", "expected"),
    [
        ("1e-320", "100", "signal S: scale: the number"),
        ("1", "1e300", "signal S: maximum: the number 1e+300 is out of range"),
        ("0.1", "9" * 400, "signal S: maximum: the number 999999999999... (400 digits)"),
        ("1", "1e400", "signal S: maximum: inf is not a finite number"),
    ],
)
def test_a_dbc_number(scale: str, maximum: str, expected: str, tmp_path: Path) -> None:
    path = tmp_path / "n.dbc"
    path.write_text(DBC.format(scale=scale, maximum=maximum))
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"{path}: message M: ") and expected in text


def test_a_dbc_range_may_reach_as_far_as_the_bits(tmp_path: Path) -> None:
    """A 64-bit signal's maximum 2**64 - 1 and an IEEE single's 3.4e38 are not hostile."""
    path = tmp_path / "wide.dbc"
    path.write_text(
        DBC.format(scale=1, maximum=100).replace(
            ' SG_ S : 0|8@1+ (1,0) [0|100] "" A\n',
            ' SG_ S : 0|64@1+ (1,0) [0|18446744073709551615] "" A\n',
        )
        + 'BO_ 257 F: 4 A\n SG_ G : 0|32@1- (1,0) [-3.4E+038|3.4E+038] "" A\n\n'
        "SIG_VALTYPE_ 257 G : 1;\n"
    )
    db = BusDatabase.load(path)
    assert db.by_name("M").layouts["S"].raw_hi == 2**64 - 1 and db.by_name("F").uses_cantools


def test_a_dbc_in_a_signal_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc_text = (ROOT / "dbc" / "vehicle.dbc").read_text(encoding="cp1252")
    match = re.search(r"SG_ EngineSpeed : [^(]*\(([^,]+),", dbc_text)
    assert match is not None
    start, end = match.span(1)
    (tmp_path / "vehicle.dbc").write_text(dbc_text[:start] + "1e-320" + dbc_text[end:])
    text = (ROOT / "dbc" / "default_map.yaml").read_text()
    text = text.replace("dbc: plant_io.dbc", "dbc: builtin:plant_io.dbc")
    path = tmp_path / "map.yaml"
    path.write_text(text)
    err = _refused(["run", str(SCENARIO), "--signal-map", str(path)], tmp_path / "out", capsys)
    assert "message ENG_1: signal EngineSpeed: scale: the number" in err and "vehicle.dbc" in err


@pytest.mark.parametrize("frame", [1, 2])
@pytest.mark.parametrize("stamp", ["nan", "1e300", "-inf"])
def test_a_log_timestamp(
    stamp: str, frame: int, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """python-can's CSV and candump logs carry timestamps as text (NaN included)."""
    path = tmp_path / "log.csv"
    with can.CSVWriter(str(path)) as writer:
        for t in (1.0, 2.0):
            writer.on_message_received(
                can.Message(timestamp=t, arbitration_id=0x100, data=bytes(8), channel=0)
            )
    lines = path.read_text().splitlines(keepends=True)
    lines[frame] = lines[frame].replace(f"{float(frame)},", f"{stamp},", 1)
    path.write_text("".join(lines))
    argv = ["replay", str(path), "--bus", "vehicle=virtual:numbers", "--channel-map", "0=vehicle"]
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"error: {path}: frame {frame}: timestamp: "), err
    assert "Traceback" not in err[0]


@pytest.mark.parametrize(
    ("value", "ok"),
    [
        (0, True),
        (0.0, True),
        (1e15, True),
        (-1e15, True),
        (1e-15, True),
        (10**15 + 1, False),
        (1e-16, False),
        (float("nan"), False),
        (float("inf"), False),
        (10**400, False),
        ("text", True),
        (True, True),
    ],
)
def test_the_rule(value: object, ok: bool) -> None:
    assert (number_problem(value) is None) is ok


def test_a_campaign_vehicle_file_number(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A campaign reading a vehicle file with a 400-digit number: one line naming the vehicle
    file, not the parameter tried first."""
    text = (ROOT / "plant" / "vehicles" / "paper_dsg.yaml").read_text()
    match = re.search(r"^  wheel_radius_m: .*$", text, re.M)
    assert match is not None
    (tmp_path / "car.yaml").write_text(
        text.replace(match.group(0), "  wheel_radius_m: " + "9" * 400)
    )
    (tmp_path / "s.yaml").write_text(
        "scenario: s\nduration_s: 1\nvehicle: car.yaml\ntimeline:\n  - {at_s: 0.0, selector: D}\n"
    )
    campaign = tmp_path / "c.yaml"
    campaign.write_text(
        "campaign: c\nbase: s.yaml\nparameters:\n  m:\n    path: vehicle:vehicle.mass_kg\n"
        "    values: [1200, 1300]\ndesign: grid\n"
    )
    out = tmp_path / "out"
    assert main(["campaign", str(campaign), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and not out.exists(), err
    # the vehicle file itself is named, at its line (read when the campaign loads)
    line = _line_of(text.replace(match.group(0), "  wheel_radius_m: X"), "wheel_radius_m: X")
    assert err[0].startswith(f"error: {tmp_path / 'car.yaml'}: line {line}: "), err
    assert "999999999999... (400 digits) is out of range" in err[0] and "parameters" not in err[0]


@pytest.mark.parametrize("kind", ["400-digits", "1e300", "1e-320"])
def test_a_tcu_description_number(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (ROOT / "hil" / "tcu" / "tcu_description.yaml").read_text()
    assert "  aging_cycles: 3\n" in text
    text = text.replace("  aging_cycles: 3\n", f"  aging_cycles: {HOSTILE[kind]}\n")
    path = tmp_path / "description.yaml"
    path.write_text(text)
    err = _refused(["run", str(SCENARIO), "--tcu-description", str(path)], tmp_path / "out", capsys)
    assert f"{path}: line {_line_of(text, 'aging_cycles')}: " in err and "out of range" in err


@pytest.mark.parametrize("cycle", ["9" * 400, "1e300", "-5", "60001"])
def test_a_dbc_cycle_time_of_a_mapped_message(
    cycle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """ENG_1 every 1e300 ms (or -5 ms) ran, silently never sending it."""
    dbc_text = (ROOT / "dbc" / "vehicle.dbc").read_text(encoding="cp1252")
    old = 'BA_ "GenMsgCycleTime" BO_ 256 10;'
    assert old in dbc_text
    (tmp_path / "vehicle.dbc").write_text(
        dbc_text.replace(old, f'BA_ "GenMsgCycleTime" BO_ 256 {cycle};'), encoding="cp1252"
    )
    text = (ROOT / "dbc" / "default_map.yaml").read_text()
    path = tmp_path / "map.yaml"
    path.write_text(text.replace("dbc: plant_io.dbc", "dbc: builtin:plant_io.dbc"))
    err = _refused(["run", str(SCENARIO), "--signal-map", str(path)], tmp_path / "out", capsys)
    assert "vehicle.dbc: message ENG_1: GenMsgCycleTime " in err
    assert "is not a cycle time (1 to 60000 ms); set cycle_ms" in err


@pytest.mark.parametrize("value", ["1e300", "9" * 400, "nan", "-inf", "1e-320"])
def test_a_bus_spec_option_number(
    value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["run", str(SCENARIO), "--bus", f"vehicle=virtual:nb,bitrate={value}"]
    err = _refused([*argv, "--bus", "plant=virtual:nb2"], tmp_path / "out", capsys)
    assert "option 'bitrate': " in err and ("out of range" in err or "not a finite" in err)
