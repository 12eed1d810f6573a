"""``hil describe FILE``: a description checked on its own, with what it leaves not applicable."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hil.cli import main
from hil.description import FAULT_CLASSES

ACME = """\
tcu_description: 1
name: acme
capabilities: [upshift, kickdown]
status_fields: [gear_actual]
diagnostics:
  services: {ReadDTCInformation: [0x02, 0x04], ReadDataByIdentifier: []}
  dtcs:
    - {number: 0xD51234, class: ENGINE_MSG_LOST}
    - {number: 0xD51235, class: ENGINE_MSG_LOST}
  dids:
    - {name: gear, did: 0x2011, fields: [{name: actual, type: bits, bits: 4}]}
"""


def test_text_and_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "acme.yaml"
    path.write_text(ACME, encoding="utf-8")
    assert main(["describe", str(path)]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"TCU description 'acme' ({path})\n  DTCs: 2 in 1 fault classes\n")
    assert "  DIDs: gear 0x2011\n" in text
    assert "  services: 0x19 ReadDTCInformation 0x02 0x04; 0x22 ReadDataByIdentifier\n" in text
    assert main(["describe", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    missing = data["not_declared"]
    assert missing["fault_classes"] == [c for c in FAULT_CLASSES if c != "ENGINE_MSG_LOST"]
    assert "vehicle_speed" in missing["dids"] and "calibration (role)" in missing["dids"]
    assert "gear" not in missing["dids"]
    assert "kickdown" not in missing["capabilities"] and "reverse" in missing["capabilities"]
    assert data["diagnostics"]["dtcs"][1] == {"number": "0xD51235", "class": "ENGINE_MSG_LOST",
                                              "name": None}  # fmt: skip


def test_the_reference_declares_everything(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["describe", "builtin:reference", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["not_declared"] == {
        "capabilities": [], "status_fields": [], "fault_classes": [], "dids": []
    }  # fmt: skip


def test_a_bad_description_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(ACME.replace("kickdown", "kick"), encoding="utf-8")
    assert main(["describe", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.strip() == (
        f"error: {path}: line 3: capabilities[1]: 'kick' is not a capability (did you mean "
        "'kickdown'?); see docs/tcu-description.md"
    )
