"""The exit code depends on the verdict only: never on a closed pipe or on what a name holds."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import xml.dom.minidom
from collections.abc import Callable
from pathlib import Path

import pytest

from hil.cli import main

from .conftest import ROOT


class _ClosedPipe(io.StringIO):
    """stdout after the reader (``head -1``) went away: every write raises EPIPE."""

    def write(self, text: str) -> int:
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self) -> None:
        raise BrokenPipeError(32, "Broken pipe")


class _AsciiOut(io.TextIOWrapper):
    """A strict ASCII console (``PYTHONIOENCODING=ascii``)."""

    def __init__(self) -> None:
        super().__init__(io.BytesIO(), encoding="ascii", errors="strict")


@pytest.mark.parametrize(("check", "code"), [("speed_kmh > 500", 1), ("speed_kmh < 500", 0)])
def test_a_closed_pipe_keeps_the_verdict(
    check: str,
    code: int,
    write_scenario: Callable[..., Path],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    scenario = write_scenario(check=check)
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    assert main(["run", str(scenario), "--out", str(tmp_path / "run"), "--no-plots"]) == code


def test_a_closed_pipe_in_a_real_process_keeps_the_failure(
    write_scenario: Callable[..., Path], tmp_path: Path
) -> None:
    """``hil run FAILING | head -1`` under ``pipefail``: the failure must reach CI."""
    scenario = write_scenario(check="speed_kmh > 500")
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before the first write
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONIOENCODING": "utf-8"}
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "hil", "run", str(scenario), "--out", str(tmp_path / "r")],
            stdout=write_end,
            stderr=subprocess.PIPE,
            env=env,
            check=False,
            timeout=120,
        )
    finally:
        os.close(write_end)
    assert proc.returncode == 1, proc.stderr
    assert b"Traceback" not in proc.stderr


def test_a_lone_surrogate_in_a_check_name_prints_and_passes(
    write_scenario: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario = write_scenario(name="odd \\uDCFF name \\x07")
    out = _AsciiOut()
    monkeypatch.setattr(sys, "stdout", out)
    assert main(["run", str(scenario), "--out", str(tmp_path / "run"), "--no-plots"]) == 0
    out.flush()
    assert b"odd \\udcff name" in out.buffer.getvalue()  # type: ignore[attr-defined]
    # the JUnit report stays well-formed XML, with the odd characters escaped
    doc = xml.dom.minidom.parse(str(tmp_path / "run" / "junit.xml"))
    names = [case.getAttribute("name") for case in doc.getElementsByTagName("testcase")]
    assert names[0] == "odd \\udcff name \\u0007"


def test_junit_xml_is_well_formed_for_a_failing_check_with_control_characters(
    write_scenario: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario = write_scenario(name="\\x00\\x1b[31m\\uFFFE<&>\\uD800", check="speed_kmh > 500")
    assert main(["run", str(scenario), "--out", str(tmp_path / "run"), "--no-plots"]) == 1
    doc = xml.dom.minidom.parse(str(tmp_path / "run" / "junit.xml"))
    case = doc.getElementsByTagName("testcase")[0]
    assert case.getAttribute("name") == "\\u0000\\u001b[31m\\ufffe<&>\\ud800"
    assert case.getElementsByTagName("failure")
