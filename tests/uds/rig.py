"""A reference TCU node and the bench's UDS tester on private virtual buses, in virtual time."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import can

from hil.resources import dbc_dir
from hil.tcu.calibration import TcuCalibration
from hil.tcu.node import TcuNode
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing
from hil.uds.tester import Exchange, UdsTester

MS = 1_000_000


class Rig:
    """``node`` (the reference TCU) and ``tester`` share the vehicle bus; time moves in ms."""

    def __init__(
        self, tag: str, cal: TcuCalibration, addressing: UdsAddressing = DEFAULT_ADDRESSING
    ) -> None:
        def bus(name: str) -> can.BusABC:
            return can.Bus(
                interface="virtual", channel=f"uds-{tag}-{name}", receive_own_messages=False
            )

        self.tcu_buses = {"vehicle": bus("vehicle"), "plant": bus("plant")}
        self.tester_bus = bus("vehicle")
        self.node = TcuNode(
            self.tcu_buses,
            vehicle_dbc=dbc_dir() / "vehicle.dbc",
            plant_dbc=dbc_dir() / "plant_io.dbc",
            calibration=cal,
        )
        self.now = 0
        self.frames: list[tuple[int, can.Message]] = []
        """Every frame the tester heard (the TCU's periodic ones too)."""
        self.tester = UdsTester(addressing, self._send, lambda: self.now)
        self.sent: list[tuple[int, can.Message]] = []

    def _send(self, msg: can.Message) -> None:
        self.sent.append((self.now, msg))
        self.tester_bus.send(msg)

    def run_ms(self, ms: int) -> None:
        for _ in range(ms):
            self.now += MS
            self.node.poll(self.now)
            while (msg := self.tester_bus.recv(0)) is not None:
                self.frames.append((self.now, msg))
                if msg.arbitration_id == self.tester.addressing.response_id:
                    self.tester.on_frame(msg, self.now)
            self.tester.step()

    def ask(self, request: bytes, *, functional: bool = False, limit_ms: int = 8000) -> Exchange:
        exchange = self.tester.submit(request, functional=functional)
        for _ in range(limit_ms):
            self.run_ms(1)
            if exchange.done_ns is not None:
                return exchange
        raise AssertionError(f"no answer to {request.hex()} in {limit_ms} ms")

    def close(self) -> None:
        for b in (*self.tcu_buses.values(), self.tester_bus):
            b.shutdown()


@contextmanager
def rig(tag: str, cal: TcuCalibration) -> Iterator[Rig]:
    r = Rig(tag, cal)
    try:
        yield r
    finally:
        r.close()
