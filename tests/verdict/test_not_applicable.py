"""'Not applicable' is an outcome of its own: a check that needs what the TCU under test does
not declare is reported with the missing declaration, never counted as passed, and fails only
with --require-all-checks.  Here the TCU serves no UDS (``diagnostics: none``)."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from hil.cli import main
from hil.scenario.measurements import Measurement

from ..scenario.test_plugin import run_pytest

ROOT = Path(__file__).resolve().parents[2]

SCENARIO = """\
scenario: no_uds
duration_s: 2
diagnostics: none
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
  - {at_s: 1.5, uds: read_dtcs, label: read}
checks:
  - {name: moving, metric: final_speed_kmh, at_least: 1}
  - {name: no DTC over UDS, uds_dtc: any, reported: false}
  - {name: the read answered, uds_response: read, positive: true}
"""


def _write(tmp_path: Path, text: str = SCENARIO) -> Path:
    path = tmp_path / "no_uds.yaml"
    path.write_text(text)
    return path


def test_uds_checks_without_diagnostics_are_not_applicable_everywhere(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", str(_write(tmp_path)), "--out", str(out), "--no-plots"]) == 0
    console = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is True
    by_name = {c["name"]: c for c in summary["checks"]}
    assert by_name["moving"]["status"] == "passed" and by_name["moving"]["reason"] is None
    for name in ("no DTC over UDS", "the read answered"):
        check = by_name[name]
        assert check["passed"] is None and check["status"] == "not_applicable"
        assert "diagnostics: none" in check["reason"]
        assert set(check) == {"name", "passed", "value", "limit", "status", "reason"}
    assert "checks (1/1 passed, 2 not applicable)" in console
    assert "N/A   no DTC over UDS" in console and "diagnostics: none" in console
    suite = ET.parse(out / "junit.xml").getroot().find("testsuite")
    assert suite is not None
    assert suite.get("skipped") == "2" and suite.get("failures") == "0"
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    skipped = cases["no DTC over UDS"].find("skipped")
    assert skipped is not None and "diagnostics: none" in (skipped.get("message") or "")
    assert cases["moving"].find("skipped") is None
    # no UDS frame went out: the run did not try to talk to a server that is not there
    assert "UDS" not in (out / "events.csv").read_text()


def test_require_all_checks_fails_them(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    args = ["run", str(_write(tmp_path)), "--out", str(out), "--no-plots", "--require-all-checks"]
    assert main(args) == 1
    console = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False
    check = next(c for c in summary["checks"] if c["name"] == "no DTC over UDS")
    assert check["passed"] is False and check["status"] == "failed"
    assert "diagnostics: none" in check["reason"]
    assert "FAIL  no DTC over UDS" in console and "every check is required" in console
    suite = ET.parse(out / "junit.xml").getroot().find("testsuite")
    assert suite is not None and suite.get("failures") == "2" and suite.get("skipped") == "0"


def test_a_failed_check_still_fails_beside_not_applicable_ones(tmp_path: Path) -> None:
    text = SCENARIO.replace("at_least: 1}", "at_least: 500}")
    out = tmp_path / "run"
    assert main(["run", str(_write(tmp_path, text)), "--out", str(out), "--no-plots"]) == 1
    statuses = [c["status"] for c in json.loads((out / "summary.json").read_text())["checks"]]
    assert statuses == ["failed", "not_applicable", "not_applicable"]


def test_a_not_applicable_measurement_is_never_passed() -> None:
    m = Measurement.not_applicable("x", "the TCU description declares no DTC of class A")
    assert m.passed is None and not m.failed and m.status == "not_applicable"
    assert m.as_record()["passed"] is None
    required = m.required()
    assert required.failed and required.status == "failed"
    assert required.reason == "the TCU description declares no DTC of class A"
    ran = Measurement("y", "", 1.0, "<= 2", True)
    assert ran.required() is ran and ran.reason is None


def test_pytest_lists_not_applicable_checks_and_skips_a_scenario_with_none_applicable(
    tmp_path: Path,
) -> None:
    folder = tmp_path / "lib"
    folder.mkdir()
    (folder / "some.yaml").write_text(SCENARIO.replace("no_uds", "some"))
    only_uds = SCENARIO.replace("no_uds", "only_uds").replace(
        "  - {name: moving, metric: final_speed_kmh, at_least: 1}\n", ""
    )
    (folder / "only_uds.yaml").write_text(only_uds)
    outcome = run_pytest(folder, "-rA", "-q")
    assert outcome.ret == 0, outcome.out
    assert "1 passed, 1 skipped" in outcome.lines[-1], outcome.out
    assert "not applicable: the TCU serves no UDS here" in outcome.out
    assert "not applicable" in outcome.out and "no DTC over UDS" in outcome.out
    strict = run_pytest(folder, "-q", "--hil-require-all-checks")
    assert strict.ret == 1 and "2 failed" in strict.lines[-1], strict.out
    assert "every check is required" in strict.out


def test_a_fault_class_passes_on_any_of_its_dtcs_against_the_real_tcu(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The reference TCU judged through descriptions written here: with ENGINE_MSG_LOST as two
    DTCs (its real one and one it never sets) the check passes on the real one; with the
    class only on the number it never sets, the same check fails (the resolution reaches the
    TCU, nothing is assumed)."""
    from hil.resources import scenarios_dir

    scenario = Path(scenarios_dir()) / "faults" / "engine_msg_bad_crc.yaml"
    reference = (ROOT / "hil" / "tcu" / "tcu_description.yaml").read_text()
    real = "    - {number: 0xC10087, class: ENGINE_MSG_LOST,"
    assert real in reference
    fake = (
        "    - {number: 0xD51235, class: ENGINE_MSG_LOST, name: fake, debounce_ms: 50, "
        "heal_ms: 1000}\n"
    )
    both = reference.replace("name: reference", "name: two_engine_dtcs").replace(real, fake + real)
    (tmp_path / "both.yaml").write_text(both)
    only_fake = both.replace(real, "    - {number: 0xC10087, class: ENGINE_TORQUE_MSG_LOST,")
    (tmp_path / "fake.yaml").write_text(only_fake.replace("two_engine_dtcs", "fake_engine_dtc"))
    check = "UDS ENGINE_MSG_LOST failed and confirmed, with its snapshot"
    outcomes = {}
    for name in ("both", "fake"):
        out = tmp_path / name
        args = ["run", str(scenario), "--out", str(out), "--no-plots"]
        rc = main([*args, "--tcu-description", str(tmp_path / f"{name}.yaml")])
        summary = json.loads((out / "summary.json").read_text())
        outcomes[name] = (rc, next(c for c in summary["checks"] if c["name"] == check))
    capsys.readouterr()
    rc, passed = outcomes["both"]
    assert rc == 0 and passed["status"] == "passed" and "0xC10087" in passed["limit"]
    assert "0xD51235" in passed["limit"]
    rc, failed = outcomes["fake"]
    assert rc == 1 and failed["status"] == "failed" and "0xD51235" in failed["limit"]


def test_a_scenario_whose_requirement_is_not_declared_is_not_applicable_as_a_whole(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    described = tmp_path / "plain.yaml"
    described.write_text(
        "tcu_description: 1\nname: plain\ncapabilities: [upshift]\ndiagnostics: none\n"
    )
    scenario = _write(tmp_path, SCENARIO.replace("diagnostics: none\n", "requires: [kickdown]\n"))
    out = tmp_path / "run"
    args = ["run", str(scenario), "--out", str(out), "--no-plots"]
    assert main([*args, "--tcu-description", str(described)]) == 0
    console = capsys.readouterr().out
    assert "scenario no_uds: NOT APPLICABLE" in console
    assert "not applicable: the scenario requires kickdown" in console
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "not_applicable"
    assert "declares no capability kickdown" in summary["not_applicable"]
    assert {c["status"] for c in summary["checks"]} == {"not_applicable"}
    suite = ET.parse(out / "junit.xml").getroot().find("testsuite")
    assert suite is not None and suite.get("skipped") == "3" and suite.get("failures") == "0"
    strict = tmp_path / "strict"
    args = ["run", str(scenario), "--out", str(strict), "--no-plots", "--require-all-checks"]
    assert main([*args, "--tcu-description", str(described)]) == 1
