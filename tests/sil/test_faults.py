"""What goes wrong with an external lock-step TCU: one clear line each, never a hang.

A TCU that stops answering (watchdog), dies (disconnect), speaks another version, sends
garbage, or stops sending one message (supervision in virtual time, as in-process)."""

from __future__ import annotations

import json
import subprocess
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from hil.cli import main
from hil.sil.client import (
    ErrorCode,
    ErrorMessage,
    Hello,
    LockstepClient,
    PeerError,
    connect_socket,
    decode_message,
    encode_message,
    read_message,
)

from .conftest import hil_tcu_argv

Start = Callable[[list[str]], subprocess.Popen[str]]


def _hil_run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    code = main(["run", *argv, "--no-plots"])
    return code, capsys.readouterr().err


@pytest.fixture
def in_thread() -> Iterator[Callable[[Callable[[], object]], threading.Thread]]:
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


def test_a_tcu_that_stops_answering_trips_the_watchdog(
    c_tcu: Path,
    address: str,
    start_process: Start,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    # 2 s: the watchdog must not trip before the hang (at 2 s) on a stall of a loaded machine
    scenario = short_scenario(tcu="{type: external, step_timeout_s: 2}")
    tcu = start_process([str(c_tcu), "--sil", address, "--hang-at", "2"])
    out = tmp_path / "run"
    code, err = _hil_run(capsys, str(scenario), "--sil", address, "--out", str(out))
    assert code == 2
    lines = [line for line in err.splitlines() if line.startswith("error:")]
    assert lines == [
        "error: external TCU did not answer the step at t = 2.001 s (no step done within "
        f"tcu.step_timeout_s = 2 s); run folder kept: {out}"
    ]
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False
    assert summary["timing"]["aborted"].startswith("external TCU did not answer the step")
    assert summary["timing"]["aborted_at_s"] == 2.001
    assert (out / "can.blf").stat().st_size > 0
    tcu.kill()


def test_a_tcu_that_dies_is_one_line_and_the_folder_is_kept(
    c_tcu: Path,
    address: str,
    start_process: Start,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    tcu = start_process([str(c_tcu), "--sil", address, "--exit-at", "1.5"])
    out = tmp_path / "run"
    code, err = _hil_run(capsys, str(short_scenario()), "--sil", address, "--out", str(out))
    assert tcu.wait(timeout=30) == 3
    assert code == 2
    (line,) = [line for line in err.splitlines() if line.startswith("error:")]
    assert line.startswith("error: external TCU disconnected at t = 1.501 s")
    assert line.endswith(f"run folder kept: {out}")
    assert json.loads((out / "summary.json").read_text())["timing"]["aborted_at_s"] == 1.501


def test_a_tcu_that_stops_sending_a_message_fails_the_verdict_in_virtual_time(
    c_tcu: Path,
    address: str,
    start_process: Start,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    tcu = start_process([str(c_tcu), "--sil", address, "--mute", "TCU_CLUTCH_CMD@2"])
    out = tmp_path / "run"
    code, err = _hil_run(capsys, str(short_scenario()), "--sil", address, "--out", str(out))
    assert tcu.wait(timeout=30) == 0
    assert code == 1, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False and "aborted" not in summary["timing"]
    periods = [p for p in json.dumps(summary).split("{") if '"message": "TCU_CLUTCH_CMD"' in p]
    assert periods, "no invalid period of TCU_CLUTCH_CMD in summary.json"
    # the timeout is in virtual time: the last frame left at 1.991 s, so the same instant
    # in every run, and the plant's clutches fell to the safe state (0 bar) from then on
    trace = (out / "trace.csv").read_text().splitlines()
    header = trace[0].split(",")
    col = header.index("clutch1_pressure_cmd_bar")
    t_col = header.index("time_s") if "time_s" in header else 0
    late = [row.split(",") for row in trace[1:] if float(row.split(",")[t_col]) >= 2.2]
    assert late and all(float(r[col]) == 0.0 for r in late)


def test_a_tcu_speaking_another_version_is_refused_in_one_line(
    address: str,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    in_thread: Callable[[Callable[[], object]], threading.Thread],
) -> None:
    answer: list[object] = []

    def version_2() -> None:
        sock = connect_socket(address, 30)
        with sock:
            sock.sendall(encode_message(Hello(1_000_000, "future", ("vehicle",), version=2)))
            answer.append(decode_message(*read_message(sock)))

    thread = in_thread(version_2)
    out = tmp_path / "run"
    code, err = _hil_run(capsys, str(short_scenario()), "--sil", address, "--out", str(out))
    assert code == 2
    assert err.strip().splitlines()[-1] == (
        f"error: external TCU on {address}: protocol version 2 not supported; this bench speaks 1"
    )
    assert not out.exists() and not list(tmp_path.glob(".run*"))  # nothing half-written
    thread.join(timeout=30)  # the bench answered before it exited; the client may still be reading
    (reply,) = answer
    assert isinstance(reply, ErrorMessage) and reply.code == ErrorCode.VERSION


@pytest.mark.parametrize(
    ("garbage", "words"),
    [
        (b"GET / HTTP/1.1\r\nHost: x\r\n\r\n", "message length 542393671 out of range"),
        (b"\x05\x00\x00\x00\x01XXXX", "HELLO: bad magic b'XXXX'"),
        (b"\x01\x00\x00\x00\x42", "unknown message type 0x42"),
    ],
)
def test_garbage_instead_of_a_hello_is_one_line(
    garbage: bytes,
    words: str,
    address: str,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    in_thread: Callable[[Callable[[], object]], threading.Thread],
) -> None:
    def talk_nonsense() -> None:
        with connect_socket(address, 30) as sock:
            sock.sendall(garbage)
            sock.recv(1024)  # the bench's ERROR, then it closes

    in_thread(talk_nonsense)
    code, err = _hil_run(
        capsys, str(short_scenario()), "--sil", address, "--out", str(tmp_path / "r")
    )
    assert code == 2
    (line,) = err.strip().splitlines()[-1:]
    assert line.startswith(f"error: external TCU on {address} does not speak the lock-step")
    assert words in line


def test_garbage_in_the_middle_of_a_run_ends_it_with_the_folder_kept(
    address: str,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    in_thread: Callable[[Callable[[], object]], threading.Thread],
) -> None:
    def answer_then_babble() -> None:
        client = LockstepClient(address, name="babbler", tick_ns=1_000_000)
        client.connect(30)
        for _ in range(5):
            client.next_step()
        assert client._sock is not None
        client._sock.sendall(b"\xff\xff\xff\xff")  # a length of 4 GiB
        with pytest.raises(PeerError, match="error 6"):
            client.next_step()

    in_thread(answer_then_babble)
    out = tmp_path / "run"
    code, err = _hil_run(capsys, str(short_scenario()), "--sil", address, "--out", str(out))
    assert code == 2
    (line,) = err.strip().splitlines()[-1:]
    assert line.startswith("error: external TCU broke the protocol at t = 0.005 s: message length")
    assert (out / "summary.json").is_file()


def test_a_tcu_on_a_bus_the_bench_lacks_is_refused(
    address: str,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    in_thread: Callable[[Callable[[], object]], threading.Thread],
) -> None:
    refused: list[str] = []

    def chassis() -> None:
        client = LockstepClient(address, name="x", tick_ns=1_000_000, buses=("chassis",))
        try:
            client.connect(30)
        except PeerError as exc:
            refused.append(str(exc))

    thread = in_thread(chassis)
    code, err = _hil_run(
        capsys, str(short_scenario()), "--sil", address, "--out", str(tmp_path / "r")
    )
    assert code == 2
    assert "no bus named 'chassis' on this bench" in err.splitlines()[-1]
    thread.join(timeout=30)  # as above: what the client was told may land after the bench exits
    assert refused and "error 3" in refused[0]


def test_hil_tcu_without_a_bench_gives_up_in_one_line(address: str) -> None:
    done = subprocess.run(
        hil_tcu_argv(address, "--connect-timeout", "0.2"), capture_output=True, text=True
    )
    assert done.returncode == 2
    assert (
        done.stderr.strip()
        .splitlines()[-1]
        .startswith(f"error: lock-step with the bench on {address}: cannot connect to {address}")
    )


def test_a_bench_that_waits_in_vain_gives_up_in_one_line(
    address: str,
    short_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    scenario = short_scenario(tcu="{type: external, connect_timeout_s: 0.2}")
    code, err = _hil_run(capsys, str(scenario), "--sil", address, "--out", str(tmp_path / "r"))
    assert code == 2
    assert err.strip().splitlines()[-1] == (
        f"error: no external TCU connected to {address} within 0.2 s "
        f"(start it with e.g. `hil tcu --sil {address}`)"
    )
    assert not Path(address.removeprefix("unix:")).exists()


def test_bad_sil_options_are_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    scenario = Path(__file__).resolve().parents[2] / "scenarios" / "launch_and_shift.yaml"
    for extra, words in (
        (["--sil", "carrier-pigeon:1"], "unknown scheme"),
        (["--sil", "unix:/tmp/x.sock", "--realtime"], "--sil runs in virtual time"),
        (["--sil", "unix:/tmp/x.sock", "--tcu", "reference"], "--tcu reference"),
        (["--sil", "unix:/tmp/x.sock", "--bus", "vehicle=udp_multicast:239.0.0.1"], "virtual"),
    ):
        code, err = _hil_run(capsys, str(scenario), *extra, "--out", str(tmp_path / "r"))
        assert code == 2, extra
        assert err.startswith("error:") and words in err and "Traceback" not in err, err
