"""What docs/lockstep-protocol.md states about a session, held to the bench: the ignition-off
frame of t = 0 reaches the TCU stamped 0 in STEP 0 (before the first "on" frame), the last STEP
is the last grant time at or before the end, then SHUTDOWN at the end; a BYE ends the run with
exit 2 and the folder kept; summary.json names the TCU by its HELLO; an existing socket path is
taken over when it is a leftover socket and refused when it is a regular file or a live bench."""

from __future__ import annotations

import json
import re
import socket
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from hil.cli import main
from hil.errors import ConfigError
from hil.sil.client import CanFrame, LockstepClient
from hil.sil.server import LockstepListener

Thread = Callable[[Callable[[], object]], threading.Thread]
IGNITION = 0x3C0
SPEC = Path(__file__).resolve().parents[2] / "docs" / "lockstep-protocol.md"


@pytest.fixture
def in_thread() -> Iterator[Thread]:
    threads: list[threading.Thread] = []

    def start(fn: Callable[[], object]) -> threading.Thread:
        thread = threading.Thread(target=fn, daemon=True)
        thread.start()
        threads.append(thread)
        return thread

    yield start
    for thread in threads:
        thread.join(timeout=30)
        assert not thread.is_alive()


def _scenario(tmp_path: Path, duration_s: float) -> Path:
    path = tmp_path / "idle.yaml"
    path.write_text(
        "scenario: idle\n"
        f"duration_s: {duration_s}\n"
        "tcu: {type: external, startup_timeout_s: 10}\n"
        "timeline:\n"
        "  - {at_s: 0.0, selector: P}\n"
        "checks:\n"
        "  - {name: standing, metric: vmax_kmh, at_most: 1}\n",
        encoding="utf-8",
    )
    return path


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    code = main(["run", *argv, "--no-plots"])
    return code, capsys.readouterr().err


@pytest.mark.parametrize(("tick_ms", "last_step_ms"), [(10, 491), (1, 500)])
def test_step_zero_and_the_last_step(
    tick_ms: int,
    last_step_ms: int,
    address: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    in_thread: Thread,
) -> None:
    seen: dict[str, object] = {}

    def tcu() -> None:
        client = LockstepClient(address, name="spec probe", tick_ns=tick_ms * 1_000_000)
        client.connect(30)
        steps: list[tuple[int, int]] = []
        ignition: list[CanFrame] = []
        while client.next_step():
            assert client.step is not None
            steps.append((client.step.index, client.now_ns))
            if client.step.index == 0:
                ignition = [f for f in client.step.frames if f.can_id == IGNITION]
        seen.update(steps=steps, ignition=ignition, shutdown=client.shutdown)

    thread = in_thread(tcu)
    out = tmp_path / "run"
    code, err = _run(capsys, str(_scenario(tmp_path, 0.5)), "--sil", address, "--out", str(out))
    assert code == 0, err
    thread.join(timeout=30)  # the client may still be taking the SHUTDOWN in
    ignition = seen["ignition"]
    assert isinstance(ignition, list)
    # terminal 15 off at t = 0 (bit 12 clear), then on at the first plant step (bit 12 set)
    assert [(f.timestamp_ns, f.data[1] >> 4 & 1) for f in ignition] == [(0, 0), (1_000_000, 1)]
    steps = seen["steps"]
    assert isinstance(steps, list)
    assert steps[0] == (0, 1_000_000)
    assert steps[-1] == (len(steps) - 1, last_step_ms * 1_000_000)
    shutdown = seen["shutdown"]
    assert shutdown is not None and shutdown.now_ns == 500_000_000  # type: ignore[attr-defined]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tcu"]["name"] == "spec probe" == summary["timing"]["lockstep"]["tcu"]
    assert summary["timing"]["lockstep"]["steps"] == len(steps)
    # the spec's table of timing.lockstep is the whole of it
    assert set(summary["timing"]["lockstep"]) == _documented_lockstep_keys()


def _documented_lockstep_keys() -> set[str]:
    text = SPEC.read_text(encoding="utf-8").split("## 9. What the run folder says", 1)[1]
    return set(re.findall(r"^\| `(\w+)` \|", text, flags=re.M))


def test_hil_run_help_says_lockstep_is_virtual_time(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "external firmware (with --sil ADDR in lock-step, in virtual time; else on the" in text
    assert "then the run is in real time" not in text


def test_a_bye_ends_the_run_with_exit_2_and_the_folder_kept(
    address: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], in_thread: Thread
) -> None:
    def tcu() -> None:
        client = LockstepClient(address, name="leaver", tick_ns=10_000_000)
        client.connect(30)
        while client.next_step():
            if client.now_ns >= 200_000_000:
                client.bye("done early")
                return

    in_thread(tcu)
    out = tmp_path / "run"
    code, err = _run(capsys, str(_scenario(tmp_path, 0.5)), "--sil", address, "--out", str(out))
    assert code == 2
    assert err.strip().splitlines()[-1] == (
        f"error: external TCU left at t = 0.201 s: done early; run folder kept: {out}"
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False
    assert summary["timing"]["aborted_at_s"] == 0.201


def test_a_leftover_socket_is_replaced(sock_dir: Path) -> None:
    path = sock_dir / "tcu.sock"
    dead = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    dead.bind(str(path))  # bound, never listening, closed: what a killed bench leaves
    dead.close()
    assert path.is_socket()
    listener = LockstepListener(f"unix:{path}")
    try:
        probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        probe.connect(str(path))  # the new listener answers there
        probe.close()
    finally:
        listener.close()
    assert not path.exists()


def test_a_regular_file_is_refused_and_kept(sock_dir: Path) -> None:
    path = sock_dir / "tcu.sock"
    path.write_text("my notes\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"cannot listen \(.*exists and is not a socket\)"):
        LockstepListener(f"unix:{path}")
    assert path.read_text(encoding="utf-8") == "my notes\n"


def test_a_live_bench_is_refused(sock_dir: Path) -> None:
    path = sock_dir / "tcu.sock"
    first = LockstepListener(f"unix:{path}")
    try:
        with pytest.raises(ConfigError, match="another bench is listening there"):
            LockstepListener(f"unix:{path}")
        assert path.is_socket()
    finally:
        first.close()


def test_hil_run_on_a_regular_file_is_one_line_and_writes_nothing(
    sock_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = sock_dir / "tcu.sock"
    path.write_text("my notes\n", encoding="utf-8")
    out = tmp_path / "run"
    code, err = _run(
        capsys, str(_scenario(tmp_path, 0.5)), "--sil", f"unix:{path}", "--out", str(out)
    )
    assert code == 2
    assert err.strip().splitlines()[-1] == (
        f"error: --sil unix:{path}: cannot listen ({path} exists and is not a socket)"
    )
    assert not out.exists()
    assert path.read_text(encoding="utf-8") == "my notes\n"
