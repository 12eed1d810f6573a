"""Which description a run is judged by: ``--tcu-description`` / ``--hil-tcu-description``, the
scenario's ``tcu.description``, ``builtin:reference`` for the reference TCU, none for an
external one; a bad description is exit 2 with one line and no run folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hil.cli import main
from hil.commands.run import NO_DESCRIPTION
from hil.errors import DescriptionError, ScenarioError
from hil.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
COAST = ROOT / "scenarios" / "coast_down.yaml"

ACME = """\
tcu_description: 1
name: acme
capabilities: [upshift]
diagnostics: none
"""


def _scenario(tmp_path: Path, tcu: str) -> Path:
    text = COAST.read_text(encoding="utf-8")
    assert "\ntcu:" not in text
    path = tmp_path / "coast.yaml"
    path.write_text(text + f"\ntcu: {tcu}\n", encoding="utf-8")
    return path


def test_defaults() -> None:
    reference = load_scenario(COAST)
    assert reference.tcu.description is not None
    assert reference.tcu.description.source == "builtin:reference"
    assert load_scenario(COAST, tcu="external").tcu.description is None


def test_scenario_section_and_overrides(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "acme.yaml").write_text(ACME, encoding="utf-8")
    path = _scenario(tmp_path, "{type: external, description: acme.yaml}")
    monkeypatch.chdir(ROOT)  # the file's path is relative to the scenario, not the cwd
    described = load_scenario(path).tcu.description
    assert described is not None and described.name == "acme"
    assert described.source == str(tmp_path / "acme.yaml")
    # --tcu reference swaps the TCU: the file's description was of the other one
    swapped = load_scenario(path, tcu="reference").tcu.description
    assert swapped is not None and swapped.source == "builtin:reference"
    # the command line wins (a path from the working folder, or builtin:)
    monkeypatch.chdir(tmp_path)
    given = load_scenario(COAST, tcu="external", tcu_description="acme.yaml").tcu.description
    assert given is not None and given.name == "acme"
    builtin = load_scenario(path, tcu_description="builtin:reference").tcu.description
    assert builtin is not None and builtin.name == "reference"


def test_scenario_section_errors(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"line \d+: tcu.description: .*not found"):
        load_scenario(_scenario(tmp_path, "{type: external, description: nope.yaml}"))
    with pytest.raises(ScenarioError, match=r"tcu.description: builtin:nope: no such shipped"):
        load_scenario(_scenario(tmp_path, "{type: external, description: 'builtin:nope'}"))
    (tmp_path / "bad.yaml").write_text(ACME.replace("upshift", "upshifts"), encoding="utf-8")
    with pytest.raises(DescriptionError, match=r"bad.yaml: line 3: capabilities\[0\]: 'upshifts'"):
        load_scenario(_scenario(tmp_path, "{type: external, description: bad.yaml}"))


def test_bad_description_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(ACME.replace("name: acme\n", ""), encoding="utf-8")
    out = tmp_path / "run"
    argv = ["run", str(COAST), "--out", str(out), "--tcu-description", str(bad)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {bad}: line 1: missing required key 'name'"]
    assert not out.exists()


def test_summary_names_the_description(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["run", str(COAST), "--out", str(out), "--no-plots"]) == 0
    assert NO_DESCRIPTION not in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["tcu"]["description"] == "builtin:reference"


def test_external_without_description_says_so_first(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # No external TCU answers here: the run stops at its start-up timeout (exit 2); the one
    # line came before anything else.
    path = _scenario(tmp_path, "{type: external, startup_timeout_s: 0.05}")
    buses = ["--bus", "vehicle=virtual:desc-nodesc-a", "--bus", "plant=virtual:desc-nodesc-b"]
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--no-plots", *buses]) == 2
    captured = capsys.readouterr()
    assert captured.out.splitlines() == [NO_DESCRIPTION]  # the run's first line, once
    assert len(captured.err.strip().splitlines()) == 1  # the error alone


def test_pytest_option(tmp_path: Path) -> None:
    from tests.scenario.test_plugin import PASSING, run_pytest

    folder = tmp_path / "lib"
    folder.mkdir()
    (folder / "passing.yaml").write_text(PASSING, encoding="utf-8")
    (folder / "acme.yaml").write_text(ACME, encoding="utf-8")
    (folder / "bad.yaml").write_text(ACME.replace("upshift", "upshifts"), encoding="utf-8")
    good = run_pytest(folder, "-q", "--hil-tcu-description", str(folder / "acme.yaml"))
    assert good.ret == 0 and "1 passed" in good.lines[-1], good.out
    bad = run_pytest(folder, "-q", "--hil-tcu-description", str(folder / "bad.yaml"))
    assert bad.ret == 1, bad.out
    assert f"{folder / 'bad.yaml'}: line 3: capabilities[0]: 'upshifts' is not a capability" in (
        bad.out
    )


BAD_DESCRIPTIONS = [
    ("capabilities: [upshift]", "capabilities: [upshiftt]",
     "line 3: capabilities[0]: 'upshiftt' is not a capability"),
    ("diagnostics: none",
     "diagnostics:\n  services: {ReadDTCInfo: [0x02]}",
     "line 5: diagnostics.services: unknown key 'ReadDTCInfo'"),
    ("diagnostics: none",
     "diagnostics:\n  services: {ReadDTCInformation: [0x02]}\n  dtcs:\n"
     "    - {number: 0xD51234, class: ENGINE_MSG_GONE}",
     "line 7: diagnostics.dtcs[0].class: 'ENGINE_MSG_GONE' is not a fault class"),
    ("diagnostics: none",
     "diagnostics:\n  services: {ReadDTCInformation: [0x02]}\n  dtcs:\n"
     "    - {number: 0xD51234, class: ENGINE_MSG_LOST}\n"
     "    - {number: 0xD51234, class: ENGINE_TORQUE_MSG_LOST}",
     "line 8: diagnostics.dtcs[1].number: DTC 0xD51234 given twice (first on line 7)"),
    ("diagnostics: none",
     "diagnostics:\n  services: {ReadDataByIdentifier: []}\n  dids:\n"
     "    - {name: speed, did: 0x2010, fields: [{name: v, type: uint8}]}",
     "line 7: diagnostics.dids[0].name: 'speed' is not a DID name of the library"),
    ("diagnostics: none",
     "diagnostics:\n  services: {ReadDataByIdentifier: []}\n  dids:\n"
     "    - {name: vehicle_speed, did: 0x2010,\n"
     "       fields: [{name: v, type: uint8, scale: 0.5, max: 200}]}",
     "line 8: diagnostics.dids[0].fields[0].max: 200 does not fit a uint8 with scale 0.5"),
    ("diagnostics: none", "diagnostics: {odx: {pdx: nothing.pdx, variant: X}}",
     "line 4: diagnostics.odx.pdx: no PDX file"),
]  # fmt: skip


@pytest.mark.parametrize(("old", "new", "expected"), BAD_DESCRIPTIONS)
def test_each_bad_description_is_exit_2_one_line_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, expected: str
) -> None:
    assert old in ACME
    bad = tmp_path / "bad.yaml"
    bad.write_text(ACME.replace(old, new), encoding="utf-8")
    out = tmp_path / "run"
    assert main(["run", str(COAST), "--out", str(out), "--tcu-description", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {bad}: {expected}"), err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
