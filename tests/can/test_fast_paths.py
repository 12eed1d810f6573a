"""The performance shortcuts of issue 7 give exactly what the plain paths give.

Each shortcut is checked against the code it replaces: ``Frame.data_frame`` / its deepcopy against
``can.Message``; the recorder's one-struct BLF object against ``BLFWriter.on_message_received``;
``BusReceiver.poll``'s skip against scanning every supervisor every time; the virtual-bus
"anything waiting?" probe against ``recv(0)``; the real-time clock's guard (naps, then a spin
without system calls).  Run: ``python -m pytest tests/can/test_fast_paths.py -q``.
"""

from __future__ import annotations

import copy
import io
import itertools
import random
import socket
from pathlib import Path

import can
import pytest
from can.io.blf import BLFWriter

from hil.can.channels import enlarge_receive_buffer, waiting_probe
from hil.can.codec import BusDatabase
from hil.can.frame import Frame
from hil.can.supervision import BusReceiver, SupervisionEvent
from hil.clock import RealTimeClock, set_timer_slack
from hil.recorder import VIRTUAL_EPOCH_S, CanRecorder
from hil.resources import dbc_dir

MS = 1_000_000
_SLOTS = [s for s in can.Message.__slots__ if s != "__weakref__"]


@pytest.mark.parametrize(
    ("frame_id", "data", "extended", "fd"),
    [
        (0x123, b"\x01\x02\x03", False, False),
        (0x1ABCDE, bytes(8), True, False),
        (0x7FF, bytes(range(12)), False, True),
        (0x10, b"", False, False),
    ],
)
def test_data_frame_is_the_message_can_message_builds(
    frame_id: int, data: bytes, extended: bool, fd: bool
) -> None:
    fast = Frame.data_frame(frame_id, data, is_extended_id=extended, is_fd=fd, timestamp=2.5)
    plain = can.Message(
        arbitration_id=frame_id,
        data=data,
        is_extended_id=extended,
        is_fd=fd,
        timestamp=2.5,
        check=False,
    )
    assert {s: getattr(fast, s) for s in _SLOTS} == {s: getattr(plain, s) for s in _SLOTS}
    clone = copy.deepcopy(fast)
    assert type(clone) is Frame
    assert {s: getattr(clone, s) for s in _SLOTS} == {s: getattr(fast, s) for s in _SLOTS}
    assert clone.data is not fast.data


def _frames(n: int, seed: int) -> list[tuple[Frame, str, bool, int]]:
    rng = random.Random(seed)
    out = []
    t = 0
    for _ in range(n):
        t += rng.choice((0, 1, 999, 1_000_000, 123_456_789))
        extended = rng.random() < 0.2
        msg = Frame.data_frame(
            rng.randrange(1 << (29 if extended else 11)),
            bytes(rng.randrange(256) for _ in range(rng.randrange(9))),
            is_extended_id=extended,
        )
        if rng.random() < 0.05:  # a remote frame: a length, no data
            msg.is_remote_frame, msg.data = True, bytearray()
        out.append((msg, rng.choice(("vehicle", "plant")), rng.random() < 0.5, t))
    return out


def test_recorder_objects_are_the_bytes_blfwriter_would_write(tmp_path: Path) -> None:
    frames = _frames(500, seed=7)
    with CanRecorder(
        tmp_path / "a.blf", ["vehicle", "plant"], start_epoch_s=VIRTUAL_EPOCH_S
    ) as rec:
        for msg, channel, is_rx, t in frames:
            rec.log(msg, channel, is_rx, t)
        fast = b"".join(rec._writer._buffer)
        fast_count = rec._writer.object_count
    reference = BLFWriter(io.BytesIO())
    reference.start_timestamp = VIRTUAL_EPOCH_S
    for msg, channel, is_rx, t in frames:
        reference.on_message_received(
            can.Message(
                timestamp=VIRTUAL_EPOCH_S + t / 1e9,
                arbitration_id=msg.arbitration_id,
                is_extended_id=msg.is_extended_id,
                is_remote_frame=msg.is_remote_frame,
                dlc=msg.dlc,
                data=msg.data,
                channel=["vehicle", "plant"].index(channel),
                is_rx=is_rx,
                check=False,
            )
        )
    assert fast == b"".join(reference._buffer)
    assert fast_count == reference.object_count == len(frames)
    logged = list(can.BLFReader(tmp_path / "a.blf"))
    assert [m.arbitration_id for m in logged] == [m.arbitration_id for m, *_ in frames]


def _reference_poll(receiver: BusReceiver, now_ns: int) -> list[SupervisionEvent]:
    for sup in receiver._supervisors.values():
        if sup.last_good_ns is not None:
            sup.poll(now_ns)
    return receiver.pending_events()


def test_poll_skip_gives_the_events_of_a_full_scan_every_time() -> None:
    db = BusDatabase.load(dbc_dir() / "plant_io.dbc")
    codecs = [db.by_name("TCU_CLUTCH_CMD"), db.by_name("TCU_RAIL_CMD")]
    ids = [c.frame_id for c in codecs]
    fast, full = BusReceiver("plant", db, ids), BusReceiver("plant", db, ids)
    rng = random.Random(3)
    counters = dict.fromkeys(ids, 0)
    events_fast, events_full = [], []
    for step in range(20_000):  # 20 s of 1 ms steps; bursts, gaps and bad CRCs
        t = step * MS
        for codec in codecs:
            silent = (step // 700) % 3 == 1 and codec is codecs[step // 2100 % 2]
            if not silent and step % 10 == 0 and rng.random() < 0.9:
                bad = rng.random() < 0.02
                data = codec.encode({}, counters[codec.frame_id], corrupt_crc=bad)
                counters[codec.frame_id] = codec.next_counter(counters[codec.frame_id])
                msg = Frame.data_frame(codec.frame_id, data)
                assert (fast.accept(msg, t) is None) == (full.accept(msg, t) is None)
        events_fast += fast.poll(t)
        events_full += _reference_poll(full, t)
    assert events_fast == events_full
    assert any(e.reason == "timeout" for e in events_full)  # the scenario exercised timeouts
    assert fast.counts == full.counts


class _SocketBus(can.BusABC):
    """Just enough of a bus with a real socket behind ``fileno``."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        super().__init__(channel="sock")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:  # pragma: no cover
        raise NotImplementedError

    def _recv_internal(self, timeout: float | None) -> tuple[None, bool]:
        return None, False

    def fileno(self) -> int:
        return self.sock.fileno()

    def shutdown(self) -> None:
        self.sock.close()
        super().shutdown()


def test_waiting_probe_answers_what_recv_would() -> None:
    with (
        can.Bus(interface="virtual", channel="probe-test") as tx,
        can.Bus(interface="virtual", channel="probe-test") as rx,
    ):
        waiting = waiting_probe(rx)
        assert waiting is not None and not waiting()
        tx.send(Frame.data_frame(0x10, b"\x01"))
        tx.send(Frame.data_frame(0x11, b"\x02"))
        assert waiting() == 2
        assert rx.recv(0) is not None and waiting() == 1
        assert rx.recv(0) is not None and not waiting() and rx.recv(0) is None
    bus = _SocketBus()
    try:
        assert waiting_probe(bus) is None  # not a virtual bus: poll it
    finally:
        bus.shutdown()


def test_receive_buffer_grows_on_a_socket_bus_and_is_left_alone_elsewhere() -> None:
    bus = _SocketBus()
    try:
        before = bus.sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        size = enlarge_receive_buffer(bus, 1 << 20)
        assert size == bus.sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        assert size > before
        bus.sock.getsockname()  # the bus's own socket is still open (a duplicate was used)
    finally:
        bus.shutdown()
    with can.Bus(interface="virtual", channel="buffer-test") as virtual:
        assert enlarge_receive_buffer(virtual) == 0


class _FakeTime:
    def __init__(self) -> None:
        self.t = 10**9
        self.calls: list[tuple[str, int]] = []

    def clock_ns(self) -> int:
        self.t += 1_000
        return self.t

    def sleep(self, seconds: float) -> None:
        self.calls.append(("sleep", self.t))
        self.t += int(seconds * 1e9) + (30_000 if seconds == 0 else 50_000)


def test_real_time_clock_naps_until_the_guard_then_spins_without_calls() -> None:
    fake = _FakeTime()
    clock = RealTimeClock(
        spin_margin_ns=400_000,
        spin_guard_ns=150_000,
        wait="naps",
        clock_ns=fake.clock_ns,
        sleep=fake.sleep,
    )
    deadline = clock.now_ns() + 1 * MS
    lateness = clock.wait_until(deadline)
    naps = [t - clock._t0 for kind, t in fake.calls[1:]]
    assert naps and all(deadline - t > 150_000 for t in naps)  # no system call in the guard
    assert 0 <= lateness <= 1_000


def test_timer_slack_is_set_on_linux() -> None:
    import sys

    assert set_timer_slack(50_000) is sys.platform.startswith("linux")
    clock = RealTimeClock(spin_margin_ns=200_000)
    deadline = clock.now_ns() + 2 * MS
    assert clock.wait_until(deadline) >= 0 and clock.now_ns() >= deadline


def test_spread_tx_phase_keeps_every_cycle_and_sends_at_most_two_frames_a_step() -> None:
    from collections import Counter, defaultdict

    from hil.bench import Bench, BenchConfig
    from hil.clock import VirtualClock
    from hil.errors import ConfigError

    stamps: dict[int, list[int]] = defaultdict(list)
    with (
        Bench(BenchConfig(run_tag="spread-test", tx_phase="spread"), VirtualClock()) as bench,
        can.Bus(interface="virtual", channel="dct-hil-spread-test-vehicle") as vehicle,
        can.Bus(interface="virtual", channel="dct-hil-spread-test-plant") as plant,
    ):
        cycles = {s.codec.frame_id: s.cycle_ns for s in bench._tx.states}
        for _ in range(200):
            bench.run(1 * MS)
            for bus in (vehicle, plant):
                while (msg := bus.recv(0)) is not None:
                    stamps[msg.arbitration_id].append(bench.now_ns)
    assert set(stamps) == set(cycles)
    for frame_id, times in stamps.items():
        assert {b - a for a, b in itertools.pairwise(times)} == {cycles[frame_id]}
        assert MS <= times[0] <= cycles[frame_id]  # first sent within one cycle
    per_step = Counter(t for times in stamps.values() for t in times)
    assert max(per_step.values()) <= 2
    with pytest.raises(ConfigError, match="tx_phase"):
        Bench(BenchConfig(run_tag="bad-phase", tx_phase="random"), VirtualClock())
