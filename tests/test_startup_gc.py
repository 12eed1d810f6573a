"""hil.startup_gc: the hil process's start is not walked by the garbage collector; the run
puts the collector back to its thresholds at its first step, with the start frozen."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _python(code: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip().splitlines()[-1]


def test_held_the_young_generation_is_not_collected_until_released() -> None:
    code = (
        "import gc\n"
        "from hil import startup_gc\n"
        "default = gc.get_threshold()\n"
        "startup_gc.hold()\n"
        "held = gc.get_threshold()\n"
        "before = gc.get_stats()[0]['collections']\n"
        "keep = [[i] for i in range(50_000)]\n"  # 50,000 new containers: no collection
        "during = gc.get_stats()[0]['collections'] - before\n"
        "startup_gc.release()\n"
        "startup_gc.release()\n"  # once only
        "print(default == gc.get_threshold(), held[0], during, gc.get_freeze_count() > 50_000)"
    )
    assert _python(code) == f"True {100_000} 0 True"


def test_a_run_of_the_hil_process_releases_at_its_first_step(tmp_path: Path) -> None:
    """``hil run`` holds the collector from the process's start and releases it when the run
    steps: the thresholds are the defaults again after the run, and the start is frozen."""
    code = (
        "import gc, sys\n"
        "from hil.cli import console_main\n"
        "from hil import startup_gc\n"
        "default = gc.get_threshold()\n"
        "seen = []\n"
        "import hil.scenario.runner as runner\n"
        "original = runner.release_startup_gc\n"
        "def release():\n"
        "    seen.append(gc.get_threshold()[0])\n"
        "    original()\n"
        "runner.release_startup_gc = release\n"
        f"sys.argv = ['hil', 'run', {str(ROOT / 'scenarios/launch_and_shift.yaml')!r},"
        f" '--no-plots', '--out', {str(tmp_path / 'run')!r}]\n"
        "code = console_main()\n"
        "print(code, seen, gc.get_threshold() == default)"
    )
    assert _python(code) == "0 [100000] True"


def test_without_hold_release_does_nothing() -> None:
    """A library or a test calling the runner keeps its collector as it is."""
    code = (
        "import gc\n"
        "from hil import startup_gc\n"
        "gc.set_threshold(1234, 5, 6)\n"
        "startup_gc.release()\n"
        "print(gc.get_threshold(), gc.get_freeze_count())"
    )
    assert _python(code) == "(1234, 5, 6) 0"
