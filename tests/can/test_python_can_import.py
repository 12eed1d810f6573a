"""The ``hil`` command imports python-can without asammdf, and MF4 still works when asked for."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("asammdf")

_SCRIPT = textwrap.dedent(
    """
    import sys
    from hil.python_can_import import import_python_can_without_mf4, python_can_mf4
    import_python_can_without_mf4()
    import can
    assert "asammdf" not in sys.modules, "asammdf imported with python-can"
    python_can_mf4()
    path = sys.argv[1]
    # python-can's own registry (the class it handed out before asammdf was loaded) writes MF4
    with can.Logger(path) as log:
        for i in range(5):
            log.on_message_received(can.Message(timestamp=0.01 * i, arbitration_id=0x100 + i,
                                                data=bytes([i] * 8), is_extended_id=False))
    frames = list(can.LogReader(path))
    assert [f.arbitration_id for f in frames] == [0x100 + i for i in range(5)], frames
    assert [bytes(f.data) for f in frames] == [bytes([i] * 8) for i in range(5)]
    print("ok")
    """
)


def test_the_command_hides_asammdf_until_an_mf4_log_needs_it(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-c", _SCRIPT, str(tmp_path / "log.mf4")],
        capture_output=True, text=True, cwd=Path(__file__).resolve().parents[2], timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_python_module_entry_point_uses_the_console_main() -> None:
    source = (Path(__file__).resolve().parents[2] / "hil" / "__main__.py").read_text()
    assert "console_main()" in source
