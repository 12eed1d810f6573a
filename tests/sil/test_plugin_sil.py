"""The pytest plugin's ``--hil-sil ADDR``: a scenario library against an external TCU in
lock-step, one connection per scenario (the C example reconnects for each)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from .conftest import hil_env

Start = Callable[[list[str]], subprocess.Popen[str]]


def test_pytest_runs_a_library_in_lock_step(
    c_tcu: Path,
    address: str,
    start_process: Start,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
) -> None:
    folder = tmp_path / "lib"
    folder.mkdir()
    short_scenario(duration_s=2.0).rename(folder / "short_launch.yaml")
    tcu = start_process([str(c_tcu), "--sil", address])
    out = tmp_path / "runs"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-p",
            "no:cacheprovider",
            "-p",
            "no:benchmark",
            "--rootdir",
            str(folder),
            str(folder),
            "--hil-sil",
            address,
            "--hil-out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=folder,
        env=hil_env(),
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "1 passed" in done.stdout
    assert tcu.wait(timeout=60) == 0
    assert (out / "short_launch" / "summary.json").is_file()
