"""The lock-step watchdog is a deadline per message, not per ``recv``.

A TCU that trickles its DONE (or its HELLO) one byte at a time, each byte well inside the
timeout, used to hold the bench off for as long as it liked: the socket timeout was applied to
each ``recv`` afresh.  The reader now gives every ``recv`` only what is left of the message's
deadline.  The first test runs the reader on a scripted clock (deterministic); the others run the
bench's node against a trickling client on a real socket with small timeouts and assert only that
the bench gave up and said why.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from hil.can.channels import parse_bus_spec
from hil.errors import TcuError
from hil.sil.client import (
    Done,
    Hello,
    connect_socket,
    decode_message,
    encode_message,
    read_message,
)
from hil.sil.server import LockstepAbort, open_lockstep

MS = 1_000_000
BUSES = {"vehicle": parse_bus_spec("vehicle=virtual:watchdog-vehicle")}


class _TricklingSocket:
    """A socket stand-in that hands out one byte per ``recv`` and lets 0.6 s pass on the
    scripted clock for each: the attack, without the wall clock."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.now = 0.0
        self.timeouts: list[float | None] = []

    def clock(self) -> float:
        return self.now

    def settimeout(self, value: float | None) -> None:
        self.timeouts.append(value)

    def recv(self, n: int) -> bytes:
        self.now += 0.6
        byte, self.data = self.data[:1], self.data[1:]
        return byte


def test_a_trickled_message_misses_its_deadline_on_a_scripted_clock() -> None:
    done = encode_message(Done(0, ()))
    sock = _TricklingSocket(done)
    with pytest.raises(TimeoutError, match="not complete by the deadline"):
        read_message(sock, deadline=1.0, clock=sock.clock)  # type: ignore[arg-type]
    # two bytes came (at 0.6 s and 1.2 s); the third recv was never made: past the deadline
    assert len(done) - len(sock.data) == 2
    # and each recv was given only what was left of the deadline, never a fresh full timeout
    assert sock.timeouts == [pytest.approx(1.0), pytest.approx(0.4)]


def test_the_same_message_in_time_is_read_whole() -> None:
    done = encode_message(Done(3, ()))
    sock = _TricklingSocket(done)
    kind, body = read_message(sock, deadline=60.0, clock=sock.clock)  # type: ignore[arg-type]
    assert decode_message(kind, body) == Done(3, ())


def _trickle(sock: socket.socket, data: bytes, gap_s: float) -> None:
    """Send ``data`` one byte every ``gap_s`` (the attack) until the peer hangs up."""
    try:
        for i in range(len(data)):
            sock.sendall(data[i : i + 1])
            time.sleep(gap_s)
    except OSError:
        pass  # the bench gave up and closed: what the tests want


@pytest.fixture
def client_thread() -> Iterator[Callable[[Callable[[], object]], None]]:
    threads: list[threading.Thread] = []

    def start(fn: Callable[[], object]) -> None:
        thread = threading.Thread(target=fn, daemon=True)
        thread.start()
        threads.append(thread)

    yield start
    for thread in threads:
        thread.join(timeout=30)
        assert not thread.is_alive()


def test_a_done_trickled_byte_by_byte_trips_the_step_watchdog(
    sock_dir: Path, client_thread: Callable[[Callable[[], object]], None]
) -> None:
    address = f"unix:{sock_dir / 'w.sock'}"

    def trickling_tcu() -> None:
        with connect_socket(address, 30) as sock:
            sock.sendall(encode_message(Hello(MS, "trickler", ("vehicle",))))
            read_message(sock)  # WELCOME
            read_message(sock)  # STEP 0
            # each byte comes 0.1 s after the last, well inside the 0.3 s timeout; the whole
            # DONE takes more than a second
            _trickle(sock, encode_message(Done(0, ())), 0.1)

    client_thread(trickling_tcu)
    node = open_lockstep(address, BUSES, step_ns=MS, connect_timeout_s=30, step_timeout_s=0.3)
    try:
        with pytest.raises(LockstepAbort) as info:
            node.poll(MS)  # the first grant: STEP 0, then the wait for its DONE
    finally:
        node.close()
    assert str(info.value) == (
        "external TCU did not answer the step at t = 0.001 s "
        "(no step done within tcu.step_timeout_s = 0.3 s)"
    )


def test_a_hello_trickled_byte_by_byte_trips_the_connect_timeout(
    sock_dir: Path, client_thread: Callable[[Callable[[], object]], None]
) -> None:
    address = f"unix:{sock_dir / 'h.sock'}"

    def trickling_hello() -> None:
        with connect_socket(address, 30) as sock:
            _trickle(sock, encode_message(Hello(MS, "trickler", ("vehicle",))), 0.1)

    client_thread(trickling_hello)
    with pytest.raises(TcuError) as info:
        open_lockstep(address, BUSES, step_ns=MS, connect_timeout_s=0.3, step_timeout_s=5)
    assert str(info.value) == (
        f"external TCU on {address} connected but sent no HELLO within 0.3 s"
    )
