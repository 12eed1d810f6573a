"""A production matrix loads unmodified: what it lacks or says differently is said in the map.

Each test writes a small DBC in the way real K-matrices get things "wrong" for a bench (broken
messages nobody maps, a standard and an extended frame with one number, no cycle times, OEM unit
spellings, CRC signals all named CHECKSUM) and a map that extends the default one, and checks
what loads, what warns and the one error line naming file, entry and problem.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from hil.can.codec import BusDatabase, MessageSettings
from hil.can.e2e import E2EConfig
from hil.errors import DbcError, MapError
from hil.resources import dbc_dir
from hil.signal_map import load_signal_map

HEADER = 'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: BENCH TCU\n\n'
ATTRS = (
    'BA_DEF_ BO_  "GenMsgCycleTime" INT 0 65535;\nBA_DEF_DEF_  "GenMsgCycleTime" 0;\n'
)


def write(tmp_path: Path, body: str, name: str = "car.dbc") -> Path:
    path = tmp_path / name
    path.write_text(HEADER + body)
    return path


BROKEN_UNMAPPED = (
    "BO_ 1 Infotainment: 2 BENCH\n"
    ' SG_ A : 0|8@1+ (1,0) [0|255] "" TCU\n'
    ' SG_ B : 4|8@1+ (1,0) [0|255] "" TCU\n'
    ' SG_ C : 12|8@1+ (1,0) [0|255] "" TCU\n\n'
)
ENGINE = (
    "BO_ 256 Engine: 8 BENCH\n"
    ' SG_ Speed : 0|16@1+ (0.25,0) [0|16383.5] "Unit_MinutInver" TCU\n'
    ' SG_ CHECKSUM : 56|8@1+ (1,0) [0|255] "" TCU\n'
    ' SG_ COUNTER : 48|4@1+ (1,0) [0|15] "" TCU\n\n'
)
# the same number as an extended frame: another message
ENGINE_EXT = (
    "BO_ 2147483904 Diag_Engine: 8 BENCH\n"
    ' SG_ Speed2 : 0|16@1+ (1,0) [0|65535] "" TCU\n\n'
)


def test_a_broken_message_the_map_does_not_use_is_a_warning(tmp_path: Path) -> None:
    path = write(tmp_path, BROKEN_UNMAPPED + ENGINE + ENGINE_EXT)
    said: list[str] = []
    unchecked = MessageSettings(cycle_ms=10, e2e=E2EConfig(profile="none"))
    db = BusDatabase.load(path, messages={"Engine": unchecked}, warn=said.append)
    assert [c.name for c in db.codecs.values()] == ["Engine", "Diag_Engine"]
    assert said == [
        f"{path}: message Infotainment is not in the map and is ignored: "
        "signals A and B overlap; signal C ends past the message's 2 bytes"
    ]
    # E2E resolved only for the mapped message: CHECKSUM/COUNTER look like E2E but match no
    # pattern of the default configuration: supervision would be off without a word, so the
    # map must use them or say e2e: none (above) for the message
    with pytest.raises(DbcError, match="CHECKSUM, COUNTER look like a CRC or an alive counter"):
        BusDatabase.load(path, messages={"Engine": MessageSettings(cycle_ms=10)})


def test_a_broken_message_the_map_uses_is_an_error_naming_file_message_and_signals(
    tmp_path: Path,
) -> None:
    path = write(tmp_path, BROKEN_UNMAPPED + ENGINE)
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path, messages={"Infotainment": MessageSettings()})
    assert str(info.value) == (
        f"{path}: message Infotainment: signals A and B overlap; signal C ends past the "
        "message's 2 bytes"
    )


def test_standard_and_extended_frames_with_one_number_are_two_messages(tmp_path: Path) -> None:
    path = write(tmp_path, ENGINE + ENGINE_EXT.replace("2147483904", str(0x80000100)))
    db = BusDatabase.load(path, messages={})
    std, ext = db.by_key(0x100, False), db.by_key(0x100, True)
    assert std is not None and ext is not None
    assert (std.name, ext.name) == ("Engine", "Diag_Engine")
    assert std.key != ext.key


def test_cycle_ms_of_the_map_wins_over_the_dbc(tmp_path: Path) -> None:
    body = ENGINE + ATTRS + 'BA_ "GenMsgCycleTime" BO_ 256 20;\n'
    path = write(tmp_path, body)
    off = E2EConfig(profile="none")  # CHECKSUM/COUNTER left unchecked, as the map says
    assert BusDatabase.load(path, messages={"Engine": MessageSettings(e2e=off)}).by_name(
        "Engine"
    ).cycle_time_ms == 20
    assert BusDatabase.load(
        path, messages={"Engine": MessageSettings(cycle_ms=10, e2e=off)}
    ).by_name("Engine").cycle_time_ms == 10


def test_e2e_several_patterns_crc_in_the_last_byte_and_data_id_from_the_map(
    tmp_path: Path,
) -> None:
    path = write(tmp_path, ENGINE)
    config = E2EConfig(
        crc_signal=("{message}_CRC", "CHECKSUM"), counter_signal=("{message}_BZ", "COUNTER"),
        data_id=0x1234,
    )
    db = BusDatabase.load(path, messages={"Engine": MessageSettings(e2e=config)})
    codec = db.by_name("Engine")
    assert codec.e2e is not None
    assert (codec.e2e.crc_signal, codec.e2e.counter_signal) == ("CHECKSUM", "COUNTER")
    assert (codec.e2e.crc_byte, codec.e2e.data_id, codec.e2e.counter_bit) == (7, 0x1234, 48)
    payload = codec.encode({"Speed": 800.0}, 5)
    assert codec.check_e2e(payload) == (True, 5)
    bad = bytearray(payload)
    bad[7] ^= 1
    assert codec.check_e2e(bytes(bad))[0] is False


def test_a_counter_without_crc_is_a_counter_only_message(tmp_path: Path) -> None:
    path = write(tmp_path, ENGINE.replace("CHECKSUM", "Spare"))
    config = E2EConfig(crc_signal="CHECKSUM", counter_signal="COUNTER")
    codec = BusDatabase.load(path, messages={"Engine": MessageSettings(e2e=config)}).by_name(
        "Engine"
    )
    assert codec.e2e is not None and codec.e2e.counter_only
    assert codec.e2e.counter_modulo == 16  # the counter signal's whole 4-bit range
    assert codec.check_e2e(codec.encode({}, 9)) == (True, 9)


def test_e2e_none_switches_protection_off(tmp_path: Path) -> None:
    path = write(tmp_path, ENGINE)
    config = E2EConfig(profile="none", crc_signal="CHECKSUM", counter_signal="COUNTER")
    said: list[str] = []
    codec = BusDatabase.load(
        path, messages={"Engine": MessageSettings(e2e=config)}, warn=said.append
    ).by_name("Engine")
    assert codec.e2e is None and said == []


# ------------------------------------------------------------------ maps
def map_text(dbc: str, send: str, extra: str = "") -> str:
    return (
        "version: 1\nextends: builtin:default_map.yaml\n"
        "buses:\n  vehicle:\n    dbc: " + dbc + "\n" + extra + "    send:\n" + send
        + "    receive:\n      TCU_ENG_REQ:\n        on_invalid: safe\n        signals:\n"
        "          InterventionType: {input: engine_intervention, safe: 0}\n"
    )


def vehicle_with(tmp_path: Path, extra_dbc: str) -> Path:
    text = (dbc_dir() / "vehicle.dbc").read_text()
    cut = text.index("\nBO_ ")  # the new message goes before the DBC's first one
    body = text[:cut] + "\n" + extra_dbc + text[cut:]
    path = tmp_path / "car.dbc"
    path.write_text(body)
    return path


def test_map_cycle_ms_units_and_builtin_dbc(tmp_path: Path) -> None:
    vehicle_with(tmp_path, ENGINE.replace("BO_ 256 Engine", "BO_ 1536 Engine"))
    path = tmp_path / "map.yaml"
    path.write_text(
        map_text(
            "car.dbc",
            "      Engine:\n        cycle_ms: 10\n        e2e: none\n        signals:\n"
            "          Speed: engine_speed_rpm\n",
        )
    )
    smap = load_signal_map(path, warn=lambda text: None)
    engine = next(s for s in smap.buses["vehicle"].send if s.codec.name == "Engine")
    assert engine.codec.cycle_time_ms == 10 and engine.codec.e2e is None
    assert smap.buses["plant"].db.path == dbc_dir() / "plant_io.dbc"  # inherited bus


def test_map_without_cycle_time_names_the_message(tmp_path: Path) -> None:
    vehicle_with(tmp_path, ENGINE.replace("BO_ 256 Engine", "BO_ 1536 Engine"))
    path = tmp_path / "map.yaml"
    path.write_text(
        map_text(
            "car.dbc",
            "      Engine:\n        e2e: none\n        signals:\n"
            "          Speed: engine_speed_rpm\n",
        )
    )
    with pytest.raises(MapError) as info:
        load_signal_map(path, warn=lambda text: None)
    assert str(info.value) == (
        f"{path}: line 7: buses.vehicle.send.Engine: message Engine has no cycle time: the DBC "
        "gives no GenMsgCycleTime for it; set cycle_ms for it in the map (DBC car.dbc)"
    )


@pytest.mark.parametrize(
    ("signal", "expected"),
    [
        (
            "Speed: {quantity: engine_speed_rpm, unit: km/h}",
            "buses.vehicle.send.Engine.signals.Speed: signal Engine.Speed has unit 'km/h' "
            "(the map's unit:) but engine_speed_rpm is in 'rpm'",
        ),
        ("Speed: {quantity: engine_speed_rpm, colour: red}", "unknown key 'colour'"),
        ("Nope: engine_speed_rpm", "signal 'Nope' is not in message 'Engine'"),
    ],
)
def test_map_errors_name_file_entry_and_problem(tmp_path: Path, signal: str, expected: str) -> None:
    vehicle_with(tmp_path, ENGINE.replace("BO_ 256 Engine", "BO_ 1536 Engine"))
    path = tmp_path / "map.yaml"
    path.write_text(
        map_text("car.dbc", "      Engine:\n        cycle_ms: 10\n        e2e: none\n"
                 f"        signals:\n          {signal}\n")
    )
    with pytest.raises(MapError) as info:
        load_signal_map(path, warn=lambda text: None)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and "\n" not in text
    assert expected in text


def test_a_unit_override_accepts_an_oem_spelling(tmp_path: Path) -> None:
    vehicle_with(
        tmp_path,
        ENGINE.replace("BO_ 256 Engine", "BO_ 1536 Engine").replace("Unit_MinutInver", "Upm/4"),
    )
    path = tmp_path / "map.yaml"
    send = "      Engine:\n        cycle_ms: 10\n        e2e: none\n        signals:\n"
    path.write_text(map_text("car.dbc", send + "          Speed: engine_speed_rpm\n"))
    with pytest.raises(MapError, match="has unit 'Upm/4'"):
        load_signal_map(path, warn=lambda text: None)
    path.write_text(
        map_text("car.dbc", send + "          Speed: {quantity: engine_speed_rpm, unit: rpm}\n")
    )
    load_signal_map(path, warn=lambda text: None)


def test_two_e2e_settings_for_one_message_is_an_error(tmp_path: Path) -> None:
    vehicle_with(tmp_path, ENGINE.replace("BO_ 256 Engine", "BO_ 1536 Engine"))
    path = tmp_path / "map.yaml"
    path.write_text(
        map_text(
            "car.dbc",
            "      Engine:\n        cycle_ms: 10\n        e2e: none\n        signals:\n"
            "          Speed: engine_speed_rpm\n",
            extra="    messages:\n      Engine: {e2e: {counter_signal: COUNTER}}\n",
        )
    )
    with pytest.raises(MapError) as info:
        load_signal_map(path, warn=lambda text: None)
    assert str(info.value) == (
        f"{path}: line 9: buses.vehicle.send.Engine: a second E2E setting for message Engine "
        "(the first is at buses.vehicle.messages.Engine, line 7)"
    )


def test_cli_bad_map_is_one_line_exit_2_and_no_run_folder(tmp_path: Path) -> None:
    path = tmp_path / "map.yaml"
    path.write_text("version: 1\nextends: builtin:default_map.yaml\ncolour: red\n")
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "hil", "run", str(Path("scenarios/launch_and_shift.yaml")
                                                .resolve()),
         "--signal-map", str(path), "--out", str(out)],
        capture_output=True, text=True, cwd=Path(__file__).parents[2], check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"error: {path}: line 3: unknown key 'colour'; expected one " \
        "of buses, diagnostics, e2e, extends, reserved_names, version"
    assert not out.exists()


def test_sna_outside_the_range_is_sendable(tmp_path: Path) -> None:
    body = (
        "BO_ 256 Wheel: 2 BENCH\n"
        ' SG_ Speed : 0|16@1+ (0.01,0) [0|300] "km/h" TCU\n\n'
        'VAL_ 256 Speed 65535 "SNA" ;\n'
    )
    codec = BusDatabase.load(write(tmp_path, body)).by_name("Wheel")
    assert codec.encode({"Speed": 655.35}) == b"\xff\xff"  # the named value, not clamped
    assert codec.encode({"Speed": 400.0}) == (30000).to_bytes(2, "little")  # clamped
    assert codec.encode({"Speed": math.nan}) == b"\xff\xff"
    assert math.isnan(codec.decode(b"\xff\xff")["Speed"])


# ------------------------------------------------------------------ values
LEVER = (
    "BO_ 1536 Lever: 4 BENCH\n"
    ' SG_ Pos : 0|4@1+ (1,0) [0|15] "" TCU\n'
    ' SG_ Pos_inv : 8|4@1+ (1,0) [0|15] "" TCU\n'
    ' SG_ Mode : 16|8@1+ (1,0) [0|255] "" TCU\n\n'
    'VAL_ 1536 Pos 1 "Parken" 2 "Rueck" 3 "Leer" 8 "Fahren" 15 "Ungueltig" ;\n'
    'VAL_ 1536 Mode 0 "Eco" 1 "Normal" 254 "Fehler" ;\n'
)


def lever_map(tmp_path: Path, signals: str, top: str = "") -> Path:
    vehicle_with(tmp_path, LEVER)
    path = tmp_path / "map.yaml"
    path.write_text(
        map_text(
            "car.dbc",
            "      Lever:\n        cycle_ms: 20\n        signals:\n" + signals,
        ).replace("version: 1\n", "version: 1\n" + top)
    )
    return path


# no sport position on this car: S is paired with Fahren on purpose (an unpaired S is refused:
# it would go out as the Error value)
NAMES = "values: {P: Parken, R: Rueck, N: Leer, D: Fahren, S: Fahren}"


def test_enum_by_value_table_name_constant_and_inverted_copy(tmp_path: Path) -> None:
    path = lever_map(
        tmp_path,
        f"          Pos: {{quantity: selector_lever, {NAMES}}}\n"
        "          Pos_inv: {inverted_of: Pos}\n"
        "          Mode: {constant: Normal}\n",
    )
    smap = load_signal_map(path, warn=lambda text: None)
    lever = next(s for s in smap.buses["vehicle"].send if s.codec.name == "Lever")
    (_, table), = lever.enums
    assert table[3.0] == 8.0  # D is 8 on this matrix
    payload = lever.codec.encode({"Pos": table[3.0]})
    assert payload[0] == 0x08 and payload[1] == 0x07 and payload[2] == 1  # ~8 & 0xF; Normal


def test_a_value_table_name_not_in_the_dbc_is_one_line(tmp_path: Path) -> None:
    path = lever_map(
        tmp_path, "          Pos: {quantity: selector_lever, values: {D: Drive}}\n"
    )
    with pytest.raises(MapError) as info:
        load_signal_map(path, warn=lambda text: None)
    assert str(info.value) == (
        f"{path}: line 10: buses.vehicle.send.Lever.signals.Pos.values: Lever.Pos: the value "
        "table has no name 'Drive' (it has Parken, Rueck, Leer, Fahren, Ungueltig) (DBC car.dbc)"
    )


def test_reserved_names_in_any_language_and_configurable(tmp_path: Path) -> None:
    path = lever_map(tmp_path, f"          Pos: {{quantity: selector_lever, {NAMES}}}\n")
    codec = next(
        s for s in load_signal_map(path, warn=lambda t: None).buses["vehicle"].send
        if s.codec.name == "Lever"
    ).codec
    assert math.isnan(codec.decode(bytes([15, 0, 0, 0]))["Pos"])  # "Ungueltig"
    assert math.isnan(codec.decode(bytes([0, 0, 254, 0]))["Mode"])  # "Fehler"
    path = lever_map(
        tmp_path, f"          Pos: {{quantity: selector_lever, {NAMES}}}\n",
        top="reserved_names: [Fehler]\n",
    )
    codec = next(
        s for s in load_signal_map(path, warn=lambda t: None).buses["vehicle"].send
        if s.codec.name == "Lever"
    ).codec
    assert codec.decode(bytes([15, 0, 0, 0]))["Pos"] == 15.0  # no longer reserved
    assert math.isnan(codec.decode(bytes([0, 0, 254, 0]))["Mode"])
