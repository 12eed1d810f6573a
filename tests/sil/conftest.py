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


C_TCU_DIR = ROOT / "examples" / "c_tcu"
C_TCU_DESCRIPTION = C_TCU_DIR / "tcu_description.yaml"


@pytest.fixture(scope="session")
def c_tcu() -> Path:
    """The example TCU in C, built with the system compiler (``make -C examples/c_tcu``)."""
    if shutil.which("make") is None or shutil.which("cc") is None:
        pytest.skip("no make/cc on this machine")
    built = subprocess.run(
        ["make", "-s", "-C", str(C_TCU_DIR)], capture_output=True, text=True, check=False
    )
    assert built.returncode == 0, built.stderr
    return C_TCU_DIR / "tcu"


@pytest.fixture
def short_scenario(tmp_path: Path) -> Callable[..., Path]:
    """launch_and_shift cut to ``duration_s`` with ``tcu`` settings (a YAML flow mapping)."""

    def write(duration_s: float = 3.0, tcu: str = "{type: external}", checks: str = "") -> Path:
        text = (
            "scenario: short_launch\n"
            f"duration_s: {duration_s}\n"
            f"tcu: {tcu}\n"
            "timeline:\n"
            "  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}\n"
            "  - {at_s: 0.8, brake_pressure_bar: 0}\n"
            "  - {at_s: 1.0, pedal_pct: 30}\n"
            "checks:\n"
            "  - {name: moving, metric: vmax_kmh, at_least: 1}\n" + checks
        )
        path = tmp_path / "short_launch.yaml"
        path.write_text(text, encoding="utf-8")
        return path

    return write
