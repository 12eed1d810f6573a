"""``hil replay`` on a log that is cut short, or not a file at all: one line, exit 2.

python-can's BLF reader stops quietly where a cut file ends, so a BLF copied or recorded only
in part replayed its first frames and said "replayed 74 of 74 frames", exit 0; its header says
how long the file is.  A cut MF4 left asammdf's reader half-built, and its ``__del__`` printed a
traceback after the one line.  A FIFO or a device was "CAN log not found".
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import can
import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]


def _log(path: Path, n: int = 500) -> Path:
    writer = can.Logger(str(path))
    for i in range(n):
        msg = can.Message(timestamp=1.0 + i * 0.001, arbitration_id=0x100, data=bytes(8), channel=0)
        writer.on_message_received(msg)
    writer.stop()
    return path


def _replay(path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str]]:
    code = main(["replay", str(path), "--bus", "vehicle=virtual:replay-inputs"])
    captured = capsys.readouterr()
    return code, [line for line in (captured.out + captured.err).splitlines() if line]


def test_a_blf_cut_short_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    whole = _log(tmp_path / "whole.blf")
    assert _replay(whole, capsys)[0] == 0
    cut = tmp_path / "cut.blf"
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    code, lines = _replay(cut, capsys)
    assert code == 2
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"error: {cut}: the CAN log is cut short: its header says ")
    assert f"the file holds {cut.stat().st_size:,}" in lines[0]


@pytest.mark.parametrize("kind", ["fifo", "device", "directory"])
def test_a_log_that_is_no_regular_file_is_named_for_what_it_is(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str
) -> None:
    path = tmp_path / "log.blf"
    if kind == "fifo":
        os.mkfifo(path)
        what = "a FIFO"
    elif kind == "device":
        path.symlink_to("/dev/zero")
        what = "a character device"
    else:
        path.mkdir()
        what = "a directory"
    code, lines = _replay(path, capsys)
    assert code == 2
    assert lines == [f"error: {path}: cannot read the CAN log: {what}, not a regular file"]


def test_a_cut_mf4_is_one_line_without_a_traceback(tmp_path: Path) -> None:
    whole = _log(tmp_path / "whole.mf4", 2000)
    cut = tmp_path / "cut.mf4"
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run(
        [sys.executable, "-m", "hil", "replay", str(cut), "--bus", "vehicle=virtual:x"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {cut}: "), proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr


def test_a_cut_mf4_says_it_cannot_read_the_can_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """asammdf's ValueError on a cut MF4 ("seek out of range") is not the whole line: it says
    the CAN log cannot be read, naming the file."""
    whole = _log(tmp_path / "whole.mf4", 2000)
    cut = tmp_path / "cut.mf4"
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    code, lines = _replay(cut, capsys)
    assert code == 2
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"error: {cut}: cannot read the CAN log: "), lines
