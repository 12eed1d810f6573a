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
