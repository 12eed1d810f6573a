"""The peer of the virtual-time benchmark: a bare python-can + cantools restbus.

It moves the same periodic messages as a bench run over python-can virtual buses, for the same
simulated time at the same step: every step, each message that is due is encoded with cantools
(``Message.encode``, its defaults) from fixed values and sent by the side that sends it in the
bench run (the bench or the TCU), and each side drains its buses (``recv(0)``) and decodes every
frame it receives with cantools.  No physics, no E2E, no supervision, no log: what a restbus
costs with nothing else to do.  Which messages, on which bus and from which side comes from the
bench run's own CAN log (:func:`schedule_from_log`), their cycles from the DBC.

As a whole process (``--schedule FILE``: the messages as JSON, :func:`write_schedule`) it is the
peer of a whole ``hil run``: it imports python-can and cantools, loads the DBCs, moves the
messages and exits, and nothing of ``hil`` is imported.

    python benchmarks/restbus_peer.py [--seconds 60]   # alone, on the default map
    python benchmarks/restbus_peer.py --schedule FILE.json [--seconds 60] [--step-ms 1]
"""

from __future__ import annotations

import argparse
import json
import time
import uuid
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can
import cantools

__all__ = [
    "PeriodicMessage",
    "RestbusPeer",
    "read_schedule",
    "schedule_from_log",
    "schedule_from_map",
    "write_schedule",
]


@dataclass(frozen=True)
class PeriodicMessage:
    bus: str
    sender: str
    """"bench" or "tcu": the side that sends it."""
    message: Any
    """The cantools message."""
    cycle_ns: int


def _database_paths(map_path: Path | None) -> dict[str, Path]:
    """Each bus's DBC in a signal map (the only use of ``hil`` here, and not as a process)."""
    from hil.signal_map import load_signal_map

    signal_map = load_signal_map(map_path)
    return {name: Path(bm.db.path) for name, bm in signal_map.buses.items()}


def _databases(map_path: Path | None) -> dict[str, Any]:
    return {name: cantools.database.load_file(p) for name, p in _database_paths(map_path).items()}


def write_schedule(schedule: list[PeriodicMessage], map_path: Path | None, out: Path) -> None:
    """``schedule`` as JSON for a peer process: per message its bus, DBC, name, sender, cycle."""
    paths = _database_paths(map_path)
    entries = [
        {
            "bus": p.bus,
            "dbc": str(paths[p.bus]),
            "message": p.message.name,
            "sender": p.sender,
            "cycle_ns": p.cycle_ns,
        }
        for p in schedule
    ]
    out.write_text(json.dumps(entries, indent=1))


def read_schedule(path: Path) -> list[PeriodicMessage]:
    """What :func:`write_schedule` wrote, its DBCs loaded by cantools (each once)."""
    entries = json.loads(path.read_text())
    dbs: dict[str, Any] = {
        dbc: cantools.database.load_file(dbc) for dbc in sorted({e["dbc"] for e in entries})
    }
    return [
        PeriodicMessage(
            e["bus"], e["sender"], dbs[e["dbc"]].get_message_by_name(e["message"]), e["cycle_ns"]
        )
        for e in entries
    ]


def schedule_from_log(log: Path, map_path: Path | None = None) -> list[PeriodicMessage]:
    """The periodic messages of a bench run: every (bus, id, direction) in its BLF log whose DBC
    message has a cycle time; the bench logs what it received as RX (sent by the TCU)."""
    dbs = _databases(map_path)
    channels = list(dbs)
    seen: Counter[tuple[int, int, bool]] = Counter()
    for msg in can.BLFReader(log):
        if isinstance(msg.channel, int) and 0 <= msg.channel < len(channels):
            seen[(msg.channel, msg.arbitration_id, msg.is_rx)] += 1
    schedule = []
    for (channel, frame_id, is_rx), count in sorted(seen.items()):
        bus = channels[channel]
        try:
            message = dbs[bus].get_message_by_frame_id(frame_id)
        except KeyError:
            continue  # not in the DBC (diagnostics): not part of the periodic traffic
        if message.cycle_time and count > 1:
            sender = "tcu" if is_rx else "bench"
            schedule.append(PeriodicMessage(bus, sender, message, message.cycle_time * 1_000_000))
    return schedule


def schedule_from_map(map_path: Path | None = None) -> list[PeriodicMessage]:
    """The periodic messages a signal map makes the bench send and receive (for a run alone)."""
    from hil.signal_map import load_signal_map

    signal_map = load_signal_map(map_path)
    dbs = _databases(map_path)
    out = []
    for name, bm in signal_map.buses.items():
        for sender, entries in (("bench", bm.send), ("tcu", bm.receive)):
            for entry in entries:
                message = dbs[name].get_message_by_name(entry.codec.name)
                if message.cycle_time:
                    out.append(PeriodicMessage(name, sender, message, message.cycle_time * 10**6))
    return out


def _fixed_values(message: Any) -> dict[str, float]:
    """A valid value for every signal: 0, or the nearest end of its range."""
    values = {}
    for sig in message.signals:
        value = 0.0
        if sig.minimum is not None and value < sig.minimum:
            value = sig.minimum
        if sig.maximum is not None and value > sig.maximum:
            value = sig.maximum
        values[sig.name] = value
    return values


class RestbusPeer:
    """Both sides of every bus as python-can virtual bus endpoints, moving ``schedule``."""

    def __init__(self, schedule: list[PeriodicMessage]) -> None:
        tag = uuid.uuid4().hex[:8]
        buses = sorted({p.bus for p in schedule})
        self.endpoints = {
            (bus, side): can.Bus(interface="virtual", channel=f"restbus-{tag}-{bus}")
            for bus in buses
            for side in ("bench", "tcu")
        }
        self.schedule = [
            (p.cycle_ns, self.endpoints[(p.bus, p.sender)], p.message, _fixed_values(p.message))
            for p in schedule
        ]
        self.decoders = {
            key: {p.message.frame_id: p.message for p in schedule if p.bus == key[0]}
            for key in self.endpoints
        }
        self.sent = 0
        self.received = 0

    def run(self, duration_ns: int, step_ns: int) -> None:
        """Step ``duration_ns`` of time: send what is due, then drain and decode both sides."""
        endpoints = [(bus, self.decoders[key]) for key, bus in self.endpoints.items()]
        due = [step_ns] * len(self.schedule)
        t = 0
        while t < duration_ns:
            t += step_ns
            for i, (cycle, bus, message, values) in enumerate(self.schedule):
                if due[i] <= t:
                    due[i] += cycle
                    data = message.encode(values)
                    bus.send(
                        can.Message(
                            arbitration_id=message.frame_id,
                            data=data,
                            is_extended_id=message.is_extended_frame,
                            timestamp=t / 1e9,
                        )
                    )
                    self.sent += 1
            for bus, decoders in endpoints:
                while (msg := bus.recv(0)) is not None:
                    decoders[msg.arbitration_id].decode(msg.data)
                    self.received += 1

    def close(self) -> None:
        for bus in self.endpoints.values():
            bus.shutdown()


def measure(schedule: list[PeriodicMessage], duration_ns: int, step_ns: int) -> dict[str, float]:
    """CPU and wall seconds of one peer run, and the frames it moved."""
    peer = RestbusPeer(schedule)
    try:
        cpu0, wall0 = time.thread_time(), time.perf_counter()
        peer.run(duration_ns, step_ns)
        cpu, wall = time.thread_time() - cpu0, time.perf_counter() - wall0
    finally:
        peer.close()
    return {"cpu_s": cpu, "wall_s": wall, "sent": peer.sent, "received": peer.received}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--step-ms", type=float, default=1.0)
    parser.add_argument("--schedule", type=Path, help="the messages (write_schedule's JSON)")
    args = parser.parse_args()
    schedule = schedule_from_map() if args.schedule is None else read_schedule(args.schedule)
    result = measure(schedule, round(args.seconds * 1e9), round(args.step_ms * 1e6))
    steps = args.seconds / (args.step_ms / 1e3)
    print(
        f"restbus peer: {len(schedule)} periodic messages, {result['sent']:.0f} frames sent, "
        f"{result['received']:.0f} received and decoded; "
        f"{result['cpu_s'] / steps * 1e6:.1f} us CPU per step"
    )


if __name__ == "__main__":
    main()
