"""The bench as the FMI-LS-BUS bus simulation of a CAN Network FMU (a :class:`hil.bench.Node`).

:class:`LsBusNode` steps one FMI 3.0 co-simulation FMU on the bench clock, at its
communication step (the bench step, or the FMU's own coarser ``DefaultExperiment`` step), and
puts each of its CAN Bus Terminals on a bench bus through a python-can bus of its own on the
bench's virtual channel, as the lock-step TCU's node does: the frames are the same frames,
logged, supervised and faulted by the same bench code.

At each communication point ``T`` (docs/fmi.md has the full rules):

1. ``fmi3DoStep`` up to ``T`` (the first point initialises the FMU at ``T`` instead);
2. if the FMU asked for it (``eventHandlingNeeded``), or operations wait for it, Event Mode:
   the Rx clock ticks with every frame that reached the bus since the last point as a CAN or
   CAN FD Transmit operation, after the answers (Confirm, Bus Error, Arbitration Lost, Format
   Error, Wakeup) to what it sent before; the Tx clock is read (a time-based one is ticked by
   the bench) and every operation of Tx_Data is handled; ``fmi3UpdateDiscreteStates`` is
   repeated while the FMU says its discrete states need another update;
3. its frames go on the bus at ``T``, in the order it gave them.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import can

from hil.can.channels import waiting_probe

from . import lsbus
from .archive import BusTerminal, FmuArchive
from .slave import FmuAbort

__all__ = ["LsBusNode", "Port", "communication_step_ns", "frame_bits", "open_ports"]

_NS = 1_000_000_000
_NEVER = 2**62


def frame_bits(msg: can.Message) -> int:
    """Bits a frame occupies on the wire without stuff bits, interframe space included
    (classic: 47 + 8 per byte with an 11-bit id, 67 + 8 per byte with 29 bits; FD frames are
    counted the same way, at the arbitration rate)."""
    head = 67 if msg.is_extended_id else 47
    return head + (0 if msg.is_remote_frame else 8 * len(msg.data))


@dataclass
class Port:
    """One Bus Terminal of the FMU on one bench bus, and the bus simulation's state for it."""

    terminal: BusTerminal
    bus_name: str
    bus: can.BusABC
    notify: bool = False
    """The FMU relies on bus notifications (the bench set its parameter to true)."""
    rx: list[bytes] = field(default_factory=list)
    queued: list[tuple[can.Message, int]] = field(default_factory=list)
    """Frames accepted from the FMU and not yet on the bus (buffered after lost arbitration)."""
    baudrate: int | None = None
    fd_baudrate: int | None = None
    arbitration: int = lsbus.ArbitrationLostBehavior.BUFFER_AND_RETRANSMIT
    status: int = lsbus.CanStatus.ERROR_ACTIVE
    counts: dict[str, int] = field(
        default_factory=lambda: dict.fromkeys(
            (
                "frames_to_fmu",
                "frames_from_fmu",
                "confirms",
                "bus_errors",
                "arbitration_lost",
                "format_errors_to_fmu",
                "format_errors_from_fmu",
                "dropped_bus_off",
                "wakeups",
                "rx_deferred",
                "dropped_rx_max_size",
            ),
            0,
        )
    )

    def summary(self) -> dict[str, Any]:
        return {
            "terminal": self.terminal.name,
            "bus": self.bus_name,
            "bus_notifications": self.notify,
            "baudrate": self.baudrate,
            "fd_baudrate": self.fd_baudrate,
            "arbitration_lost_behavior": lsbus.ArbitrationLostBehavior(self.arbitration).name,
            "status": lsbus.CanStatus(self.status).name,
            **self.counts,
        }


def _transmit_op(msg: can.Message) -> bytes:
    if msg.is_fd:
        return lsbus.encode(
            lsbus.CanFdTransmit(
                msg.arbitration_id,
                msg.is_extended_id,
                msg.bitrate_switch,
                msg.error_state_indicator,
                bytes(msg.data),
            )
        )
    if msg.is_remote_frame:
        return lsbus.encode(
            lsbus.CanTransmit(msg.arbitration_id, msg.is_extended_id, True, b"", msg.dlc)
        )
    return lsbus.encode(
        lsbus.CanTransmit(msg.arbitration_id, msg.is_extended_id, False, bytes(msg.data))
    )


def _message(op: lsbus.CanTransmit | lsbus.CanFdTransmit, t_ns: int) -> can.Message:
    if isinstance(op, lsbus.CanFdTransmit):
        return can.Message(
            timestamp=t_ns / _NS,
            arbitration_id=op.id,
            is_extended_id=op.ide,
            is_fd=True,
            bitrate_switch=op.brs,
            error_state_indicator=op.esi,
            data=op.data,
        )
    if op.rtr:
        return can.Message(
            timestamp=t_ns / _NS,
            arbitration_id=op.id,
            is_extended_id=op.ide,
            is_remote_frame=True,
            dlc=op.length,
        )
    return can.Message(
        timestamp=t_ns / _NS, arbitration_id=op.id, is_extended_id=op.ide, data=op.data
    )


class LsBusNode:
    """An LS-BUS Network FMU on the bench clock (its ports built by the runner); ``driver``
    makes its FMI calls (in this process, or in a worker of its own: :mod:`hil.fmi.worker`)."""

    def __init__(
        self,
        archive: FmuArchive,
        driver: Any,
        ports: Sequence[Port],
        *,
        step_ns: int,
        comm_ns: int,
        role: str = "node",
        silenced: Callable[[str, int], bool] | None = None,
        peers: Callable[[str], Sequence[Port]] | None = None,
    ) -> None:
        self.archive = archive
        self.driver = driver
        self.ports = list(ports)
        self.role = role
        self.step_ns = step_ns
        self.comm_ns = comm_ns
        self.next_poll_ns = 0
        self.points = 0
        self.events = 0
        self.finished_at_ns: int | None = None
        self._started = False
        self._silenced = silenced
        self._peers = peers
        self._probes = [(p, waiting_probe(p.bus)) for p in self.ports]
        for port in self.ports:
            port.notify = port.terminal.notification is not None

    @property
    def name(self) -> str:
        return self.archive.path.name

    # ------------------------------------------------------------------ the Node protocol
    def poll(self, now_ns: int) -> None:
        for port, waiting in self._probes:
            if waiting is not None and not waiting():
                continue
            bus = port.bus
            while (msg := bus.recv(0)) is not None:
                if msg.is_error_frame:
                    continue
                port.rx.append(_transmit_op(msg))
                port.counts["frames_to_fmu"] += 1
        rx = [self._take_rx(p) for p in self.ports]
        if not self._started:
            self._started = True
            result = self.driver.start(now_ns, rx)
        else:
            result = self.driver.point(now_ns, rx)
        if result.event:
            self.events += 1
        for port, blobs in zip(self.ports, result.tx, strict=True):
            for blob in blobs:
                self._take(port, blob, now_ns)
            if port.queued:
                self._send(port, now_ns)
        if result.finished:
            self.finished_at_ns = now_ns
        self.points += 1
        self.next_poll_ns = now_ns + self.comm_ns if self.finished_at_ns is None else _NEVER

    @staticmethod
    def _take_rx(port: Port) -> bytes:
        """As many whole operations waiting for the port, in order, as its Rx_Data's
        ``maxSize`` holds; the rest wait for the next point (one operation larger than maxSize
        on its own is dropped and counted)."""
        limit = port.terminal.rx_max_size
        ops = port.rx
        if not ops:
            return b""
        if limit is None or sum(map(len, ops)) <= limit:
            port.rx = []
            return b"".join(ops)
        size = 0
        count = 0
        for op in ops:
            if size + len(op) > limit:
                break
            size += len(op)
            count += 1
        if count == 0:  # the first operation alone exceeds maxSize: it can never be delivered
            port.counts["dropped_rx_max_size"] += 1
            port.rx = ops[1:]
            return b""
        port.rx = ops[count:]
        port.counts["rx_deferred"] += len(port.rx)
        return b"".join(ops[:count])

    def _take(self, port: Port, blob: bytes, now_ns: int) -> None:
        """Handle each operation of a Tx_Data binary as the CAN chapter says."""
        counts = port.counts
        for op in lsbus.parse_operations(blob):
            if isinstance(op, lsbus.MalformedOperation):
                self._format_error(port, op.raw)
            elif isinstance(op, (lsbus.CanTransmit, lsbus.CanFdTransmit)):
                if port.status == lsbus.CanStatus.BUS_OFF:
                    counts["dropped_bus_off"] += 1  # a bus-off node shall not transmit
                elif lsbus.frame_problem(op) is not None:
                    self._format_error(port, lsbus.encode(op))
                else:
                    port.queued.append((_message(op, now_ns), op.id))
            elif isinstance(op, lsbus.CanXlTransmit):
                self._format_error(port, lsbus.encode(op))  # the bench's buses carry CAN and FD
            elif isinstance(op, lsbus.Configuration):
                if op.parameter == lsbus.ConfigParameter.CAN_BAUDRATE:
                    port.baudrate = op.value or None
                elif op.parameter == lsbus.ConfigParameter.CANFD_BAUDRATE:
                    port.fd_baudrate = op.value or None
                elif op.parameter == lsbus.ConfigParameter.ARBITRATION_LOST_BEHAVIOR:
                    port.arbitration = op.value
                # a CAN XL baud rate configures nothing here: XL frames are refused
            elif isinstance(op, lsbus.Status):
                port.status = op.status
            elif isinstance(op, lsbus.Wakeup):
                counts["wakeups"] += 1
                for peer in self._peers(port.bus_name) if self._peers is not None else ():
                    if peer is not port:
                        peer.rx.append(lsbus.encode(lsbus.Wakeup()))
            elif isinstance(op, lsbus.FormatError):
                counts["format_errors_from_fmu"] += 1
            else:  # Confirm, Arbitration Lost, Bus Error: the bus simulation's to produce
                self._format_error(port, lsbus.encode(op))

    def _format_error(self, port: Port, raw: bytes) -> None:
        port.counts["format_errors_to_fmu"] += 1
        port.rx.append(lsbus.encode(lsbus.FormatError(raw[:0xFFFF])))

    # ------------------------------------------------------------------ onto the bus
    def _send(self, port: Port, now_ns: int) -> None:
        """The port's accepted frames onto its bus at ``now_ns``, in the FMU's order, paced by a
        baud rate the FMU configured: what does not fit in one communication step (frames
        without stuff bits) waits for the next point, or is discarded with an Arbitration
        Lost when it asked for DISCARD_AND_NOTIFY.  No baud rate: every frame goes now."""
        if not port.queued:
            return
        budget = math.inf
        if port.baudrate:
            budget = self.comm_ns * port.baudrate / _NS
        spent = 0
        queued = port.queued
        port.queued = []
        silenced = self._silenced is not None and self._silenced(port.bus_name, now_ns)
        counts = port.counts
        for index, (msg, can_id) in enumerate(queued):
            bits = frame_bits(msg)
            if spent and spent + bits > budget:
                rest = queued[index:]
                if port.arbitration == lsbus.ArbitrationLostBehavior.DISCARD_AND_NOTIFY:
                    for _, lost in rest:
                        counts["arbitration_lost"] += 1
                        if port.notify:
                            port.rx.append(lsbus.encode(lsbus.ArbitrationLost(lost)))
                else:
                    port.queued = rest  # buffered: sent as soon as the bus has room
                break
            spent += bits
            if silenced:
                # nobody on the bench's side acknowledges: the transmitter sees an ACK error
                counts["bus_errors"] += 1
                if port.notify:
                    port.rx.append(
                        lsbus.encode(
                            lsbus.BusError(
                                can_id,
                                lsbus.BusErrorCode.ACK_ERROR,
                                lsbus.ErrorFlag.PRIMARY_ERROR_FLAG,
                                True,
                            )
                        )
                    )
                continue
            msg.timestamp = now_ns / _NS
            try:
                port.bus.send(msg)
            except can.CanError as exc:
                raise FmuAbort(
                    f"bus {port.bus_name!r} refused a frame of FMU {self.name} at "
                    f"t = {now_ns / _NS:.3f} s: {exc}",
                    now_ns,
                ) from None
            counts["frames_from_fmu"] += 1
            if port.notify:
                counts["confirms"] += 1
                port.rx.append(lsbus.encode(lsbus.Confirm(can_id)))

    # ------------------------------------------------------------------ end
    def summary(self) -> dict[str, Any]:
        return {
            "fmu": str(self.archive.path),
            "role": self.role,
            "model": self.archive.model.modelName,
            "communication_step_ms": self.comm_ns / 1e6,
            "communication_points": self.points,
            "event_modes": self.events,
            "finished_at_s": None if self.finished_at_ns is None else self.finished_at_ns / _NS,
            "terminals": [p.summary() for p in self.ports],
        }

    def close(self) -> None:
        """Free the instance, shut its buses down, remove the extracted FMU (idempotent)."""
        self.driver.free()
        for port in self.ports:
            with contextlib.suppress(Exception):
                port.bus.shutdown()
        self.archive.close()


def communication_step_ns(archive: FmuArchive, step_ns: int, wanted_ms: float | None = None) -> int:
    """The FMU's communication step: ``wanted_ms``, else its DefaultExperiment step when that
    is coarser than the bench step, else the bench step; always a whole number of bench
    steps (raises the archive's error otherwise)."""
    if wanted_ms is not None:
        comm = round(wanted_ms * 1_000_000)
        source = f"step_ms {wanted_ms:g}"
    else:
        own = archive.step_s
        if own is None or round(own * _NS) <= step_ns:
            return step_ns
        comm = round(own * _NS)
        source = f"its DefaultExperiment stepSize {own:g} s"
    if comm <= 0 or comm % step_ns:
        raise archive.fail(f"{source} is not a whole number of bench steps ({step_ns / 1e6:g} ms)")
    return comm


def open_ports(
    terminals: Mapping[str, BusTerminal], open_bus: Callable[[str], can.BusABC]
) -> list[Port]:
    """One port per (bus name, terminal), each on a bus of its own (closed again on failure)."""
    ports: list[Port] = []
    try:
        for bus_name, terminal in terminals.items():
            ports.append(Port(terminal=terminal, bus_name=bus_name, bus=open_bus(bus_name)))
    except BaseException:
        for p in ports:
            p.bus.shutdown()
        raise
    return ports
