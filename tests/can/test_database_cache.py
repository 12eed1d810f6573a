"""A bus database parsed once per text: the same file loaded again costs no parse, a file
changed between two loads is parsed afresh, and a file that fails to parse keeps failing."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.can import database_files
from hil.can.database_files import parse_database
from hil.errors import DbcError

DBC = """VERSION ""
BU_: TCU
BO_ 256 STATUS: 2 TCU
 SG_ gear : 0|8@1+ (1,0) [0|15] "" Vector__XXX
"""


def test_the_same_text_is_parsed_once_and_a_changed_file_again(tmp_path: Path) -> None:
    path = tmp_path / "bus.dbc"
    path.write_text(DBC, encoding="cp1252")
    database_files._parsed.cache_clear()
    first, fmt = parse_database(path)
    second, _ = parse_database(path)
    assert fmt == "dbc" and second is first
    assert database_files._parsed.cache_info().misses == 1
    path.write_text(DBC.replace("STATUS", "STATE"), encoding="cp1252")
    changed, _ = parse_database(path)
    assert [m.name for m in changed.messages] == ["STATE"]
    assert [m.name for m in first.messages] == ["STATUS"]  # what was handed out is unchanged


def test_a_file_that_fails_is_not_remembered(tmp_path: Path) -> None:
    path = tmp_path / "bad.dbc"
    path.write_text(DBC.replace("STATUS:", "STATUS"), encoding="cp1252")
    database_files._parsed.cache_clear()
    for _ in range(2):
        with pytest.raises(DbcError, match=r"bad\.dbc: Invalid syntax at line 3"):
            parse_database(path)
    assert database_files._parsed.cache_info().currsize == 0
