"""What a signal map or a TCU map says is what the bench does, or the map is refused in one
line naming the file and the entry (exit 2, nothing written): E2E name patterns, E2E signals
the message does not have, value tables, constants, ranges, builtin: names."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "coast_down.yaml"
SIGNAL_MAP = (ROOT / "dbc" / "default_map.yaml").read_text()
TCU_MAP = (ROOT / "hil" / "tcu" / "default_tcu_map.yaml").read_text()


def _builtin(text: str) -> str:
    """A copy of a shipped map that works from anywhere (its DBCs named builtin:)."""
    return re.sub(r"dbc: (\w+\.dbc)", r"dbc: builtin:\1", text)


def _names(err: str, file: Path, entry: str) -> bool:
    """Whether the error line names ``file``, a line and ``entry`` (``FILE: line N: entry``)."""
    return re.search(rf"{re.escape(str(file))}: line \d+: {re.escape(entry)}", err) is not None


def _refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], *, signal_map: str = "", tcu_map: str = ""
) -> str:
    argv = ["run", str(SCENARIO), "--out", str(tmp_path / "out"), "--no-plots"]
    for option, text, name in (
        ("--signal-map", signal_map, "map.yaml"),
        ("--tcu-map", tcu_map, "tcu_map.yaml"),
    ):
        if text:
            (tmp_path / name).write_text(text)
            argv += [option, str(tmp_path / name)]
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert not (tmp_path / "out").exists()
    return err[0]


PATTERNS = [
    ("{message.nope}", "unknown field {message.nope}"),
    ("{message:10000000000}", "unknown field {message:10000000000}"),
    ("{message!r}_CRC", "unknown field {message!r}"),
    ("{0}_CRC", "unknown field {0}"),
    ("{}_CRC", "unknown field {}"),
    ("{msg}_CRC", "unknown field {msg}"),
    ("{message_CRC", "expected '}'"),
]


@pytest.mark.parametrize(("pattern", "expected"), PATTERNS)
@pytest.mark.parametrize("which", ["signal map", "tcu map"])
def test_an_e2e_pattern_knows_only_message(
    pattern: str, expected: str, which: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = SIGNAL_MAP if which == "signal map" else TCU_MAP
    old = '  crc_signal: "{message}_CRC"\n'
    assert old in base
    text = _builtin(base).replace(old, f'  crc_signal: "{pattern}"\n')
    name = "map.yaml" if which == "signal map" else "tcu_map.yaml"
    err = (
        _refused(tmp_path, capsys, signal_map=text)
        if which == "signal map"
        else _refused(tmp_path, capsys, tcu_map=text)
    )
    assert str(tmp_path / name) in err and "e2e.crc_signal" in err, err
    assert expected in err and "the only field is {message}" in err, err
    assert len(err) < 300


def test_literal_braces_and_message_expand() -> None:
    from hil.can.e2e import expand_pattern

    assert expand_pattern("{message}_CRC", "ENG_1") == "ENG_1_CRC"
    assert expand_pattern("{{x}}{message}{message}", "M") == "{x}MM"
    assert expand_pattern("CHECKSUM", "M") == "CHECKSUM"


def _climbing(tmp_path: Path, name: str) -> str:
    """A real file outside the shipped folders, named by a path that climbs out of dbc/."""
    import os

    from hil.resources import dbc_dir

    source = ROOT / "dbc" / ("vehicle.dbc" if name.endswith(".dbc") else "default_map.yaml")
    (tmp_path / name).write_bytes(source.read_bytes())
    return os.path.relpath(tmp_path / name, dbc_dir())


@pytest.mark.parametrize("form", ["climbing", "absolute"])
@pytest.mark.parametrize("where", ["dbc", "extends"])
def test_builtin_names_only_what_ships(
    form: str, where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = "outside.dbc" if where == "dbc" else "outside.yaml"
    name = _climbing(tmp_path, target) if form == "climbing" else str(tmp_path / target)
    if form == "absolute":
        _climbing(tmp_path, target)
    assert (tmp_path / target).is_file()  # the file is there: only the name is refused
    if where == "dbc":
        text = _builtin(SIGNAL_MAP).replace("dbc: builtin:vehicle.dbc", f'dbc: "builtin:{name}"', 1)
        entry = "buses.vehicle.dbc: "
    else:
        text = f'extends: "builtin:{name}"\n'
        entry = "extends: "
    err = _refused(tmp_path, capsys, signal_map=text)
    assert _names(err, tmp_path / "map.yaml", entry + "builtin:"), err
    assert "builtin: names a shipped file, not a path" in err


def test_builtin_names_a_shipped_file_in_a_subfolder(tmp_path: Path) -> None:
    from hil.map_files import builtin_path, shipped_files
    from hil.resources import dbc_dir

    assert builtin_path("foreign/mqb_vehicle.dbc") == dbc_dir() / "foreign" / "mqb_vehicle.dbc"
    assert builtin_path("default_tcu_map.yaml").name == "default_tcu_map.yaml"
    assert all(not n.startswith("/") and ".." not in n.split("/") for n in shipped_files())
    with pytest.raises(ValueError, match="no such shipped file"):
        builtin_path("nope.dbc")
    with pytest.raises(ValueError, match="not a path"):
        builtin_path("foreign/../vehicle.dbc")


VEHICLE_DBC = (ROOT / "dbc" / "vehicle.dbc").read_text(encoding="cp1252")
SELECTOR_VAL = 'VAL_ 288 SelectorLever 0 "P" 1 "R" 2 "N" 3 "D" 4 "S" 14 "Init" 15 "Error" ;'


def _map_on(tmp_path: Path, dbc_text: str, edit: tuple[str, str] | None = None) -> Path:
    """A copy of the default map whose vehicle bus reads ``dbc_text`` (written beside it)."""
    (tmp_path / "vehicle.dbc").write_text(dbc_text, encoding="cp1252")
    text = SIGNAL_MAP.replace("dbc: plant_io.dbc", "dbc: builtin:plant_io.dbc")
    if edit is not None:
        assert edit[0] in text
        text = text.replace(edit[0], edit[1], 1)
    (tmp_path / "map.yaml").write_text(text)
    return tmp_path / "map.yaml"


def _run_refused(argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> str:
    out = tmp_path / "out"
    code = main([*argv, "--out", str(out), "--no-plots"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert not out.exists()
    return err[0]


def test_a_selector_state_the_matrix_cannot_carry_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The DBC names no S: ``selector: S`` would go out as the Error raw value (15), so the
    map is refused where it binds the lever; pairing S says what the car does instead."""
    from hil.enums import ENUMS, SENT_STATES
    from hil.scenario.model import SELECTOR_CODES

    assert {n: ENUMS["selector"][n] for n in SENT_STATES["selector"]} == SELECTOR_CODES
    assert SELECTOR_VAL in VEHICLE_DBC
    dbc = VEHICLE_DBC.replace(SELECTOR_VAL, SELECTOR_VAL.replace(' 4 "S"', ""))
    smap = _map_on(tmp_path, dbc)
    err = _run_refused(["run", str(SCENARIO), "--signal-map", str(smap)], tmp_path, capsys)
    assert _names(err, smap, "buses.vehicle.send.SELECTOR.SelectorLever: "), err
    assert "the bench sends selector S and the value table (P, R, N, D, Init, Error)" in err
    assert "values: {S: DBC_NAME}" in err
    # S paired with D on purpose: the map loads, and S goes out as D (raw 3), not as Error
    from hil.signal_map import load_signal_map

    smap = _map_on(
        tmp_path,
        dbc,
        (
            "SelectorLever: selector_lever",
            "SelectorLever: {quantity: selector_lever, values: {S: D}}",
        ),
    )
    send = next(
        m
        for m in load_signal_map(smap, warn=lambda t: None).buses["vehicle"].send
        if m.codec.name == "SELECTOR"
    )
    assert dict(send.enums)["SelectorLever"][4.0] == 3.0


def test_a_name_the_value_table_gives_twice_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    dbc = VEHICLE_DBC.replace(SELECTOR_VAL, SELECTOR_VAL.replace('4 "S"', '4 "S" 8 "D"'))
    smap = _map_on(tmp_path, dbc)
    err = _run_refused(["run", str(SCENARIO), "--signal-map", str(smap)], tmp_path, capsys)
    assert _names(err, smap, "buses.vehicle.send.SELECTOR.SelectorLever: "), err
    assert "names 'D' more than once (raw 3, 8)" in err


def test_values_on_a_signal_without_a_value_table_say_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    dbc = VEHICLE_DBC.replace(SELECTOR_VAL + "\n", "")
    smap = _map_on(
        tmp_path,
        dbc,
        (
            "SelectorLever: selector_lever",
            "SelectorLever: {quantity: selector_lever, values: {P: 0, R: 1, N: 2, D: 8}}",
        ),
    )
    err = _run_refused(["run", str(SCENARIO), "--signal-map", str(smap)], tmp_path, capsys)
    assert "SelectorLever.values: " in err and "the signal has no value table" in err, err
    assert "(it has )" not in err


SPARE = ' SG_ Terminal15 : 12|1@1+ (1,0) [0|1] "" TCU\n'


@pytest.mark.parametrize(
    ("constant", "expected"),
    [
        ("99", "constant 99 is outside the signal's range [0, 9]"),
        ("12", "constant 12 is outside the signal's range [0, 9]"),
        ("-1", "constant -1 is outside the signal's range [0, 9]"),
        ("2.5", "constant 2.5 is not a step of the signal's resolution 1"),
        ("Nope", "the value table of IGNITION.Spare has no name 'Nope'"),
    ],
)
def test_a_constant_the_signal_cannot_carry_is_refused(
    constant: str, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert SPARE in VEHICLE_DBC
    dbc = VEHICLE_DBC.replace(SPARE, SPARE + ' SG_ Spare : 16|4@1+ (1,0) [0|9] "" TCU\n')
    dbc += 'VAL_ 960 Spare 0 "Off" 1 "On" 15 "SNA" ;\n'
    smap = _map_on(
        tmp_path,
        dbc,
        (
            "        Terminal15: ignition\n",
            f"        Terminal15: ignition\n        Spare: {{constant: {constant}}}\n",
        ),
    )
    err = _run_refused(["run", str(SCENARIO), "--signal-map", str(smap)], tmp_path, capsys)
    assert _names(err, smap, "buses.vehicle.send.IGNITION.Spare.constant: "), err
    assert expected in err, err


@pytest.mark.parametrize(("constant", "raw"), [("7", 7), ("SNA", 15), ('"On"', 1)])
def test_a_constant_in_range_or_named_is_sent_exactly(
    constant: str, raw: int, tmp_path: Path
) -> None:
    from hil.signal_map import load_signal_map

    dbc = VEHICLE_DBC.replace(SPARE, SPARE + ' SG_ Spare : 16|4@1+ (1,0) [0|9] "" TCU\n')
    dbc += 'VAL_ 960 Spare 0 "Off" 1 "On" 15 "SNA" ;\n'
    smap = _map_on(
        tmp_path,
        dbc,
        (
            "        Terminal15: ignition\n",
            f"        Terminal15: ignition\n        Spare: {{constant: {constant}}}\n",
        ),
    )
    codec = load_signal_map(smap, warn=lambda text: None).buses["vehicle"].db.by_name("IGNITION")
    payload = codec.encode({"Terminal15": 1.0}, 0)
    assert (payload[2] & 0x0F) == raw


def test_a_tcu_status_field_onto_a_signal_too_small_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The TCU's 16-bit DTC code onto a 1-bit signal would saturate on every frame."""
    old = ' SG_ ActiveDtc : 32|16@1+ (1,0) [0|65535] "" BENCH\n'
    assert old in VEHICLE_DBC
    dbc = VEHICLE_DBC.replace(old, ' SG_ ActiveDtc : 32|1@1+ (1,0) [0|1] "" BENCH\n')
    smap = _map_on(tmp_path, dbc)
    err = _run_refused(["run", str(SCENARIO), "--signal-map", str(smap)], tmp_path, capsys)
    assert "buses.vehicle.send.TCU_STATUS.ActiveDtc: " in err, err
    assert "holds [0, 1] (1 bits), which cannot carry active_dtc (it takes [0, 1537])" in err


@pytest.mark.parametrize("tcu", ["reference", "external"])
def test_a_crc_pattern_that_misses_the_crc_is_refused_whatever_the_tcu(
    tcu: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A typo in the map's crc_signal left ENG_1 counter-only (0 of 100 frames with a CRC)
    and TCU_CLUTCH_CMD unchecked (0 of 100 bad CRCs rejected), without a word."""
    text = _builtin(SIGNAL_MAP).replace(
        'crc_signal: "{message}_CRC"', 'crc_signal: "{message}_Chk"'
    )
    path = tmp_path / "map.yaml"
    path.write_text(text)
    err = _run_refused(
        ["run", str(SCENARIO), "--signal-map", str(path), "--tcu", tcu], tmp_path, capsys
    )
    assert _names(err, path, "buses.vehicle.dbc: ") and "message ENG_1: signal(s) ENG_1_CRC" in err
    assert "crc_signal '{message}_Chk'" in err and "e2e: none for the message" in err


RX_CLUTCH = (
    "      TCU_CLUTCH_CMD:\n        on_invalid: safe\n        signals:\n",
    "      TCU_CLUTCH_CMD:\n        on_invalid: safe\n        e2e: {E2E}\n        signals:\n",
)


@pytest.mark.parametrize(
    ("e2e", "expected"),
    [
        ("{crc_signal: TCU_CLUTCH_CMD_Chk}", "look like a CRC or an alive counter"),
        ("{crc_signal: [Nope, CHECKSUM]}", "look like a CRC or an alive counter"),
        ("{counter_signal: AliveCnt}", "(crc_signal '{message}_CRC', counter_signal 'AliveCnt')"),
    ],
)
def test_a_message_level_e2e_name_the_message_lacks_is_refused(
    e2e: str, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = _builtin(SIGNAL_MAP)
    assert RX_CLUTCH[0] in text
    text = text.replace(RX_CLUTCH[0], RX_CLUTCH[1].replace("{E2E}", e2e))
    path = tmp_path / "map.yaml"
    path.write_text(text)
    err = _run_refused(["run", str(SCENARIO), "--signal-map", str(path)], tmp_path, capsys)
    assert str(path) in err and "TCU_CLUTCH_CMD" in err and expected in err, err


def test_a_crc_name_the_message_lacks_without_a_crc_looking_signal_is_refused(
    tmp_path: Path,
) -> None:
    """A message whose CRC is called something no pattern recognises (Pruef_1): a map that
    misspells it at the message level gets one line, not a counter-only message."""
    from hil.errors import MapError
    from hil.signal_map import load_signal_map

    dbc = VEHICLE_DBC.replace("SG_ IGNITION_CRC ", "SG_ Pruef_1 ")
    smap = _map_on(
        tmp_path,
        dbc,
        (
            "      IGNITION:\n        Terminal15: ignition\n",
            "      IGNITION:\n        e2e: {crc_signal: Pruef_l}\n"
            "        signals: {Terminal15: ignition}\n",
        ),
    )
    with pytest.raises(MapError) as info:
        load_signal_map(smap, warn=lambda text: None)
    text = str(info.value)
    assert "\n" not in text and "buses.vehicle.send.IGNITION.e2e: crc_signal: 'Pruef_l'" in text
    assert "names no signal of message IGNITION (it has Pruef_1, IGNITION_Counter" in text


def test_e2e_none_leaves_a_message_unchecked_on_purpose(tmp_path: Path) -> None:
    from hil.signal_map import load_signal_map

    text = _builtin(SIGNAL_MAP).replace(RX_CLUTCH[0], RX_CLUTCH[1].replace("{E2E}", "none"))
    path = tmp_path / "map.yaml"
    path.write_text(text)
    smap = load_signal_map(path, warn=lambda text: None)
    assert smap.buses["plant"].db.by_name("TCU_CLUTCH_CMD").e2e is None
    assert smap.buses["vehicle"].db.by_name("ENG_1").e2e is not None


def test_a_tcu_map_message_e2e_name_the_message_lacks_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = _builtin(TCU_MAP)
    old = "      TCU_CLUTCH_CMD:\n        Clutch1PressureCmd: clutch1_pressure_cmd_bar\n"
    assert old in text
    text = text.replace(
        old,
        "      TCU_CLUTCH_CMD:\n        e2e: {counter_signal: AliveCnt}\n        signals:\n"
        "          Clutch1PressureCmd: clutch1_pressure_cmd_bar\n",
    )
    text = text.replace(
        "          Clutch1PressureCmd: clutch1_pressure_cmd_bar\n"
        "        Clutch2PressureCmd: clutch2_pressure_cmd_bar\n",
        "          Clutch1PressureCmd: clutch1_pressure_cmd_bar\n"
        "          Clutch2PressureCmd: clutch2_pressure_cmd_bar\n",
    )
    err = _refused(tmp_path, capsys, tcu_map=text)
    assert _names(err, tmp_path / "tcu_map.yaml", "buses.plant: "), err
    assert "message TCU_CLUTCH_CMD: signal(s) TCU_CLUTCH_CMD_CRC, TCU_CLUTCH_CMD_Counter" in err
    assert "counter_signal 'AliveCnt'" in err


def test_a_tcu_map_physical_field_onto_a_signal_too_narrow_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The TCU map puts engine speed (0-6000 rpm) on the pedal signal [0, 101.6]: the run is
    refused before anything runs, as the bench map's own quantities are."""
    text = _builtin(TCU_MAP)
    old = "        EngineSpeed: engine_speed_rpm\n        EngineTorqueActual: engine_torque_nm\n"
    old += "        AcceleratorPedal: pedal_pct\n"
    assert old in text
    text = text.replace(
        old,
        "        EngineSpeed: pedal_pct\n        EngineTorqueActual: engine_torque_nm\n"
        "        AcceleratorPedal: engine_speed_rpm\n",
    )
    err = _refused(tmp_path, capsys, tcu_map=text)
    assert _names(err, tmp_path / "tcu_map.yaml", "buses.vehicle.receive.ENG_1.AcceleratorPedal: ")
    assert "range [0, 101.2] cannot hold engine_speed_rpm (needs [0, 6000] rpm)" in err, err


def test_hil_tcu_refuses_a_physical_field_onto_a_signal_too_narrow(tmp_path: Path) -> None:
    """The same check when the reference TCU runs alone (``hil tcu``), before it starts."""
    import subprocess
    import sys

    text = _builtin(TCU_MAP)
    old = "        EngineSpeed: engine_speed_rpm\n        EngineTorqueActual: engine_torque_nm\n"
    old += "        AcceleratorPedal: pedal_pct\n"
    text = text.replace(
        old,
        "        EngineSpeed: pedal_pct\n        EngineTorqueActual: engine_torque_nm\n"
        "        AcceleratorPedal: engine_speed_rpm\n",
    )
    path = tmp_path / "tcu_map.yaml"
    path.write_text(text)
    argv = ["--bus", "vehicle=virtual:tn1", "--bus", "plant=virtual:tn2", "--tcu-map", str(path)]
    proc = subprocess.run(
        [sys.executable, "-m", "hil", "tcu", *argv, "--duration", "0.1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, lines
    assert "buses.vehicle.receive.ENG_1.AcceleratorPedal: " in lines[0]
    assert "cannot hold engine_speed_rpm" in lines[0]


def test_an_extending_map_cannot_empty_a_bus_by_listing_only_its_dbc(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``buses: {vehicle: {dbc: my.dbc}}`` over the default map replaced the vehicle bus with
    one that binds nothing: the bench sent no vehicle frame, supervised none, and a run
    without checks passed.  Refused in one line naming the bus."""
    (tmp_path / "my.dbc").write_bytes((ROOT / "dbc" / "vehicle.dbc").read_bytes())
    text = "version: 1\nextends: builtin:default_map.yaml\nbuses:\n  vehicle:\n    dbc: my.dbc\n"
    err = _refused(tmp_path, capsys, signal_map=text)
    assert _names(err, tmp_path / "map.yaml", "buses.vehicle: replaces the extended map's bus"), err
    assert "binds no message" in err
