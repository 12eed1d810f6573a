"""A scripted TCU for bench tests: sends the TCU's command frames with counters and CRCs.

It stands where the reference TCU or external firmware would, using only python-can and the
DBC codec, and can be told to stop a message or corrupt it, so the bench's supervision and
safe-state handling can be tested without any control logic in the way.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import can

from hil.bench import Bench
from hil.can.channels import open_bus
from hil.can.codec import BusDatabase, MessageCodec


@dataclass
class ScriptedMessage:
    codec: MessageCodec
    bus: str
    values: dict[str, float]
    counter: int = 0
    next_ns: int = 0
    stopped: bool = False
    corrupt_crc: bool = False


@dataclass
class FakeTcu:
    """Sends every message of ``values`` at its DBC cycle; records what it receives."""

    bench: Bench
    values: Mapping[str, Mapping[str, float]]
    buses: dict[str, can.BusABC] = field(init=False)
    messages: dict[str, ScriptedMessage] = field(init=False)
    received: list[tuple[int, str, int, bytes]] = field(default_factory=list)
    sent: list[tuple[int, str, int, bytes]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.buses = {name: open_bus(spec) for name, spec in self.bench.bus_specs.items()}
        dbs: dict[str, BusDatabase] = {n: b.db for n, b in self.bench.map.buses.items()}
        self.messages = {}
        for name, values in self.values.items():
            bus, codec = next(
                (b, db.by_name(name))
                for b, db in dbs.items()
                if any(c.name == name for c in db.codecs.values())
            )
            self.messages[name] = ScriptedMessage(codec, bus, dict(values))

    def poll(self, now_ns: int) -> None:
        for bus_name, bus in self.buses.items():
            while (msg := bus.recv(0)) is not None:
                self.received.append((now_ns, bus_name, msg.arbitration_id, bytes(msg.data)))
        for m in self.messages.values():
            if now_ns < m.next_ns:
                continue
            m.next_ns = now_ns + int(m.codec.cycle_time_ms or 10) * 1_000_000
            if m.stopped:
                continue
            data = m.codec.encode(m.values, m.counter, corrupt_crc=m.corrupt_crc)
            if m.codec.e2e is not None:
                m.counter = (m.counter + 1) % m.codec.e2e.counter_modulo
            self.buses[m.bus].send(
                can.Message(arbitration_id=m.codec.frame_id, data=data, is_extended_id=False)
            )
            self.sent.append((now_ns, m.bus, m.codec.frame_id, data))

    def close(self) -> None:
        for bus in self.buses.values():
            bus.shutdown()


def commands(
    clutch1: float = 0.0,
    clutch2: float = 0.0,
    rails: tuple[float, float, float, float] = (0, 0, 0, 0),
) -> dict[str, dict[str, float]]:
    return {
        "TCU_CLUTCH_CMD": {"Clutch1PressureCmd": clutch1, "Clutch2PressureCmd": clutch2},
        "TCU_RAIL_CMD": {f"Rail{i + 1}Target": r for i, r in enumerate(rails)},
        "TCU_ENG_REQ": {"InterventionType": 0, "TorqueRequest": 0.0},
        "TCU_STATUS": {
            "GearActual": 0,
            "GearTarget": 0,
            "SelectorActual": 2,
            "ShiftActive": 0,
            "LimpHome": 0,
            "TcuState": 1,
            "ActiveDtc": 0,
            "DtcCount": 0,
        },
    }
