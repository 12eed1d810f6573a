"""docs/tcu-description.md prints the vocabulary exactly as hil.description.vocabulary has it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _tool():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location(
        "gen_tcu_description_doc", ROOT / "tools" / "gen_tcu_description_doc.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_vocabulary_tables_are_current() -> None:
    tool = _tool()
    text = tool.DOC.read_text(encoding="utf-8")
    assert "<!-- BEGIN GENERATED FAULT_CLASSES -->" in text
    assert tool.render(text) == text, "run python tools/gen_tcu_description_doc.py"


def test_the_example_description_loads(tmp_path: Path) -> None:
    from hil.description import load_description

    text = (ROOT / "docs" / "tcu-description.md").read_text(encoding="utf-8")
    example = text.split("```yaml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "acme.yaml"
    path.write_text(example, encoding="utf-8")
    d = load_description(path)
    assert d.name == "acme_dct7" and len(d.dtcs_for("ENGINE_MSG_LOST")) == 2
    assert d.did("calibration") is not None and d.snapshot_dids(0x20) is not None


def _key_tables(text: str) -> list[tuple[str, set[str]]]:
    """(heading, keys of the first column) of every ``| key | type | default | meaning |``
    table of the document, in order."""
    import re

    tables: list[tuple[str, set[str]]] = []
    heading = ""
    rows: set[str] | None = None
    for line in text.splitlines():
        if line.startswith("#"):
            heading = line.lstrip("# ").strip()
        if line.startswith("| key | type | default | meaning |"):
            rows = set()
            tables.append((heading, rows))
            continue
        if rows is not None and line.startswith("| `"):
            first = line.split("|")[1]
            rows.update(re.findall(r"`([\w.]+)`", first))
        elif rows is not None and not line.startswith("|"):
            rows = None
    return tables


def test_the_key_tables_name_exactly_the_schemas_keys() -> None:
    """The document's key tables are written by hand (their prose says more than a generated
    row could), so each is held here to hil.config.description's schema, key for key: a key
    the loader accepts and the page lacks, or a key the page names and the loader refuses,
    fails."""
    from hil.config.description import (
        DESCRIPTION,
        DIAGNOSTICS,
        DID,
        DTC,
        FIELD_ASCII,
        FIELD_BITS,
        FIELD_NUMERIC,
        SNAPSHOT,
        TIMING,
    )
    from hil.config.schema import Table

    def keys(*tables: Table) -> set[str]:
        return {k.name for t in tables for k in t.keys if k.refused is None}

    expected = [
        ("Top level", keys(DESCRIPTION)),
        ("`diagnostics`", (keys(DIAGNOSTICS) - {"timing"}) | {f"timing.{k}" for k in keys(TIMING)}),
        ("A DTC entry (`dtcs[i]`)", keys(DTC)),
        ("A DID entry (`dids[i]`)", keys(DID)),
        ("A DID entry (`dids[i]`)", keys(FIELD_NUMERIC, FIELD_BITS, FIELD_ASCII)),
        ("A snapshot record (`snapshots[i]`)", keys(SNAPSHOT)),
    ]
    text = (ROOT / "docs" / "tcu-description.md").read_text(encoding="utf-8")
    assert _key_tables(text) == expected
