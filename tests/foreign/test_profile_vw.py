"""The VW-style E2E profile: CRC-8H2F against AUTOSAR's published vectors and a bitwise
reference of VW's algorithm, round trips through the codec for every counter value, corruption
and a wrong magic byte detected, a missing DataIDList refused at load."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from hil.can.codec import BusDatabase
from hil.can.e2e import E2EConfig, E2EMessageSpec, get_profile, known_profiles
from hil.can.profiles_vw import VW_DATA_ID_LISTS, VW_PROFILE, VwCrc8Profile, crc8_h2f
from hil.errors import DbcError, MapError
from hil.signal_map import SignalMap, load_signal_map

# AUTOSAR SWS CRC Library, Crc_CalculateCRC8H2F check values.
AUTOSAR_H2F_VECTORS = [
    ("00000000", 0x12),
    ("F20183", 0xC2),
    ("0FAA0055", 0xC6),
    ("00FF5511", 0x77),
    ("332255AABBCCDDEEFF", 0x11),
    ("926B55", 0x33),
    ("FFFFFFFF", 0x6C),
]
FOREIGN_E2E = E2EConfig(
    profile="vw_crc8_h2f",
    crc_signal="{message}_CRC",
    counter_signal="{message}_BZ",
    data_id_attribute="E2E_DataID",
)


def bitwise_h2f(data: bytes) -> int:
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def vw_reference(data: bytes, magic: tuple[int, ...]) -> int:
    """VW's checksum as published (opendbc): CRC-8H2F over bytes 1.. then magic[counter]."""
    counter = data[1] & 0x0F
    return bitwise_h2f(bytes(data[1:]) + bytes([magic[counter]]))


def test_check_value_of_123456789() -> None:
    assert crc8_h2f(b"123456789") == 0xDF


@pytest.mark.parametrize(("hex_data", "expected"), AUTOSAR_H2F_VECTORS)
def test_autosar_vectors(hex_data: str, expected: int) -> None:
    assert crc8_h2f(bytes.fromhex(hex_data)) == expected


def test_profile_is_registered() -> None:
    assert "vw_crc8_h2f" in known_profiles()
    assert get_profile("vw_crc8_h2f") is VW_PROFILE
    assert VW_PROFILE.counter_modulo == 16


def test_profile_matches_vw_reference_on_random_frames() -> None:
    rng = random.Random(7)
    profile = VwCrc8Profile()
    for data_id, magic in VW_DATA_ID_LISTS.items():
        spec = E2EMessageSpec("X_CRC", "X_BZ", data_id, 16)
        for _ in range(50):
            data = bytes(rng.randrange(256) for _ in range(8))
            assert profile.compute(spec, data, data[1] & 0x0F) == vw_reference(data, magic)


def test_crc_byte_elsewhere_is_skipped() -> None:
    spec = E2EMessageSpec("X_CRC", "X_BZ", 0x121, 16, crc_byte=7)
    data = bytes(range(1, 9))
    magic = VW_DATA_ID_LISTS[0x121]
    expected = bitwise_h2f(data[:7] + bytes([magic[3]]))
    assert VW_PROFILE.compute(spec, data, 3) == expected
    assert VW_PROFILE.check(spec, data[:7] + bytes([expected]), 3)


@pytest.fixture(scope="module")
def foreign_dbs(foreign_map: SignalMap) -> dict[str, BusDatabase]:
    return {name: bus.db for name, bus in foreign_map.buses.items()}


def test_every_counter_round_trips_through_the_codec(foreign_dbs: dict[str, BusDatabase]) -> None:
    codecs = [c for db in foreign_dbs.values() for c in db.codecs.values()]
    assert {c.name for c in codecs if c.e2e is None} == {"ESP_19", "Getriebe_14"}
    protected = [c for c in codecs if c.e2e is not None]
    for codec in protected:
        values = {n: v for n, v in codec.initial_values().items() if v == v}
        for counter in range(16):
            data = codec.encode(values, counter)
            assert codec.check_e2e(data) == (True, counter), (codec.name, counter)
            assert codec.next_counter(counter) == (counter + 1) % 16


def test_corruption_and_a_wrong_magic_byte_are_detected(
    foreign_dbs: dict[str, BusDatabase],
) -> None:
    codec = foreign_dbs["vehicle"].by_name("Motor_20")
    data = codec.encode({"MO_Drehzahl": 2500.0, "MO_Ist_Moment": 120.0}, 9)
    for bit in range(8, 64):  # every single-bit error outside the CRC byte
        bad = bytearray(data)
        bad[bit // 8] ^= 1 << (bit % 8)
        assert not codec.check_e2e(bytes(bad))[0], bit
    assert not codec.check_e2e(codec.encode({}, 9, corrupt_crc=True))[0]
    # the same payload protected with another message's magic bytes is refused
    other = VwCrc8Profile("other", {0x121: VW_DATA_ID_LISTS[0x0FD]})
    assert not other.check(codec.e2e, data, 9)  # type: ignore[arg-type]


def test_counter_is_part_of_the_crc(foreign_dbs: dict[str, BusDatabase]) -> None:
    codec = foreign_dbs["plant"].by_name("Mech_Kupplung_Soll_01")
    payloads = {codec.encode({"MX_p_K1_Soll": 5.0}, c) for c in range(16)}
    assert len({p[0] for p in payloads}) > 8  # CRC bytes differ with the counter


def test_a_message_without_a_data_id_list_is_refused(tmp_path: Path) -> None:
    dbc = tmp_path / "unknown.dbc"
    text = (Path(__file__).parents[2] / "dbc/foreign/mqb_vehicle.dbc").read_text()
    dbc.write_text(text.replace('BA_ "E2E_DataID" BO_ 289 289;', 'BA_ "E2E_DataID" BO_ 289 4660;'))
    with pytest.raises(DbcError, match=r"no DataIDList .* 0x1234 .* Motor_20_CRC"):
        BusDatabase.load(dbc, e2e=FOREIGN_E2E)


def test_a_map_with_an_unknown_profile_names_the_map(tmp_path: Path, foreign_dir: Path) -> None:
    text = (foreign_dir / "mqb_map.yaml").read_text().replace("vw_crc8_h2f", "vw_crc8_nope")
    bad = foreign_dir / "mqb_map.yaml"
    path = tmp_path / "map.yaml"
    path.write_text(text.replace("dbc: mqb_", f"dbc: {bad.parent}/mqb_"))
    expected = r"map\.yaml: line \d+: e2e\.profile: .*vw_crc8_nope.* not known \(known: .*none\)"
    with pytest.raises(MapError, match=expected):
        load_signal_map(path)


def test_table_validation() -> None:
    with pytest.raises(ValueError, match="16 bytes"):
        VwCrc8Profile("short", {1: (1, 2, 3)})


def _with_dbc_list(tmp_path: Path, attribute_value: str) -> Path:
    """The foreign vehicle DBC with Motor_20 moved to a data ID no table knows, its 16 magic
    bytes given in the DBC's own DataIDList attribute instead."""
    text = (Path(__file__).parents[2] / "dbc/foreign/mqb_vehicle.dbc").read_text()
    text = text.replace('BA_ "E2E_DataID" BO_ 289 289;', 'BA_ "E2E_DataID" BO_ 289 4660;')
    text = text.replace("BA_DEF_ BO_ ", 'BA_DEF_ BO_  "DataIDList" STRING ;\nBA_DEF_ BO_ ', 1)
    text = text.replace(
        'BA_ "E2E_DataID" BO_ 289 4660;',
        f'BA_ "E2E_DataID" BO_ 289 4660;\nBA_ "DataIDList" BO_ 289 "{attribute_value}";',
    )
    dbc = tmp_path / "listed.dbc"
    dbc.write_text(text)
    return dbc


def test_the_dbc_can_carry_the_magic_bytes_itself(tmp_path: Path) -> None:
    magic = tuple(range(0x10, 0x20))
    dbc = _with_dbc_list(tmp_path, " ".join(f"{b:02X}" for b in magic))
    codec = BusDatabase.load(dbc, e2e=FOREIGN_E2E).by_name("Motor_20")
    assert codec.e2e is not None and codec.e2e.data_id_list == magic
    rng = random.Random(3)
    for counter in range(16):
        values = {name: 0.0 for name in codec.signal_names}
        data = codec.encode(values, counter)
        assert codec.check_e2e(data) == (True, counter)
        assert codec.crc_byte_index() == 0
        assert data[0] == vw_reference(bytes(data), magic)  # the DBC's bytes, not a table's
        corrupted = bytearray(data)
        corrupted[rng.randrange(1, len(data))] ^= 1 << rng.randrange(8)
        assert codec.check_e2e(bytes(corrupted))[0] is False


def test_a_malformed_dbc_list_is_one_clear_line(tmp_path: Path) -> None:
    dbc = _with_dbc_list(tmp_path, "01 02 03")
    with pytest.raises(DbcError, match=r"listed\.dbc: message Motor_20: DataIDList must be 16 hex"):
        BusDatabase.load(dbc, e2e=FOREIGN_E2E)
