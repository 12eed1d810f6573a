"""The same cross-process run over SocketCAN vcan, where the kernel has it.

This machine's kernel has no vcan module, so these tests skip here with the reason; on a Linux
host with ``vcan`` (``modprobe vcan``, root) they create two interfaces, run the reference TCU
in its own process against a real-time bench, and remove the interfaces again.
"""

from __future__ import annotations

import os
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.cross.test_cross_process import check_run, run_bench_against

pytestmark = pytest.mark.vcan


def _ip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=False, timeout=10)


@pytest.fixture(scope="module")
def vcan_pair() -> Iterator[tuple[str, str]]:
    if os.geteuid() != 0:
        pytest.skip("creating vcan interfaces needs root")
    tag = uuid.uuid4().hex[:6]
    names = (f"vcanv{tag}", f"vcanp{tag}")
    made: list[str] = []
    try:
        for name in names:
            result = _ip("link", "add", "dev", name, "type", "vcan")
            if result.returncode != 0:
                pytest.skip(f"no SocketCAN vcan on this kernel: {result.stderr.strip()}")
            made.append(name)
            if _ip("link", "set", "up", name).returncode != 0:
                pytest.skip(f"cannot bring {name} up")
        yield names
    finally:
        for name in made:
            _ip("link", "del", name)


def test_reference_tcu_over_vcan(vcan_pair: tuple[str, str], tmp_path: Path) -> None:
    vehicle, plant = vcan_pair
    specs = {"vehicle": f"socketcan:{vehicle}", "plant": f"socketcan:{plant}"}
    out = tmp_path / "run"
    summary, _tcu_err = run_bench_against(
        lambda argv: argv, specs, [sys.executable, "-m", "hil", "tcu", "--duration", "16"], out
    )
    check_run(summary, out)
    assert all(c["own_echoes"] == 0 for c in summary["frames"].values())  # SocketCAN: no echo
