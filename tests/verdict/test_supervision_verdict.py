"""Supervision is part of the verdict (issue 13, Why bullet 1).

A TCU that stops TCU_CLUTCH_CMD for 60 ms mid-shift made the bench open the clutches, yet the
run passed and neither summary.json nor junit.xml said so.  Any invalid period of a message the
bench receives from the TCU now fails the run unless the scenario declares it (a fault on it or
an ``allow:`` window), and every period is listed.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from hil.cli import main
from hil.scenario.loader import load_scenario
from hil.scenario.runner import run_scenario
from hil.tcu import node as tcu_node

SCENARIO = """\
scenario: gap
duration_s: 4.5
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
checks:
  - metric: shift_count
    shifts: 1-2
    equals: 1
"""
GAP_NS = (3_600_000_000, 3_660_000_000)
"""60 ms without TCU_CLUTCH_CMD, during the 1-2 shift of a 30 % launch (request near 3.4 s)."""


@pytest.fixture
def tcu_skips_clutch_cmd(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """The reference TCU, except that it does not send TCU_CLUTCH_CMD during GAP_NS (a
    firmware task overrun, as the issue's hand-written TCU did)."""
    original = tcu_node.TcuNode._send_due

    def send_due(self: tcu_node.TcuNode, now_ns: int) -> None:
        if GAP_NS[0] <= now_ns < GAP_NS[1]:
            for tx in self._tx:
                if tx.codec.name == "TCU_CLUTCH_CMD" and tx.due_ns is not None:
                    while tx.due_ns <= now_ns:
                        tx.due_ns += tx.cycle_ns
        original(self, now_ns)

    monkeypatch.setattr(tcu_node.TcuNode, "_send_due", send_due)
    yield


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "gap.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_an_undeclared_invalid_period_fails_the_run_and_is_listed(
    tmp_path: Path, tcu_skips_clutch_cmd: None, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    rc = main(["run", str(_write(tmp_path, SCENARIO)), "--out", str(out), "--no-plots"])
    console = capsys.readouterr().out
    assert rc == 1, console
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False
    assert all(c["passed"] for c in summary["checks"])  # the declared checks alone would pass
    periods = summary["supervision"]["invalid_periods"]
    assert [p["message"] for p in periods] == ["TCU_CLUTCH_CMD"]
    period = periods[0]
    assert period["bus"] == "plant" and period["reason"] == "timeout"
    assert period["expected"] is False
    assert 3.6 < period["start_s"] <= 3.64 and 3.66 <= period["end_s"] < 3.7
    assert summary["supervision"]["passed"] is False
    suite = ET.parse(out / "junit.xml").getroot().find("testsuite")
    assert suite is not None
    case = next(c for c in suite.iter("testcase") if c.get("name") == "supervision")
    failure = case.find("failure")
    assert failure is not None and "TCU_CLUTCH_CMD" in (failure.get("message") or "")
    assert int(suite.get("failures") or 0) == 1
    assert "TCU_CLUTCH_CMD" in console and "FAILED" in console


def test_an_allow_window_declares_the_period_expected(
    tmp_path: Path, tcu_skips_clutch_cmd: None
) -> None:
    text = SCENARIO + (
        "allow:\n"
        "  - {message: TCU_CLUTCH_CMD, from_s: 3.5, to_s: 3.8, reason: task overrun under test}\n"
    )
    result = run_scenario(load_scenario(_write(tmp_path, text)), tmp_path / "run")
    assert result.passed
    (period,) = result.invalid_periods
    assert period.message == "TCU_CLUTCH_CMD" and period.expected_by == "allow 3.5-3.8 s"


def test_an_allow_window_that_does_not_cover_the_period_still_fails(
    tmp_path: Path, tcu_skips_clutch_cmd: None
) -> None:
    text = SCENARIO + "allow:\n  - {message: TCU_CLUTCH_CMD, from_s: 3.5, to_s: 3.62}\n"
    result = run_scenario(load_scenario(_write(tmp_path, text)), tmp_path / "run")
    assert not result.passed
    assert [p.expected for p in result.invalid_periods] == [False]


def test_a_clean_run_has_no_invalid_period(tmp_path: Path) -> None:
    result = run_scenario(load_scenario(_write(tmp_path, SCENARIO)), tmp_path / "run")
    assert result.passed and result.invalid_periods == []
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["supervision"] == {"invalid_periods": [], "passed": True}


def test_allow_names_a_message_the_bench_receives(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = SCENARIO + "allow:\n  - {message: ENG_1, from_s: 1}\n"
    rc = main(["run", str(_write(tmp_path, text)), "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.splitlines()
    assert rc == 2 and len(err) == 1
    assert "ENG_1" in err[0] and "allow" in err[0]


Writer = Callable[..., Path]
