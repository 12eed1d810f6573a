"""Fixtures for the lock-step tests: short unix socket paths, TCU processes, short scenarios."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture
def sock_dir() -> Iterator[Path]:
    """A short directory for unix sockets (a socket path has at most 107 bytes, and pytest's
    tmp_path can be longer)."""
    folder = Path(tempfile.mkdtemp(prefix="sil-", dir="/tmp"))
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture
def address(sock_dir: Path) -> str:
    return f"unix:{sock_dir / 'tcu.sock'}"


def hil_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(ROOT), env.get("PYTHONPATH"))))
    return env


@pytest.fixture
def start_process() -> Iterator[Callable[..., subprocess.Popen[str]]]:
    """Start a process (stderr captured); every one still running at teardown is killed."""
    started: list[subprocess.Popen[str]] = []

    def start(argv: list[str]) -> subprocess.Popen[str]:
        proc = subprocess.Popen(
            argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=hil_env(),
            cwd=ROOT,
        )
        started.append(proc)
        return proc

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


def hil_tcu_argv(address: str, *extra: str) -> list[str]:
    return [sys.executable, "-m", "hil", "tcu", "--sil", address, *extra]
