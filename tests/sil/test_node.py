"""The bench's lock-step node on a bench in virtual time: every frame on the buses passes
through both ways (ids outside the DBC, extended ids, CAN FD: what a UDS tester's ISO-TP frames
need), with virtual timestamps, and a TCU frame stamped inside its tick leaves at that instant."""

from __future__ import annotations

import threading
from pathlib import Path

import can

from hil.bench import Bench, BenchConfig
from hil.can.channels import open_bus
from hil.clock import VirtualClock
from hil.sil.client import CanFrame, LockstepClient
from hil.sil.server import open_lockstep

MS = 1_000_000
TICK = 10 * MS


class DiagnosticTester:
    """Another node on the vehicle bus: sends a diagnostic request at 5 ms, hears everything."""

    def __init__(self, bus: can.BusABC) -> None:
        self.bus = bus
        self.heard: list[tuple[int, can.Message]] = []

    def poll(self, now_ns: int) -> None:
        if now_ns == 5 * MS:
            self.bus.send(
                can.Message(
                    arbitration_id=0x7E1, data=b"\x02\x10\x03" + bytes(5), is_extended_id=False
                )
            )
        while (msg := self.bus.recv(0)) is not None:
            self.heard.append((now_ns, msg))


def test_every_frame_passes_through_with_its_virtual_time(sock_dir: Path) -> None:
    address = f"unix:{sock_dir / 'n.sock'}"
    seen: list[CanFrame] = []
    steps: list[int] = []

    def firmware() -> None:
        client = LockstepClient(address, name="pass-through", tick_ns=TICK, buses=("vehicle",))
        client.connect(30)
        while client.next_step():
            steps.append(client.now_ns)
            while (frame := client.recv("vehicle")) is not None:
                if frame.can_id in (0x7E1, 0x7DF):
                    seen.append(frame)
            if client.step is not None and client.step.index == 1:
                client.send("vehicle", 0x7E9, b"\x06\x50\x03\x00\x32\x01\xf4\xaa")
                client.send("vehicle", 0x18DAF110, b"\x01\x02", extended=True)
                client.send(
                    "vehicle", 0x123, bytes(range(12)), fd=True, timestamp_ns=client.now_ns + 3 * MS
                )

    thread = threading.Thread(target=firmware, daemon=True)
    thread.start()
    with Bench(BenchConfig(run_tag="sil-pass-through"), VirtualClock()) as bench:
        node = open_lockstep(
            address, bench.bus_specs, step_ns=MS, connect_timeout_s=30, step_timeout_s=30
        )
        tester = DiagnosticTester(open_bus(bench.bus_specs["vehicle"]))
        bench.add_node(node)
        bench.add_node(tester)
        try:
            bench.run(30 * MS)
        finally:
            node.close("test over")
            tester.bus.shutdown()
    thread.join(30)
    assert not thread.is_alive()

    assert steps == [1 * MS, 11 * MS, 21 * MS]  # first grant at the first bench step, then ticks
    # the tester's request, sent at 5 ms after the node's poll, is seen by the node at 6 ms and
    # handed to the TCU with the next grant (11 ms), byte for byte
    (request,) = seen
    assert (request.timestamp_ns, request.data) == (6 * MS, b"\x02\x10\x03" + bytes(5))
    heard = {msg.arbitration_id: (t, msg) for t, msg in tester.heard}
    t, response = heard[0x7E9]
    assert t == 11 * MS and bytes(response.data) == b"\x06\x50\x03\x00\x32\x01\xf4\xaa"
    t, extended = heard[0x18DAF110]
    assert t == 11 * MS and extended.is_extended_id and bytes(extended.data) == b"\x01\x02"
    t, fd = heard[0x123]
    assert t == 14 * MS and fd.is_fd and bytes(fd.data) == bytes(range(12))
    assert node.frames_from_tcu == 3
