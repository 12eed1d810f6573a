"""A bad DBC gives one DbcError line: "<file>: <what is wrong>"."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.can.codec import BusDatabase
from hil.can.e2e import E2EConfig
from hil.errors import DbcError, HilError
from hil.resources import dbc_dir
from tests.can.support import FILES

HEADER = 'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: BENCH TCU\n\n'
DATA_ID_DEF = 'BA_DEF_ BO_  "DataID" INT 0 65535;\nBA_DEF_DEF_  "DataID" 0;\n'


def load_error(path: Path, e2e: E2EConfig | None = None) -> str:
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path, e2e) if e2e is not None else BusDatabase.load(path)
    text = str(info.value)
    assert isinstance(info.value, HilError)
    assert "\n" not in text, text
    assert text.startswith(f"{path}: "), text
    return text[len(f"{path}: ") :]


def write(tmp_path: Path, body: str, name: str = "test.dbc") -> Path:
    path = tmp_path / name
    path.write_text(HEADER + body)
    return path


def test_syntax_error_names_line_and_column() -> None:
    problem = load_error(FILES / "bad_syntax.dbc")
    assert "line 9" in problem and "column" in problem and "BROKEN" in problem


def test_missing_file(tmp_path: Path) -> None:
    assert load_error(tmp_path / "nope.dbc") == "file not found"


def test_directory_instead_of_file(tmp_path: Path) -> None:
    assert "cannot read" in load_error(tmp_path)


def test_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "empty.dbc"
    path.write_text("")
    assert "line 1" in load_error(path)


def test_crc_signal_not_byte_aligned() -> None:
    problem = load_error(FILES / "crc_misaligned.dbc")
    assert "message PROT" in problem and "PROT_CRC" in problem and "byte boundary" in problem


def test_crc_signal_of_wrong_width(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|7@1+ (1,0) [0|127] "" TCU\n'
        ' SG_ P_Counter : 8|4@1+ (1,0) [0|15] "" TCU\n\n' + DATA_ID_DEF,
    )
    problem = load_error(path)
    assert "message P: signal P_CRC: a CRC signal must be an unsigned 8-bit signal" in problem


def test_counter_too_narrow(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|8@1+ (1,0) [0|255] "" TCU\n'
        ' SG_ P_Counter : 8|3@1+ (1,0) [0|7] "" TCU\n\n' + DATA_ID_DEF,
    )
    assert "P_Counter" in load_error(path)


def test_protected_message_without_data_id_attribute(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        'BO_ 256 P: 8 BENCH\n SG_ P_CRC : 0|8@1+ (1,0) [0|255] "" TCU\n'
        ' SG_ P_Counter : 8|4@1+ (1,0) [0|15] "" TCU\n',
    )
    assert "message P" in load_error(path) and "DataID" in load_error(path)


def test_overlapping_signals(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        'BO_ 256 P: 8 BENCH\n SG_ A : 0|8@1+ (1,0) [0|255] "" TCU\n'
        ' SG_ B : 4|8@1+ (1,0) [0|255] "" TCU\n',
    )
    assert load_error(path) == "message P: signals A and B overlap"


def test_signal_with_scale_zero(tmp_path: Path) -> None:
    path = write(tmp_path, 'BO_ 256 P: 8 BENCH\n SG_ A : 0|8@1+ (0,0) [0|0] "" TCU\n')
    assert "scale 0" in load_error(path)


def test_unknown_profile() -> None:
    problem = load_error(dbc_dir() / "vehicle.dbc", E2EConfig(profile="vw_magic"))
    assert "vw_magic" in problem and "crc8_sae_j1850" in problem


def test_bad_name_pattern() -> None:
    problem = load_error(dbc_dir() / "vehicle.dbc", E2EConfig(crc_signal="{msg}_CRC"))
    assert "{msg}_CRC" in problem


def test_other_patterns_find_other_signals(tmp_path: Path) -> None:
    """The patterns decide protection: with another CRC name no message of the default DBC has a
    CRC, so the ones with a counter are counter-only."""
    db = BusDatabase.load(dbc_dir() / "vehicle.dbc", E2EConfig(crc_signal="{message}_Chk"))
    assert all(c.e2e is None or c.e2e.counter_only for c in db.codecs.values())
    assert any(c.e2e is not None for c in db.codecs.values())
