"""The signal map is checked against the DBC on load; each mistake is one line naming it."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from hil.errors import MapError
from hil.resources import dbc_dir
from hil.signal_map import load_signal_map

DEFAULT_MAP = (dbc_dir() / "default_map.yaml").read_text()


def _write_map(tmp_path: Path, text: str) -> Path:
    for dbc in ("vehicle.dbc", "plant_io.dbc"):
        shutil.copy(dbc_dir() / dbc, tmp_path / dbc)
    path = tmp_path / "map.yaml"
    path.write_text(text)
    return path


def test_default_map_binds_every_bus_both_ways() -> None:
    smap = load_signal_map()
    assert set(smap.buses) == {"vehicle", "plant"}
    sent = {s.codec.name for b in smap.buses.values() for s in b.send}
    received = {r.codec.name for b in smap.buses.values() for r in b.receive}
    assert {"ENG_1", "ESP_WHEELS", "MECH_SPEEDS", "MECH_RAILS"} <= sent
    assert {"TCU_ENG_REQ", "TCU_CLUTCH_CMD", "TCU_RAIL_CMD"} <= received
    clutch = next(r for r in smap.buses["plant"].receive if r.codec.name == "TCU_CLUTCH_CMD")
    assert clutch.on_invalid == "safe"
    assert all(s.safe_value == 0.0 for s in clutch.signals)
    rails = next(r for r in smap.buses["plant"].receive if r.codec.name == "TCU_RAIL_CMD")
    assert [s.safe_quantity for s in rails.signals] == [f"rail{i}_position_mm" for i in range(1, 5)]


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("      ENG_2:\n", "      ENG_9:\n", "message 'ENG_9' is not in the DBC (DBC vehicle.dbc)"),
        (
            "EngineSpeed: engine_speed_rpm",
            "EngineSpeedX: engine_speed_rpm",
            "signal 'EngineSpeedX' is not in message 'ENG_1'",
        ),
        (
            "EngineSpeed: engine_speed_rpm",
            "EngineSpeed: engine_speed_rpmx",
            "'engine_speed_rpmx' is not a sensor quantity",
        ),
        (
            "EngineSpeed: engine_speed_rpm",
            "EngineSpeed: vehicle_speed_kmh",
            "has unit 'rpm' but vehicle_speed_kmh is in 'km/h'",
        ),
        (
            "AcceleratorPedal: pedal_pct",
            "DtcCount: pedal_pct",
            "signal 'DtcCount' is not in message 'ENG_1'",
        ),
        (
            "{input: clutch1_pressure_cmd_bar, safe: 0.0}",
            "{input: clutch1_pressure_cmd_bar}",
            "on_invalid is 'safe' but the signal has no 'safe' value",
        ),
        (
            "{input: clutch2_pressure_cmd_bar, safe: 0.0}",
            "{input: clutch1_pressure_cmd_bar, safe: 0.0}",
            "'clutch1_pressure_cmd_bar' is already driven by",
        ),
        (
            "        on_invalid: safe",
            "        on_invalid: maybe",
            "on_invalid: 'maybe' is not one of safe, hold",
        ),
        ("dbc: plant_io.dbc", "dbc: nothere.dbc", "nothere.dbc"),
        ("{observe: tcu_state}", "{observe: tcu state}", "must be an identifier"),
        ("version: 1", "version: 7", "line 19: version: 7 is not supported (expected 1)"),
        (
            "{input: rail1_target_mm, safe: rail1_position_mm}",
            "{input: rail1_target_mm, safe: rail1_nowhere}",
            "'rail1_nowhere' is not a sensor",
        ),
        (
            "{input: clutch1_pressure_cmd_bar, safe: 0.0}",
            "{input: clutch1_pressure_cmd_bar, safe: .nan}",
            "safe: expected a finite number, got nan",  # refused with its line and key
        ),
        (
            "        Shaft2Speed: shaft2_speed_rpm\n",
            "        Shaft2Speed: shaft2_speed_rpm\n        Shaft2Speed: shaft1_speed_rpm\n",
            "duplicate key 'Shaft2Speed' (first given on line",
        ),
        (
            "    receive:\n      TCU_CLUTCH_CMD:",
            "      TCU_CLUTCH_CMD:\n        Clutch1PressureCmd: clutch1_pressure_bar\n"
            "    receive:\n      TCU_CLUTCH_CMD:",
            "the bench sends this message on this bus too",
        ),
    ],
)
def test_bad_map_entry_is_one_clear_line(tmp_path: Path, old: str, new: str, expected: str) -> None:
    assert old in DEFAULT_MAP
    path = _write_map(tmp_path, DEFAULT_MAP.replace(old, new, 1))
    with pytest.raises(MapError) as info:
        load_signal_map(path)
    message = str(info.value)
    assert "\n" not in message
    assert re.match(rf"{re.escape(str(path))}: line \d+: [\w.\[\]]+: ", message), message
    assert expected in message


def test_range_that_cannot_hold_the_quantity_is_refused(tmp_path: Path) -> None:
    path = _write_map(tmp_path, DEFAULT_MAP)
    dbc = tmp_path / "vehicle.dbc"
    dbc.write_text(
        dbc.read_text().replace(
            "SG_ EngineSpeed : 16|16@1+ (0.25,0) [0|16383]",
            "SG_ EngineSpeed : 16|16@1+ (0.25,0) [0|4000]",
        )
    )
    with pytest.raises(MapError, match=r"range \[0, 4000\] cannot hold engine_speed_rpm"):
        load_signal_map(path)


def test_broken_yaml_names_the_line(tmp_path: Path) -> None:
    path = _write_map(tmp_path, DEFAULT_MAP + "\n  : - [\n")
    with pytest.raises(MapError, match=r"map.yaml: line \d+: invalid YAML"):
        load_signal_map(path)


def test_missing_map_file(tmp_path: Path) -> None:
    with pytest.raises(MapError, match="cannot read signal map"):
        load_signal_map(tmp_path / "absent.yaml")


def test_a_map_that_sends_nothing_is_refused(tmp_path: Path) -> None:
    text = DEFAULT_MAP
    for block in (
        "ENG_1",
        "ENG_2",
        "SELECTOR",
        "ESP_WHEELS",
        "ESP_BRAKE",
        "MECH_SPEEDS",
        "MECH_CLUTCH",
        "MECH_RAILS",
        "MECH_TEMPS",
    ):
        assert f"      {block}:\n" in text
    lines, out, skipping = text.splitlines(keepends=True), [], False
    for line in lines:
        if line.startswith("    send:"):
            skipping = True
            out.append("    send: {}\n")
            continue
        if skipping and line.startswith("    receive:"):
            skipping = False
        if not skipping:
            out.append(line)
    path = _write_map(tmp_path, "".join(out))
    with pytest.raises(MapError, match="no bus has a 'send' section"):
        load_signal_map(path)


def test_a_map_that_is_not_utf8(tmp_path: Path) -> None:
    path = _write_map(tmp_path, "")
    path.write_bytes(b"version: 1\nbuses: \xff\xfe\n")
    with pytest.raises(MapError, match="not UTF-8 text"):
        load_signal_map(path)
