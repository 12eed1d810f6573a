"""AUTOSAR E2E profiles 4, 5, 6, 7 and 11: 16-, 32- and 64-bit CRC fields in the codec.

Held to the protected payloads of autosar-e2e's own tests (the AUTOSAR PRS examples: an empty
payload, data ID 0x1234 or 0x0A0B0C0D, counter 0 and 1), to cantools'
``cantools.autosar.end_to_end`` for P02 and P05 on the same payloads, and the generated packers
to the table-driven codec; a layout a profile cannot protect is one line.
"""

from __future__ import annotations

import random
from pathlib import Path

import cantools.autosar.end_to_end as cantools_e2e
import pytest
from e2e.p04 import e2e_p04_check
from e2e.p05 import e2e_p05_check
from e2e.p06 import e2e_p06_check
from e2e.p07 import e2e_p07_check
from e2e.p11 import e2e_p11_check

from hil.can.codec import BusDatabase, MessageCodec, MessageSettings
from hil.can.e2e import E2EConfig
from hil.errors import DbcError

HEADER = 'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: BENCH TCU\n\n'

# (profile, DBC body of message P, data ID, {counter: the payload autosar-e2e's tests give})
CASES = {
    "autosar_p04": (
        'BO_ 256 P: 16 BENCH\n SG_ P_Length : 7|16@0+ (1,0) [0|65535] "" TCU\n'
        ' SG_ P_Counter : 23|16@0+ (1,0) [0|65535] "" TCU\n'
        ' SG_ P_DataID : 39|32@0+ (1,0) [0|4294967295] "" TCU\n'
        ' SG_ P_CRC : 71|32@0+ (1,0) [0|4294967295] "" TCU\n',
        0x0A0B0C0D,
        {
            0: "00 10 00 00 0a 0b 0c 0d 86 2b 05 56 00 00 00 00",
            1: "00 10 00 01 0a 0b 0c 0d a5 8e 68 07 00 00 00 00",
        },
    ),
    "autosar_p05": (
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|16@1+ (1,0) [0|65535] "" TCU\n'
        ' SG_ P_Counter : 16|8@1+ (1,0) [0|255] "" TCU\n',
        0x1234,
        {0: "1c ca 00 00 00 00 00 00", 1: "cf 8d 01 00 00 00 00 00"},
    ),
    "autosar_p06": (
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 7|16@0+ (1,0) [0|65535] "" TCU\n'
        ' SG_ P_Length : 23|16@0+ (1,0) [0|65535] "" TCU\n'
        ' SG_ P_Counter : 32|8@1+ (1,0) [0|255] "" TCU\n',
        0x1234,
        {0: "b1 55 00 08 00 00 00 00", 1: "f4 f5 00 08 01 00 00 00"},
    ),
    "autosar_p07": (
        'BO_ 256 P: 24 BENCH\n SG_ P_CRC : 7|64@0+ (1,0) [0|0] "" TCU\n'
        ' SG_ P_Length : 71|32@0+ (1,0) [0|4294967295] "" TCU\n'
        ' SG_ P_Counter : 103|32@0+ (1,0) [0|4294967295] "" TCU\n'
        ' SG_ P_DataID : 135|32@0+ (1,0) [0|4294967295] "" TCU\n',
        0x0A0B0C0D,
        {
            0: "1f b2 e7 37 fc ed bc d9 00 00 00 18 00 00 00 00 0a 0b 0c 0d 00 00 00 00",
            1: "7b de 72 68 b8 e9 bc 27 00 00 00 18 00 00 00 01 0a 0b 0c 0d 00 00 00 00",
        },
    ),
    "autosar_p11": (
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|8@1+ (1,0) [0|255] "" TCU\n'
        ' SG_ P_Counter : 8|4@1+ (1,0) [0|15] "" TCU\n',
        0x123,
        {0: "cc 00 00 00 00 00 00 00", 1: "91 01 00 00 00 00 00 00"},
    ),
}
CHECKS = {
    "autosar_p04": e2e_p04_check,
    "autosar_p05": e2e_p05_check,
    "autosar_p06": e2e_p06_check,
    "autosar_p07": e2e_p07_check,
    "autosar_p11": e2e_p11_check,
}
WIDTHS = {"autosar_p04": 16, "autosar_p05": 8, "autosar_p06": 8, "autosar_p07": 32}


FD_FORMAT = (
    'BA_DEF_ BO_  "VFrameFormat" ENUM  "StandardCAN","ExtendedCAN","reserved","reserved",'
    '"reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved",'
    '"reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";\n'
    'BA_DEF_DEF_  "VFrameFormat" "StandardCAN";\nBA_ "VFrameFormat" BO_ 256 14;\n'
)


def _load(tmp_path: Path, profile: str, body: str, data_id: int) -> MessageCodec:
    """Message P of ``body``, an FD frame when it is longer than 8 bytes."""
    path = tmp_path / f"{profile}.dbc"
    long = int(body.split(":")[1].split()[0]) > 8
    path.write_text(HEADER + body + ("\n" + FD_FORMAT if long else ""))
    config = E2EConfig(profile=profile, data_id=data_id)
    db = BusDatabase.load(path, config, messages={"P": MessageSettings(e2e=config)})
    return db.by_name("P")


@pytest.mark.parametrize("profile", sorted(CASES))
def test_the_payloads_of_autosar_e2e_s_own_tests(tmp_path: Path, profile: str) -> None:
    body, data_id, vectors = CASES[profile]
    codec = _load(tmp_path, profile, body, data_id)
    assert codec.e2e is not None and codec.e2e.profile == profile
    for counter, expected in vectors.items():
        payload = codec.encode({}, counter)
        assert payload == bytes.fromhex(expected), (profile, counter, payload.hex(" "))
        assert codec.check_e2e(payload) == (True, counter)
        assert codec.packer([], nonfinite_as_error=False)([], counter) == payload


@pytest.mark.parametrize("profile", sorted(CASES))
def test_every_payload_checks_with_autosar_e2e_and_every_bit_flip_is_seen(
    tmp_path: Path, profile: str
) -> None:
    body, data_id, _ = CASES[profile]
    codec = _load(tmp_path, profile, body, data_id)
    assert codec.e2e is not None
    check = CHECKS[profile]
    rng = random.Random(profile)
    for counter in [
        0,
        1,
        codec.e2e.counter_modulo - 1,
        *rng.sample(range(codec.e2e.counter_modulo), 5),
    ]:
        payload = codec.encode({}, counter)
        assert check(bytearray(payload), data_id), (profile, counter)
        assert codec.check_e2e(payload) == (True, counter)
        bad = codec.encode({}, counter, corrupt_crc=True)
        assert not codec.check_e2e(bad)[0] and not check(bytearray(bad), data_id)
        for bit in range(8 * codec.length):
            flipped = bytearray(payload)
            flipped[bit // 8] ^= 1 << (bit % 8)
            assert not codec.check_e2e(bytes(flipped))[0], (profile, bit)
            assert not check(flipped, data_id), (profile, bit)


@pytest.mark.parametrize("profile", sorted(WIDTHS))
def test_the_counter_has_the_profile_s_width(tmp_path: Path, profile: str) -> None:
    body, data_id, _ = CASES[profile]
    codec = _load(tmp_path, profile, body, data_id)
    assert codec.e2e is not None
    assert codec.e2e.counter_modulo == 1 << WIDTHS[profile]
    assert codec.next_counter(codec.e2e.counter_modulo - 1) == 0


def test_p11_counts_0_to_14(tmp_path: Path) -> None:
    body, data_id, _ = CASES["autosar_p11"]
    codec = _load(tmp_path, "autosar_p11", body, data_id)
    assert codec.e2e is not None and codec.e2e.counter_modulo == 15


@pytest.mark.parametrize("profile", sorted(CASES))
def test_generated_packer_is_the_table_driven_codec(tmp_path: Path, profile: str) -> None:
    """Signal values too (the length and data ID fields are fixed whatever values say)."""
    body, data_id, _ = CASES[profile]
    codec = _load(tmp_path, profile, body, data_id)
    names = list(codec.signal_names)
    pack = codec.packer(names)
    rng = random.Random(profile)
    for _ in range(50):
        values = [float(rng.randint(0, 255)) for _ in names]
        counter = rng.randrange(codec.e2e.counter_modulo if codec.e2e else 16)
        for corrupt in (False, True):
            expected = codec.encode(
                dict(zip(names, values, strict=True)), counter, corrupt_crc=corrupt
            )
            assert pack(values, counter, corrupt) == expected


def test_p05_as_cantools_computes_it(tmp_path: Path) -> None:
    body, _, _ = CASES["autosar_p05"]
    rng = random.Random(5)
    for data_id in (0x1234, 0x0001, 0xFFFF, 0x8000):
        codec = _load(tmp_path, "autosar_p05", body, data_id)
        for _ in range(30):
            values = {"P_Counter": float(rng.randrange(256))}
            payload = codec.encode(values, rng.randrange(256))
            crc = int.from_bytes(payload[:2], "little")
            assert cantools_e2e.compute_profile5_crc(payload, data_id) == crc
            assert cantools_e2e.check_profile5_crc(payload, data_id)


def test_p02_as_cantools_computes_it(tmp_path: Path) -> None:
    path = tmp_path / "p02.dbc"
    path.write_text(
        HEADER + 'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|8@1+ (1,0) [0|255] "" TCU\n'
        ' SG_ P_Counter : 8|4@1+ (1,0) [0|15] "" TCU\n SG_ P_Data : 16|48@1+ (1,0) [0|0] "" TCU\n'
    )
    rng = random.Random(2)
    table = tuple(rng.randrange(256) for _ in range(16))
    config = E2EConfig(profile="autosar_p02", data_id_list=table)
    codec = BusDatabase.load(path, config, messages={"P": MessageSettings(e2e=config)}).by_name("P")
    for counter in range(16):
        payload = codec.encode({"P_Data": float(rng.randrange(1 << 40))}, counter)
        assert cantools_e2e.compute_profile2_crc(payload, table[counter]) == payload[0]


def _refusal(tmp_path: Path, profile: str, body: str, data_id: int = 1) -> str:
    with pytest.raises(DbcError) as info:
        _load(tmp_path, profile, body, data_id)
    text = str(info.value)
    assert "\n" not in text and "message P" in text, text
    return text


def test_a_crc_signal_narrower_than_the_profile_s_crc_is_refused(tmp_path: Path) -> None:
    text = _refusal(
        tmp_path,
        "autosar_p05",
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|8@1+ (1,0) [0|255] "" TCU\n'
        ' SG_ P_Counter : 16|8@1+ (1,0) [0|255] "" TCU\n',
    )
    assert "P_CRC" in text and "16-bit" in text and "autosar_p05" in text


def test_a_crc_of_the_wrong_byte_order_is_refused(tmp_path: Path) -> None:
    body = CASES["autosar_p04"][0].replace("P_CRC : 71|32@0+", "P_CRC : 64|32@1+")
    text = _refusal(tmp_path, "autosar_p04", body)
    assert "P_CRC" in text and "big-endian" in text


def test_a_counter_outside_the_profile_s_header_is_refused(tmp_path: Path) -> None:
    text = _refusal(
        tmp_path,
        "autosar_p05",
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|16@1+ (1,0) [0|65535] "" TCU\n'
        ' SG_ P_Counter : 32|8@1+ (1,0) [0|255] "" TCU\n',
    )
    assert "P_Counter" in text and "byte 2" in text


def test_a_header_longer_than_the_message_is_refused(tmp_path: Path) -> None:
    body = CASES["autosar_p07"][0].replace("P: 24", "P: 16").split(" SG_ P_DataID")[0]
    text = _refusal(tmp_path, "autosar_p07", body)
    assert "20-byte header" in text


def test_a_data_id_wider_than_the_profile_s_is_refused(tmp_path: Path) -> None:
    body, _, _ = CASES["autosar_p05"]
    text = _refusal(tmp_path, "autosar_p05", body, data_id=0x12345)
    assert "data ID" in text and "65535" in text
