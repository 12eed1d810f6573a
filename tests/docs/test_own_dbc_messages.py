"""docs/howto/own-dbc.md's table of loading messages says what the code does: signals that
look like a CRC or an alive counter in a mapped message are an error (refused), not a warning
(tests/robustness/test_map_binding.py holds the code to that)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "howto" / "own-dbc.md"


def _row() -> str:
    rows = [
        line
        for line in DOC.read_text().splitlines()
        if line.startswith("| `") and "look like a CRC or an alive counter" in line
    ]
    assert len(rows) == 1, rows
    return rows[0]


def test_the_crc_looking_row_is_an_error_with_the_codes_wording() -> None:
    row = _row()
    start = "| `error: MAP: line N: buses.B.dbc: FILE: message M: signal(s) X, Y "
    assert row.startswith(start), row
    assert "but the map's E2E setting does not use them" in row
    assert "e2e: none" in row
