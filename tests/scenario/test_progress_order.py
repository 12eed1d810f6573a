"""The progress line never interleaves with the summary when output is not a terminal
(issue 13, point 7)."""

from __future__ import annotations

import dataclasses
import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import hil.scenario
from hil.cli import main
from hil.commands.run import ProgressLine

from .conftest import DRIVE


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


class _Sink(io.RawIOBase):
    """The one file both streams end in (as with ``hil run ... > log 2>&1``)."""

    def __init__(self, chunks: list[bytes]) -> None:
        self.chunks = chunks

    def writable(self) -> bool:
        return True

    def write(self, b: Any) -> int:
        self.chunks.append(bytes(b))
        return len(b)


def test_no_redrawn_line_on_a_terminal_when_stdout_is_not_one() -> None:
    now = {"t": 0.0}
    err, out = _Tty(), io.StringIO()
    line = ProgressLine(err, every_s=5.0, clock=lambda: now["t"], companion=out)
    for t in (1.0, 6.0):
        now["t"] = t
        line(t * 10, 100.0)
    line.clear()
    assert "\r" not in err.getvalue()
    assert err.getvalue().splitlines() == ["  60.0 / 100.0 s simulated, x10.0 real time"]


def test_the_summary_comes_before_what_stderr_says_after_it(
    tmp_path: Path,
    write_scenario: Callable[..., Path],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    chunks: list[bytes] = []
    sink = _Sink(chunks)
    stdout = io.TextIOWrapper(io.BufferedWriter(sink), encoding="utf-8")  # block-buffered
    stderr = io.TextIOWrapper(io.BufferedWriter(sink), encoding="utf-8", line_buffering=True)
    real_run = hil.scenario.run_scenario

    def interrupted_run(*args: Any, **kwargs: Any) -> Any:
        result = real_run(*args, **kwargs)
        result.timing["interrupted_at_s"] = 0.5
        return dataclasses.replace(result, interrupted=True)

    monkeypatch.setattr(hil.scenario, "run_scenario", interrupted_run)
    monkeypatch.setattr("sys.stdout", stdout)
    monkeypatch.setattr("sys.stderr", stderr)
    path = write_scenario("scenario: order\nduration_s: 1.5\n" + DRIVE)
    rc = main(["run", str(path), "--out", str(tmp_path / "run"), "--no-plots"])
    stdout.flush()
    stderr.flush()
    text = b"".join(chunks).decode()
    assert rc == 130, text
    assert text.index("scenario order:") < text.index("interrupted at"), text
