"""A deliberately minimal DCT TCU written only with python-can and cantools (no dct-hil import).

It exists to prove that nothing private couples dct-hil's bench to the TCU it tests: everything
this file knows comes from the DBC files and the CAN conventions (docs/howto/own-dbc.md; E2E:
byte 0 a CRC-8 SAE J1850 over the DataID, low byte first, and the other payload bytes; an alive
counter 0..14 in the low nibble of byte 1).  It launches in 1st on clutch 1 and upshifts 1→2→3 by a
clutch-to-clutch cross-fade with the next gear preselected — the launch_and_shift smoke test —
and nothing more: no fault handling, no downshifts.

Run it against a bench in another process:

    python examples/minimal_tcu.py --bus vehicle=udp_multicast:239.74.163.2,port=43114 \
        --bus plant=udp_multicast:239.74.163.3,port=43115 --dbc-dir dbc
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import can
import cantools

CRC_POLY, CRC_INIT, CRC_XOR = 0x1D, 0xFF, 0xFF
CYCLE_NS = 10_000_000
KISS_BAR, NM_PER_BAR, LOCK_BAR = 0.8, 60.0, 12.0
RAIL_OF_GEAR = {1: (1, -8.0), 3: (1, 8.0), 2: (3, -8.0)}
UPSHIFT_RPM = 2100.0
CROSSFADE_NS = 250_000_000


def crc8(data: bytes) -> int:
    crc = CRC_INIT
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ CRC_XOR


def protect(message: cantools.database.can.Message, payload: bytearray, counter: int) -> None:
    """Fill in the alive counter and the CRC of a payload in place."""
    attr = message.dbc.attributes.get("DataID") if message.dbc is not None else None
    data_id = int(attr.value) if attr is not None else 0
    payload[1] = (payload[1] & 0xF0) | (counter & 0x0F)
    payload[0] = crc8(bytes([data_id & 0xFF, data_id >> 8]) + bytes(payload[1:]))


@dataclass
class MinimalTcu:
    """Launch and upshift 1→2→3 from CAN frames; ``poll(now_ns)`` every millisecond."""

    buses: dict[str, can.BusABC]
    dbs: dict[str, cantools.database.can.Database]
    inputs: dict[str, float] = field(default_factory=dict)
    counters: dict[str, int] = field(default_factory=dict)
    next_cycle_ns: int = 0
    next_send_ns: dict[str, int] = field(default_factory=dict)
    gear: int = 0
    phase: str = "init"
    phase_start_ns: int = 0
    clutch: list[float] = field(default_factory=lambda: [0.0, 0.0])
    rails: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])
    frames_sent: int = 0
    frames_received: int = 0
    """Frames of the plant's messages (udp_multicast also hands a sender its own frames)."""

    def poll(self, now_ns: int) -> None:
        for name, bus in self.buses.items():
            while (msg := bus.recv(0)) is not None:
                self._take(self.dbs[name], msg)
        if now_ns >= self.next_cycle_ns:
            self.next_cycle_ns = now_ns + CYCLE_NS
            self._control(now_ns)
        self._send_due(now_ns)

    def _take(self, db: cantools.database.can.Database, msg: can.Message) -> None:
        try:
            message = db.get_message_by_frame_id(msg.arbitration_id)
            if message.senders and "TCU" in message.senders:
                return
            self.frames_received += 1
            self.inputs.update(message.decode(msg.data, decode_choices=False))
        except (KeyError, ValueError, cantools.database.DecodeError):
            return  # not ours or garbage: a minimal TCU just ignores it

    def _engaged(self, gear: int) -> bool:
        rail, target = RAIL_OF_GEAR[gear]
        position = self.inputs.get(f"Rail{rail}Position", 0.0)
        return abs(position - target) < 2.0

    def _select(self, gear: int) -> None:
        rail, target = RAIL_OF_GEAR[gear]
        self.rails[rail - 1] = target

    def _control(self, now_ns: int) -> None:
        lever = self.inputs.get("SelectorLever", 14)
        engine = self.inputs.get("EngineSpeed", 0.0)
        demand = max(0.0, self.inputs.get("EngineTorqueDemand", 0.0))
        shaft = (self.inputs.get("Shaft1Speed", 0.0), self.inputs.get("Shaft2Speed", 0.0))
        if self.phase == "init":
            if lever == 3 and engine > 500:
                self._select(1)
                self.phase = "engage1"
        elif self.phase == "engage1":
            if self._engaged(1):
                self._select(2)
                self.gear = 1
                self.phase = "launch"
        elif self.phase == "launch":
            slip = engine - shaft[0]
            # torque capacity rises with engine speed above 1100 rpm: a smooth launch law
            capacity = min(demand * 1.1, 0.00025 * max(0.0, engine - 1100.0) ** 2)
            self.clutch[0] = KISS_BAR + capacity / NM_PER_BAR if demand > 5 else 0.0
            if slip < 40.0 and shaft[0] > 1200.0:
                self.clutch[0] = LOCK_BAR
                self.phase = "drive"
        elif self.phase == "drive":
            if self.gear in (1, 2) and engine > UPSHIFT_RPM and self._engaged(self.gear + 1):
                self.phase, self.phase_start_ns = "crossfade", now_ns
        elif self.phase == "crossfade":
            share = min(1.0, (now_ns - self.phase_start_ns) / CROSSFADE_NS)
            off, on = (0, 1) if self.gear % 2 == 1 else (1, 0)
            self.clutch[on] = KISS_BAR + share * (LOCK_BAR - KISS_BAR)
            self.clutch[off] = (1.0 - share) * LOCK_BAR
            if share >= 1.0:
                self.clutch[off] = 0.0
                self.gear += 1
                rail_off, _ = RAIL_OF_GEAR[self.gear - 1]
                self.rails[rail_off - 1] = 0.0
                self.phase = "preselect" if self.gear == 2 else "drive"
        elif self.phase == "preselect" and abs(self.inputs.get("Rail1Position", 0.0)) < 1.0:
            self._select(3)
            self.phase = "drive"

    def _values(self, name: str) -> dict[str, float]:
        if name == "TCU_CLUTCH_CMD":
            return {"Clutch1PressureCmd": self.clutch[0], "Clutch2PressureCmd": self.clutch[1]}
        if name == "TCU_RAIL_CMD":
            return {f"Rail{i + 1}Target": r for i, r in enumerate(self.rails)}
        if name == "TCU_ENG_REQ":
            return {"InterventionType": 0, "TorqueRequest": 0.0}
        if name == "TCU_STATUS":
            return {
                "GearActual": self.gear,
                "GearTarget": self.gear,
                "SelectorActual": 3,
                "ShiftActive": int(self.phase == "crossfade"),
                "LimpHome": 0,
                "TcuState": 0 if self.phase == "init" else 1,
                "ActiveDtc": 0,
                "DtcCount": 0,
            }
        return {"DisplayGear": self.gear, "DisplayMode": 3}

    def _send_due(self, now_ns: int) -> None:
        for bus_name, db in self.dbs.items():
            for message in db.messages:
                if "TCU" not in (message.senders or []) or not message.cycle_time:
                    continue
                if now_ns < self.next_send_ns.get(message.name, 0):
                    continue
                self.next_send_ns[message.name] = now_ns + message.cycle_time * 1_000_000
                values = {s.name: 0 for s in message.signals} | self._values(message.name)
                payload = bytearray(message.encode(values, strict=False))
                if message.name + "_CRC" in {s.name for s in message.signals}:
                    counter = self.counters.get(message.name, 0)
                    protect(message, payload, counter)
                    self.counters[message.name] = (counter + 1) % 15
                self.buses[bus_name].send(
                    can.Message(
                        arbitration_id=message.frame_id, data=bytes(payload), is_extended_id=False
                    )
                )
                self.frames_sent += 1


def _open(spec: str) -> tuple[str, can.BusABC]:
    name, _, rest = spec.partition("=")
    interface, _, tail = rest.partition(":")
    channel, *options = tail.split(",")
    kwargs: dict[str, object] = {}
    for option in options:
        key, _, value = option.partition("=")
        kwargs[key] = int(value) if value.isdigit() else value
    return name, can.Bus(interface=interface, channel=channel, **kwargs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bus", action="append", required=True, help="NAME=INTERFACE:CHANNEL")
    parser.add_argument("--dbc-dir", type=Path, default=Path("dbc"))
    parser.add_argument("--duration", type=float, default=None, help="seconds, then exit")
    args = parser.parse_args(argv)
    dbs = {
        "vehicle": cantools.database.load_file(args.dbc_dir / "vehicle.dbc"),
        "plant": cantools.database.load_file(args.dbc_dir / "plant_io.dbc"),
    }
    buses = dict(_open(spec) for spec in args.bus)
    tcu = MinimalTcu(buses=buses, dbs=dbs)
    stop = False

    def _stop(*_: object) -> None:
        nonlocal stop
        stop = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    print("minimal_tcu: running", file=sys.stderr, flush=True)
    t0 = time.perf_counter_ns()
    end = None if args.duration is None else t0 + int(args.duration * 1e9)
    try:
        while not stop and (end is None or time.perf_counter_ns() < end):
            tcu.poll(time.perf_counter_ns() - t0)
            time.sleep(0.0005)
    finally:
        for bus in buses.values():
            bus.shutdown()
    print(f"minimal_tcu: sent {tcu.frames_sent} received {tcu.frames_received}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
