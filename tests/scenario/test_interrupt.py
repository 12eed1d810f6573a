"""Ctrl-C or SIGTERM during a run keeps what was recorded, closed cleanly, and says so."""

from __future__ import annotations

import json
from pathlib import Path

import can
import pytest

from hil.bench import Bench
from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_an_interrupted_run_leaves_a_marked_partial_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    step_to = Bench.step_to

    def interrupted_at_2s(self: Bench, t_ns: int) -> None:
        if t_ns == 2_000_000_000:
            raise KeyboardInterrupt  # what the CLI's SIGTERM handler raises
        step_to(self, t_ns)

    monkeypatch.setattr(Bench, "step_to", interrupted_at_2s)
    out = tmp_path / "run"
    code = main(["run", str(ROOT / "scenarios" / "launch_and_shift.yaml"), "--out", str(out)])
    assert code == 130
    assert "interrupted at 1.999 s of 10 s: partial run folder" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False
    assert summary["timing"]["interrupted_at_s"] == pytest.approx(1.999)
    frames = list(can.BLFReader(out / "can.blf"))
    assert len(frames) == sum(c["logged"] for c in summary["frames"].values())
    assert max(f.timestamp for f in frames) - min(f.timestamp for f in frames) < 2.0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp folder left


@pytest.mark.parametrize("where", ["lock", "staging"])
def test_a_signal_while_the_run_folder_is_being_made_leaves_nothing(
    where: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """SIGINT right after ``.NAME.lock`` or ``.NAME.tmp-*`` was created, before the runner held
    its name (2 in 12 real Ctrl-Cs left one behind): a real signal, sent at that very point."""
    import fcntl
    import os
    import signal
    import tempfile

    from hil.scenario import runner

    def interrupt() -> None:
        os.kill(os.getpid(), signal.SIGINT)  # Python's handler: KeyboardInterrupt at once

    if where == "lock":
        real_flock = fcntl.flock

        def flock_then_signal(fd: int, operation: int) -> None:
            real_flock(fd, operation)
            interrupt()

        monkeypatch.setattr(fcntl, "flock", flock_then_signal)
    else:
        real_mkdtemp = tempfile.mkdtemp

        def mkdtemp_then_signal(*args: object, **kwargs: object) -> str:
            made = real_mkdtemp(*args, **kwargs)  # type: ignore[call-overload]
            assert Path(made).is_dir()
            interrupt()
            return str(made)

        monkeypatch.setattr(runner.tempfile, "mkdtemp", mkdtemp_then_signal)
    out = tmp_path / "deep" / "run"
    code = main(["run", str(ROOT / "scenarios" / "launch_and_shift.yaml"), "--out", str(out)])
    assert code == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "interrupted"
    assert list(tmp_path.iterdir()) == []  # no folder, no lock, no staging, no parent made
