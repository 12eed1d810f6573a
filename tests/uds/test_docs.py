"""The Diagnostics how-to's tables (docs/howto/diagnostics.md, moved there from PAGE) are the
code's: generated from the DTC and DID definitions."""

from __future__ import annotations

from pathlib import Path

from hil.tcu.dtc import UDS_NUMBERS, Dtc, dtc_table_markdown, iso_text
from hil.uds.description import DIDS, did_table_markdown

PAGE = (Path(__file__).resolve().parents[2] / "docs" / "howto" / "diagnostics.md").read_text()


def test_the_page_has_the_dtc_table_of_the_code() -> None:
    assert dtc_table_markdown() in PAGE
    for code in Dtc:
        assert f"`{code.name}`" in PAGE and iso_text(UDS_NUMBERS[code]) in PAGE


def test_the_page_has_the_did_table_of_the_description() -> None:
    assert did_table_markdown() in PAGE
    assert all(f"0x{d.did:04X}" in PAGE for d in DIDS)


def test_iso_spelling_of_dtc_numbers() -> None:
    assert iso_text(0x074692) == "P0746-92"
    assert iso_text(0xC10087) == "U0100-87"
    assert iso_text(0x17414B) == "P1741-4B"
