"""README's diagnostics tables are the code's: generated from the DTC and DID definitions."""

from __future__ import annotations

from pathlib import Path

from hil.tcu.dtc import UDS_NUMBERS, Dtc, dtc_table_markdown, iso_text
from hil.uds.description import DIDS, did_table_markdown

README = (Path(__file__).resolve().parents[2] / "README.md").read_text()


def test_readme_has_the_dtc_table_of_the_code() -> None:
    assert dtc_table_markdown() in README
    for code in Dtc:
        assert f"`{code.name}`" in README and iso_text(UDS_NUMBERS[code]) in README


def test_readme_has_the_did_table_of_the_description() -> None:
    assert did_table_markdown() in README
    assert all(f"0x{d.did:04X}" in README for d in DIDS)


def test_iso_spelling_of_dtc_numbers() -> None:
    assert iso_text(0x074692) == "P0746-92"
    assert iso_text(0xC10087) == "U0100-87"
    assert iso_text(0x17414B) == "P1741-4B"
