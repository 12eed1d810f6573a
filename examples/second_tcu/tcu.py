"""A second example customer TCU in Python, a lock-step client (docs/lockstep-protocol.md).

Copy it to start your own.  Its driving (launch, shifts, limp-home reactions) is the reference
TCU's controller, reused through its public classes (:class:`hil.tcu.node.TcuNode` on
:class:`hil.sil.adapters.LockstepBus` buses); everything a diagnostic tester sees is its own
(:mod:`diagnostics`, :mod:`uds`): DTC numbers, status bits, debounce, heal, aging, DIDs,
snapshot record, UDS server.  ``tcu_description.yaml`` describes it to the bench:

    python examples/second_tcu/tcu.py --sil unix:/tmp/second.sock &
    python -m hil run scenarios/diagnostics/clear_and_heal.yaml --tcu external \
        --sil unix:/tmp/second.sock --tcu-description examples/second_tcu/tcu_description.yaml

The TCU_STATUS frame is the reference node's with this TCU's ``ActiveDtc`` (the 16-bit
``status_code`` of its newest active DTC, :func:`diagnostics.status_code`) and ``DtcCount``
written in and the CRC made again.
"""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

if __package__ in (None, ""):  # run as a script: the repository root holds the package
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import can
import cantools

from examples.second_tcu import diagnostics as d
from examples.second_tcu.uds import SecondUdsServer
from hil.resources import dbc_dir
from hil.sil.adapters import LockstepBus, LockstepClock
from hil.sil.client import LockstepClient, ProtocolError
from hil.tcu.calibration import load_calibration
from hil.tcu.node import POLL_PERIOD_NS, TcuNode
from hil.tcu.signals import BUS_NAMES
from hil.tcu.uds_server import UdsEndpoint

NAME = "second_tcu example"


def _crc8(data: bytes) -> int:
    """CRC-8 SAE J1850 (docs/tcu-interface.md section 3)."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


class StatusPatch:
    """TCU_STATUS (vehicle.dbc) with this TCU's ActiveDtc and DtcCount instead of the reference
    node's: both signals rewritten in the node's frame and its CRC made again (the alive
    counter stays the node's)."""

    def __init__(self, memory: d.FaultMemory) -> None:
        db = cantools.database.load_file(str(dbc_dir() / "vehicle.dbc"))
        assert isinstance(db, cantools.database.can.Database)
        message = db.get_message_by_name("TCU_STATUS")
        self.frame_id = message.frame_id
        self.data_id = int(message.dbc.attributes["DataID"].value) if message.dbc else 0
        self._active = message.get_signal_by_name("ActiveDtc")
        self._count = message.get_signal_by_name("DtcCount")
        self.memory = memory

    def apply(self, data: bytes) -> bytes:
        payload = bytearray(data)
        # Intel signals on whole bytes: ActiveDtc bits 32-47, DtcCount bits 48-55
        a, c = self._active.start // 8, self._count.start // 8
        payload[a : a + 2] = self.memory.active_code.to_bytes(2, "little")
        payload[c] = min(self.memory.count, 0xFD)  # 0xFE Init, 0xFF Error are reserved
        id_bytes = bytes([self.data_id & 0xFF, self.data_id >> 8])
        payload[0] = _crc8(id_bytes + bytes(payload[1:]))
        return bytes(payload)


class TapBus(LockstepBus):
    """A lock-step bus that hands diagnostic requests to this TCU's UDS endpoint and notes when
    each frame id last arrived (timeout against corrupt message) before the node sees frames;
    on the way out, TCU_STATUS gets this TCU's DTC code and count."""

    def __init__(self, client: LockstepClient, bus: str) -> None:
        super().__init__(client, bus)
        self.arrived_ns: dict[int, int] = {}
        self.endpoint: UdsEndpoint[SecondUdsServer] | None = None
        self.status: StatusPatch | None = None
        self._client_ref = client

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.status is not None and msg.arbitration_id == self.status.frame_id:
            msg.data = bytearray(self.status.apply(bytes(msg.data)))
        super().send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        while True:
            msg, filtered = super()._recv_internal(timeout)
            if msg is None:
                return msg, filtered
            if self.endpoint is not None and self.endpoint.feed(msg):
                continue
            self.arrived_ns[msg.arbitration_id] = self._client_ref.now_ns
            return msg, filtered


class SecondTcu:
    """The reference controller on the node, with this TCU's own diagnostics beside it."""

    def __init__(self, client: LockstepClient) -> None:
        self.buses = {name: TapBus(client, name) for name in BUS_NAMES}
        self.node = TcuNode(
            self.buses,
            vehicle_dbc=dbc_dir() / "vehicle.dbc",
            plant_dbc=dbc_dir() / "plant_io.dbc",
            calibration=load_calibration("paper_dsg"),
        )
        addressing = self.node.map_spec.diagnostics
        assert addressing is not None
        self.node.uds = None  # the reference's UDS server never sees a request
        self.memory = d.FaultMemory()
        self.buses["vehicle"].status = StatusPatch(self.memory)
        self._network: dict[str, tuple[d.Entry, d.Entry]] = {}
        for group, (base, _cls) in d.NETWORK_GROUPS.items():
            for ftb in (d.FTB_TIMEOUT, d.FTB_CORRUPT):
                self.memory.add(base << 8 | ftb, lamp=group in ("engine", "shaft_speeds"),
                                latched=False)  # fmt: skip
            self._network[group] = (
                self.memory.entries[base << 8 | d.FTB_TIMEOUT],
                self.memory.entries[base << 8 | d.FTB_CORRUPT],
            )
        for c in d.COMPONENTS:
            self.memory.add(c.number, lamp=c.lamp, latched=False)
        self._seen: set[str] = set()
        self._window_ns: dict[int, float] = {}
        for file in ("vehicle.dbc", "plant_io.dbc"):
            db = cantools.database.load_file(str(dbc_dir() / file))
            assert isinstance(db, cantools.database.can.Database)
            for m in db.messages:
                self._window_ns[m.frame_id] = d.CORRUPT_CYCLES * (m.cycle_time or 100) * 1e6
        self._on_since_ns: int | None = None
        self._last_cycle = -1
        self._last_ns = 0
        self._ignition = False
        self.server = SecondUdsServer(self)
        self.endpoint: UdsEndpoint[SecondUdsServer] = UdsEndpoint(
            addressing, self.server, self._send, lambda: self._now
        )
        self.buses[addressing.bus].endpoint = self.endpoint
        self._now = 0

    # Ecu: what the UDS server reads and does
    def values(self) -> d.Values:
        c = self.node.controller
        dv = c.diagnostic_values()
        out = c.out
        return d.Values(
            vehicle_kmh=dv[0x0100][0],
            engine_rpm=dv[0x0101][0],
            gear_actual=out.gear_actual,
            gear_target=out.gear_target,
            shift_active=bool(out.shift_active),
            limp_home=bool(out.limp_home),
            temps_c=(dv[0x0103][0], dv[0x0103][1]),
            kiss_bar=(dv[0x0104][0], dv[0x0104][1]),
            creep_nm=dv[0x0110][0],
        )

    def write_creep(self, nm: float) -> None:
        self.node.write_did(0x0110, (nm,))

    def reset(self) -> None:
        self.node.hard_reset()

    def clear(self) -> None:
        self.memory.clear()
        self.node.clear_dtcs()  # the controller's reactions start over with the memory

    def _send(self, msg: can.Message) -> None:
        assert self.endpoint is not None
        self.buses[self.endpoint.addressing.bus].send(msg)

    def _snapshot(self) -> bytes:
        v = self.values()
        return b"".join(
            did.to_bytes(2, "big") + (d.encode_did(did, v, self.memory.stored_since_clear) or b"")
            for did in d.SNAPSHOT_DIDS
        )

    # the cycle
    def poll(self, now_ns: int) -> None:
        self._now = now_ns
        self.node.poll(now_ns)
        if self.node.cycles != self._last_cycle:
            self._last_cycle = self.node.cycles
            dt = (now_ns - self._last_ns) / 1e9
            self._last_ns = now_ns
            self._monitor(now_ns, dt)
        self.endpoint.step()

    def _monitor(self, now_ns: int, dt: float) -> None:
        on = self.node.ignition_on
        if on and not self._ignition:
            self.memory.start_cycle()
            self._on_since_ns, self._seen = now_ns, set()
        elif not on and self._ignition:
            self.memory.end_cycle()
        self._ignition = on
        if not on or self._on_since_ns is None:
            return
        since_on = (now_ns - self._on_since_ns) / 1e9
        inputs = self.node.inputs
        sources = self.node.signal_map.group_sources
        for group, (timeout, corrupt) in self._network.items():
            if not sources.get(group):
                continue
            if getattr(inputs, group + "_valid"):
                self._seen.add(group)
                for e in (timeout, corrupt):
                    e.failing_s = 0.0
                    e.passing_s += dt
                    if e.passing_s + 1e-9 >= d.NET_HEAL_S:
                        self.memory.pass_(e)
                continue
            if group not in self._seen and since_on < d.MONITOR_DELAY_S:
                continue
            recent = all(
                now_ns - self.buses[bus].arrived_ns.get(fid, -(1 << 62)) <= self._window_ns[fid]
                for bus, fid in sources[group]
            )
            e = corrupt if recent else timeout
            e.passing_s = 0.0
            e.failing_s += dt
            if e.failing_s + 1e-9 >= d.NET_DEBOUNCE_S:
                self.memory.fail(e, now_ns, self._snapshot)
        reference = self.node.memory
        for c in d.COMPONENTS:
            e = self.memory.entries[c.number]
            if reference.is_active(c.source):
                self.memory.fail(e, now_ns, self._snapshot)
            else:
                self.memory.pass_(e)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sil", required=True, metavar="ADDR", help="unix:PATH or tcp:HOST:PORT")
    parser.add_argument("--connect-timeout", type=float, default=60.0, metavar="SECONDS")
    args = parser.parse_args(argv)
    client = LockstepClient(args.sil, name=NAME, tick_ns=POLL_PERIOD_NS, buses=BUS_NAMES)
    tcu = SecondTcu(client)
    stop = threading.Event()
    clock = LockstepClock(client, stop)
    try:
        client.connect(timeout_s=args.connect_timeout)
        if client.next_step():
            deadline = clock.now_ns()
            while not stop.is_set():
                now = clock.now_ns()
                tcu.poll(now)
                deadline = max(deadline + POLL_PERIOD_NS, now + 1)
                clock.wait_until(deadline)
    except ProtocolError as exc:
        print(f"second_tcu: lock-step with the bench on {args.sil}: {exc}", file=sys.stderr)
        return 2
    finally:
        client.close()
        for bus in tcu.buses.values():
            bus.shutdown()
    print(f"second_tcu: bench ended the run at t = {client.now_ns / 1e9:.3f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
