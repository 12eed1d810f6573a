"""CRC-8 SAE J1850 against AUTOSAR's published vectors and a bitwise reference; the default
profile's byte layout; counter and CRC round trips through the codec; corruption detected."""

from __future__ import annotations

import random

import pytest

from hil.can import e2e
from hil.can.codec import BusDatabase, MessageCodec
from hil.can.e2e import (
    Bytes,
    CrcFunction,
    E2EConfig,
    E2EMessageSpec,
    crc8_sae_j1850,
    get_profile,
    known_profiles,
    make_crc8_table,
    register_profile,
)
from hil.resources import dbc_dir

# AUTOSAR SWS CRC Library, CRC8 (SAE J1850) check values.
AUTOSAR_VECTORS = [
    ("00000000", 0x59),
    ("F20183", 0x37),
    ("0FAA0055", 0x79),
    ("00FF5511", 0xB8),
    ("332255AABBCCDDEEFF", 0xCB),
    ("926B55", 0x8C),
    ("FFFFFFFF", 0x74),
]


def bitwise_crc8(data: bytes, poly: int = 0x1D, init: int = 0xFF, xorout: int = 0xFF) -> int:
    crc = init
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ xorout


def test_check_value_of_123456789() -> None:
    assert crc8_sae_j1850(b"123456789") == 0x4B


@pytest.mark.parametrize(("hex_data", "expected"), AUTOSAR_VECTORS)
def test_autosar_vectors(hex_data: str, expected: int) -> None:
    assert crc8_sae_j1850(bytes.fromhex(hex_data)) == expected


def test_table_matches_bitwise_reference_on_random_data() -> None:
    rng = random.Random(1)
    for _ in range(500):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 70)))
        assert crc8_sae_j1850(data) == bitwise_crc8(data)
    assert make_crc8_table(0x2F) != make_crc8_table(0x1D)


def all_protected(*dbs: BusDatabase) -> list[MessageCodec]:
    return [c for db in dbs for c in db.codecs.values() if c.e2e is not None]


@pytest.fixture(scope="module")
def protected(
    vehicle_db: BusDatabase, plant_db: BusDatabase, motorola_db: BusDatabase
) -> list[MessageCodec]:
    codecs = all_protected(vehicle_db, plant_db, motorola_db)
    assert len(codecs) >= 15  # every control message of the default DBCs + the test ones
    return codecs


def test_crc_covers_data_id_then_payload_without_crc_byte(protected: list[MessageCodec]) -> None:
    rng = random.Random(2)
    for codec in protected:
        spec = codec.e2e
        assert spec is not None
        for counter in range(spec.counter_modulo):
            values = {n: rng.uniform(-1e4, 1e4) for n in codec.signal_names}
            payload = codec.encode(values, counter)
            rest = payload[: spec.crc_byte] + payload[spec.crc_byte + 1 :]
            head = bytes([spec.data_id & 0xFF, spec.data_id >> 8])
            assert payload[spec.crc_byte] == bitwise_crc8(head + rest), codec.name


def test_counter_and_crc_round_trip(protected: list[MessageCodec]) -> None:
    for codec in protected:
        assert codec.e2e is not None
        for counter in range(codec.e2e.counter_modulo):
            payload = codec.encode({}, counter)
            assert codec.check_e2e(payload) == (True, counter)
            assert codec.decode(payload)[codec.e2e.counter_signal] == counter


def test_counter_wraps_0_to_14(protected: list[MessageCodec]) -> None:
    codec = protected[0]
    seen = [0]
    for _ in range(30):
        seen.append(codec.next_counter(seen[-1]))
    assert max(seen) == 14 and seen[15] == 0 and seen[16] == 1


def test_counter_from_values_when_not_given(protected: list[MessageCodec]) -> None:
    codec = protected[0]
    assert codec.e2e is not None
    payload = codec.encode({codec.e2e.counter_signal: 7})
    assert codec.check_e2e(payload) == (True, 7)


def test_corrupt_crc_is_detected(protected: list[MessageCodec]) -> None:
    for codec in protected:
        good = codec.encode({}, 5)
        bad = codec.encode({}, 5, corrupt_crc=True)
        assert bad != good
        assert codec.check_e2e(bad) == (False, 5)


def test_every_single_bit_error_is_detected(protected: list[MessageCodec]) -> None:
    for codec in protected:
        payload = bytearray(codec.encode({}, 3))
        for bit in range(8 * len(payload)):
            flipped = bytearray(payload)
            flipped[bit // 8] ^= 1 << (bit % 8)
            assert not codec.check_e2e(flipped)[0], (codec.name, bit)


def test_short_payload_fails_the_check(protected: list[MessageCodec]) -> None:
    codec = protected[0]
    assert codec.check_e2e(codec.encode({}, 1)[:-1]) == (False, None)


def test_unprotected_message_always_passes(vehicle_db: BusDatabase) -> None:
    codec = vehicle_db.by_name("TCU_DISPLAY")
    assert codec.e2e is None and codec.crc_byte_index() is None
    assert codec.check_e2e(b"\xff\xff") == (True, None)


class _XorProfile:
    """A toy second profile: proves callers go through the registry only."""

    name = "test_xor"
    counter_modulo = 16
    counter_bits = 4

    def compute(self, spec: E2EMessageSpec, data: Bytes, counter: int) -> int:
        return self.bind(spec)(data, counter)

    def check(self, spec: E2EMessageSpec, data: Bytes, counter: int) -> bool:
        return self.compute(spec, data, counter) == data[spec.crc_byte]

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        def crc(data: Bytes, counter: int) -> int:
            out = spec.data_id & 0xFF
            for i, byte in enumerate(data):
                if i != spec.crc_byte:
                    out ^= byte
            return out

        return crc


def test_a_registered_profile_is_used_by_the_codec() -> None:
    register_profile(_XorProfile())
    try:
        assert "test_xor" in known_profiles()
        db = BusDatabase.load(dbc_dir() / "vehicle.dbc", E2EConfig(profile="test_xor"))
        codec = db.by_name("ENG_1")
        assert codec.e2e is not None and codec.e2e.counter_modulo == 16
        payload = codec.encode({}, 15)
        expected = codec.e2e.data_id & 0xFF
        for byte in payload[1:]:
            expected ^= byte
        assert payload[0] == expected
        assert codec.check_e2e(payload) == (True, 15)
    finally:
        e2e._PROFILES.pop("test_xor", None)
    with pytest.raises(KeyError, match="test_xor"):
        get_profile("test_xor")


# ------------------------------------------------------------------ AUTOSAR P01 / P02
# Test vectors of the autosar-e2e package's own tests (test/test_p01.py, test/test_p02.py):
# an 8-byte zero payload, data id 0x123 (P01) and DataIDLists of zeros / 0..15 / 1..16 (P02).
def _spec(profile: str, **kw: object) -> E2EMessageSpec:
    from hil.can.e2e import E2EMessageSpec

    base: dict[str, object] = dict(
        crc_signal="CRC", counter_signal="CNT", data_id=0x123, counter_modulo=15, crc_byte=0,
        profile=profile, counter_bit=8, counter_bits=4,
    )
    base.update(kw)
    return E2EMessageSpec(**base)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("profile", "counter", "crc"),
    [
        ("autosar_p01", 0, 0xCC),
        ("autosar_p01", 1, 0x91),
        ("autosar_p01_alt", 0, 0xCE),
        ("autosar_p01_alt", 1, 0x02),
        ("autosar_p01_low", 0, 0xCE),
        ("autosar_p01_low", 1, 0x93),
    ],
)
def test_autosar_p01_matches_the_package_vectors(profile: str, counter: int, crc: int) -> None:
    from hil.can.e2e import get_profile

    data = bytes([0, counter, 0, 0, 0, 0, 0, 0])
    assert get_profile(profile).compute(_spec(profile), data, counter) == crc


@pytest.mark.parametrize(
    ("payload", "data_id_list", "crc"),
    [
        (bytes([0, 1, 0, 0, 0, 0, 0, 0]), bytes(16), 0x45),
        (bytes([0, 2, 2, 3, 4, 5, 6, 7]), bytes(range(16)), 0xBC),
        (bytes([0, 1, 2, 3, 4, 5, 6, 7]), bytes(range(16)), 0x61),
        (bytes([0, 1, 0, 0, 0, 0, 0, 0]), bytes(range(1, 17)), 0x1B),
        (bytes([0, 15, 0, 0, 0, 0, 0, 0]), bytes(range(1, 17)), 0xCD),
        (bytes([0, 0, 0, 0, 0, 0, 0, 0]), bytes(range(1, 17)), 0x0E),
    ],
)
def test_autosar_p02_matches_the_package_vectors(
    payload: bytes, data_id_list: bytes, crc: int
) -> None:
    from hil.can.e2e import get_profile

    spec = _spec("autosar_p02", data_id_list=tuple(data_id_list), counter_modulo=16)
    assert get_profile("autosar_p02").compute(spec, payload, payload[1]) == crc


def test_the_bench_routines_agree_with_the_package() -> None:
    """vw_crc8_h2f is P02 with the CRC in byte 0.  (crc8_sae_j1850 is not P01: AUTOSAR P01
    chains Crc_CalculateCRC8 with start value 0xFF and "not first call", i.e. a register
    starting at 0x00, and inverts the result; the bench's profile starts at 0xFF.)"""
    import random

    from hil.can.e2e import get_profile

    rng = random.Random(7)
    table = tuple(rng.randrange(256) for _ in range(16))
    for _ in range(200):
        counter = rng.randrange(15)
        data = bytes([0, counter | (rng.randrange(16) << 4)]) + bytes(
            rng.randrange(256) for _ in range(6)
        )
        vw = _spec("vw_crc8_h2f", data_id_list=table, counter_modulo=16)
        p02 = _spec("autosar_p02", data_id_list=table, counter_modulo=16)
        assert get_profile("vw_crc8_h2f").compute(vw, data, counter) == get_profile(
            "autosar_p02"
        ).compute(p02, data, counter)


def test_p02_refuses_a_counter_outside_its_fixed_place() -> None:
    from hil.can.e2e import get_profile
    from hil.errors import DbcError

    spec = _spec("autosar_p02", data_id_list=tuple(range(16)), counter_bit=48)
    with pytest.raises(DbcError, match="counter signal CNT must be the low nibble of byte 1"):
        get_profile("autosar_p02").bind(spec)


@pytest.mark.parametrize("crc_byte", range(8))
def test_the_bound_j1850_crc_is_the_reference_at_every_crc_position(crc_byte: int) -> None:
    """The bound CRC (autosar-e2e's C routine, continued from the data ID's CRC) against the
    bitwise reference, for bytes, bytearray and memoryview payloads."""
    rng = random.Random(crc_byte)
    for _ in range(500):
        data_id = rng.randrange(1 << 16)
        spec = E2EMessageSpec(
            crc_signal="Crc",
            counter_signal="Counter",
            data_id=data_id,
            counter_modulo=15,
            crc_byte=crc_byte,
        )
        crc = e2e.Crc8SaeJ1850Profile().bind(spec)
        payload = rng.randbytes(8)
        rest = payload[:crc_byte] + payload[crc_byte + 1 :]
        expected = bitwise_crc8(bytes([data_id & 0xFF, data_id >> 8]) + rest)
        for data in (payload, bytearray(payload), memoryview(payload)):
            assert crc(data, 0) == expected
