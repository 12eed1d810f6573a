"""The codec and its generated packers against cantools on cantools' own test DBCs (a few
kept in tests/can/files/cantools/dbc, MIT) and on small DBCs written here for the cases that
differed: a signed signal whose value table names bit patterns (254 "Error" for -2), and a
1-bit validity flag whose 0 is named "Invalid"."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from hil.can.codec import BusDatabase
from tests.can.cantools_compare import compare_database
from tests.can.support import FILES

CANTOOLS_FILES = sorted((FILES / "cantools" / "dbc").glob("*.dbc"))

HEAD = 'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: A\n\n'
SIGNED_PATTERNS = (
    HEAD + "BO_ 256 M: 8 A\n"
    ' SG_ S : 0|8@1- (1,0) [0|0] "" A\n'
    ' SG_ T : 8|12@1- (0.5,10) [-100|100] "" A\n\n'
    'VAL_ 256 S 255 "Not available" 254 "Error" ;\n'
    'VAL_ 256 T 4095 "SNA" 4094 "Init" ;\n'
)
VALIDITY_BIT = (
    HEAD + "BO_ 512 N: 8 A\n"
    ' SG_ Valid : 0|1@1+ (1,0) [0|1] "" A\n'
    ' SG_ Mode : 1|2@1+ (1,0) [0|2] "" A\n\n'
    'VAL_ 512 Valid 1 "Valid" 0 "Invalid" ;\n'
    'VAL_ 512 Mode 3 "SNA" 2 "Sport" 1 "Eco" 0 "Off" ;\n'
)


ROOT = Path(__file__).resolve().parents[2]
OTHER_FORMATS = sorted(
    p
    for pattern in ("arxml/*.arxml", "kcd/*.kcd", "sym/*.sym")
    for p in (FILES / "cantools").glob(pattern)
)
SHIPPED = sorted(p for p in (ROOT / "dbc").rglob("*") if p.suffix.lower() in (".dbc", ".arxml"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_the_shipped_matrices_encode_and_decode_as_cantools_does(path: Path) -> None:
    compared, differences = compare_database(path)
    assert compared > 0 and not differences, "\n".join(differences[:10])


@pytest.mark.parametrize("path", OTHER_FORMATS, ids=[p.name for p in OTHER_FORMATS])
def test_arxml_kcd_and_sym_messages_compare_equal(path: Path) -> None:
    _, differences = compare_database(path)  # a file the codec refuses compares nothing
    assert not differences, "\n".join(differences[:10])


@pytest.mark.parametrize("path", CANTOOLS_FILES, ids=[p.name for p in CANTOOLS_FILES])
def test_every_message_encodes_and_decodes_as_cantools_does(path: Path) -> None:
    compared, differences = compare_database(path)
    assert compared > 0, f"{path.name}: the codec compiled no message"
    assert not differences, "\n".join(differences[:10])


@pytest.mark.parametrize("text", [SIGNED_PATTERNS, VALIDITY_BIT], ids=["signed", "validity"])
def test_written_cases_compare_equal(text: str, tmp_path: Path) -> None:
    path = tmp_path / "case.dbc"
    path.write_text(text)
    compared, differences = compare_database(path)
    assert compared == 1 and not differences, "\n".join(differences[:10])


def test_nan_on_a_signed_signal_decodes_as_nan(tmp_path: Path) -> None:
    path = tmp_path / "signed.dbc"
    path.write_text(SIGNED_PATTERNS)
    codec = BusDatabase.load(path).by_name("M")
    payload = codec.encode({"S": math.nan, "T": math.nan})
    raw = codec.cantools_message.decode(payload, decode_choices=False, scaling=False)
    assert raw["S"] == -2 and raw["T"] == -1  # "Error" before "Not available"; "SNA" first
    decoded = codec.decode(payload)
    assert math.isnan(decoded["S"]) and math.isnan(decoded["T"])
    pack = codec.packer(["S", "T"])
    assert pack([math.nan, math.nan], 0) == payload
    assert all(math.isnan(v) for v in codec.unpacker(["S", "T"])(payload))  # type: ignore[arg-type]
    # the pattern as the table writes it (254) is sent as that pattern, not saturated to 127
    assert codec.encode({"S": 254.0})[0] == 0xFE == pack([254.0, None], 0)[0]


def test_a_one_bit_flag_has_no_reserved_value(tmp_path: Path) -> None:
    path = tmp_path / "validity.dbc"
    path.write_text(VALIDITY_BIT)
    codec = BusDatabase.load(path).by_name("N")
    assert codec.decode(bytes(8))["Valid"] == 0.0  # "Invalid" is a state of a 1-bit flag
    assert codec.encode({"Valid": 0.0, "Mode": 0.0})[0] & 1 == 0
    assert codec.packer(["Valid"])([0.0], 0)[0] & 1 == 0
    assert math.isnan(codec.decode(bytes([0b110] + [0] * 7))["Mode"])  # 2 bits: SNA reserved
