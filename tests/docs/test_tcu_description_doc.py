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
