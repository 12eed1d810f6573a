"""The reference TCU as a CAN node: frames in, frames out, the controller in between.

:class:`TcuNode` owns no bus and no clock: it is given python-can buses and is polled with the
time.  Each :meth:`~TcuNode.poll` drains its buses without blocking (``recv(0)``), checks and
decodes every frame through :class:`hil.can.supervision.BusReceiver` (DLC, CRC, alive counter,
timeout), runs the controller when its 10 ms cycle is due, and sends each of its messages when
due at the DBC's cycle time with alive counter and CRC.  In virtual time the bench calls
``poll(now_ns)`` every plant step; in real time :meth:`~TcuNode.run` loops on a clock until a
stop event.  Before the first valid inputs the controller is in Init and the node sends the safe
values (clutches 0 bar, forks held, no intervention).

Start-up like a car: with the TCU map's optional ``ignition`` input (terminal 15, the bench's
IGNITION message) the TCU is off until a valid frame says on, and the last state holds while
the message is missing.  Ignition on starts an operation cycle with a fresh controller (every
volatile state cleared; DTC monitoring after ``diagnostics.enable_delay_ms``); ignition off ends
it (clutches open, forks held, nothing monitored; the TCU keeps sending its messages, as an ECU
on terminal 30 does).  Without the input the operation cycle starts at the first poll.  The
fault memory (:class:`~hil.tcu.dtc_memory.DtcMemory`) and values written over UDS belong to
the node and outlive controllers, like an ECU's EEPROM.

Diagnostics: frames with the UDS request ids (``diagnostics:`` of the TCU map, by default
0x7E1 and 0x7DF on the vehicle bus) go to the UDS server (:mod:`hil.tcu.uds_server`), which
answers on 0x7E9 in the same 10 ms cycle.
"""

from __future__ import annotations

import math
import operator
import threading
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import can

from hil.can.channels import waiting_probe
from hil.can.codec import BusDatabase, MessageCodec
from hil.can.frame import Frame
from hil.can.supervision import BusReceiver
from hil.clock import Clock
from hil.errors import MapError, TcuError
from hil.tcu.calibration import TcuCalibration
from hil.tcu.controller import CYCLE_NS, TcuController
from hil.tcu.dtc_memory import DtcMemory
from hil.tcu.signals import BUS_NAMES, bind_tcu_map, load_tcu_databases, read_tcu_map
from hil.tcu.uds_server import ServerTiming, UdsEndpoint, UdsServer
from hil.tcu.values import INPUT_GROUPS, TcuInputs, TcuOutputs

__all__ = ["POLL_PERIOD_NS", "TcuNode"]

POLL_PERIOD_NS = 1_000_000
"""How often :meth:`TcuNode.run` polls (and the tick it asks for in lock-step)."""
_MAX_RECEIVE_ERRORS = 64
"""Receive errors in one drain of one bus before the TCU moves on (a channel that fails
forever must not hang the cycle)."""


class _TxMessage:
    """One message the TCU sends: its codec, where its values come from, its schedule and
    alive counter.  ``outputs(controller_outputs)`` gives the fields in signal order and
    ``pack`` (generated for exactly these signals) turns them into the payload; an infinite
    output is sent as the signal's Error value."""

    __slots__ = ("bus", "codec", "counter", "cycle_ns", "due_ns", "enums", "outputs", "pack")

    def __init__(
        self,
        bus: str,
        codec: MessageCodec,
        pairs: tuple[tuple[str, str], ...],
        enums: tuple[tuple[str, Mapping[float, float]], ...] = (),
    ) -> None:
        self.bus = bus
        self.codec = codec
        signals = tuple(signal for signal, _ in pairs)
        self.outputs = _fields_getter(tuple(field for _, field in pairs))
        self.pack = codec.packer(signals, nonfinite_as_error=True)
        self.enums = _positions(signals, enums)
        """(position in ``signals``, value table) of the signals sent as enum codes."""
        if not codec.cycle_time_ms:
            raise MapError(
                f"message {codec.name}: the DBC gives no cycle time (GenMsgCycleTime) for a "
                "message the TCU must send periodically"
            )
        self.cycle_ns = round(codec.cycle_time_ms * 1_000_000)
        self.due_ns: int | None = None
        self.counter = 0


class _RxMessage:
    """One message the TCU reads: the decoder of exactly the signals it uses, and where each
    value goes."""

    __slots__ = ("enums", "fields", "unpack")

    def __init__(
        self,
        codec: MessageCodec,
        pairs: tuple[tuple[str, str], ...],
        enums: tuple[tuple[str, Mapping[float, float]], ...] = (),
    ) -> None:
        signals = tuple(signal for signal, _ in pairs)
        self.unpack = codec.unpacker(signals)
        self.fields = tuple(field for _, field in pairs)
        self.enums = _positions(signals, enums)

    def apply(self, values: Sequence[float | None], inputs: TcuInputs) -> bool:
        """Set the inputs from one frame's ``values``; True if one of them is NaN (the sender
        says Init or Error: that input keeps its value and its group is not valid)."""
        if self.enums:
            values = list(values)
            for position, table in self.enums:
                value = values[position]
                if value is not None:
                    values[position] = table.get(value, math.nan)
        has_nan = False
        for field, value in zip(self.fields, values, strict=True):
            if value is None:  # a multiplexed signal not on the page received
                continue
            if value != value:
                has_nan = True
            else:
                setattr(inputs, field, value)
        return has_nan


def _positions(
    signals: tuple[str, ...], enums: tuple[tuple[str, Mapping[float, float]], ...]
) -> tuple[tuple[int, Mapping[float, float]], ...]:
    """(position, value table) of every occurrence in ``signals`` of a signal with a table."""
    tables = dict(enums)
    return tuple((i, tables[s]) for i, s in enumerate(signals) if s in tables)


def _fields_getter(fields: tuple[str, ...]) -> Callable[[object], Sequence[float]]:
    """A function giving the named attributes of an object as a tuple (one C call)."""
    if len(fields) == 1:  # attrgetter of one name gives the value itself, not a tuple
        single = operator.attrgetter(fields[0])
        return lambda obj: (single(obj),)
    return operator.attrgetter(*fields)


class TcuNode:
    """The reference TCU on two buses named ``vehicle`` and ``plant``."""

    def __init__(
        self,
        buses: Mapping[str, can.BusABC],
        *,
        vehicle_dbc: Path,
        plant_dbc: Path,
        calibration: TcuCalibration,
        tcu_map: Path | None = None,
    ) -> None:
        missing = [name for name in BUS_NAMES if name not in buses]
        if missing:
            raise TcuError(f"the TCU needs buses {', '.join(BUS_NAMES)}; missing {missing[0]!r}")
        spec = read_tcu_map(tcu_map)
        self.map_spec = spec
        self._dbs: dict[str, BusDatabase] = load_tcu_databases(
            spec, {"vehicle": Path(vehicle_dbc), "plant": Path(plant_dbc)}
        )
        self.signal_map = bind_tcu_map(spec, self._dbs)
        self._buses = {name: buses[name] for name in BUS_NAMES}
        self._waiting = {name: waiting_probe(bus) for name, bus in self._buses.items()}
        self.calibration = calibration
        d = calibration.diagnostics
        self.memory = DtcMemory(confirm_cycles=d.confirm_cycles, aging_cycles=d.aging_cycles)
        self._written: dict[int, tuple[float, ...]] = {}
        """DID values written over UDS (non-volatile: applied to every new controller)."""
        self.controller = TcuController(calibration, self.memory)
        self.inputs = TcuInputs()
        self._has_ignition = bool(self.signal_map.group_sources.get("ignition"))
        self.ignition_on = False
        """Terminal 15 as the TCU believes it (always on from the first poll without the input)."""
        self.ignition_cycles = 0
        self.resets = 0
        self._now_ns = 0
        self.uds: UdsEndpoint[UdsServer] | None = None
        self._uds_bus: str | None = None
        self.diagnostic_frames = 0
        if spec.diagnostics is not None:
            self._uds_bus = spec.diagnostics.bus
            server = UdsServer(self, ServerTiming.from_calibration(calibration.diagnostics))
            self.uds = UdsEndpoint(
                spec.diagnostics, server, self._send_diagnostic, lambda: self._now_ns
            )
        rx_ids: dict[str, list[int]] = {name: [] for name in BUS_NAMES}
        self._rx_plans: dict[str, dict[int, _RxMessage]] = {name: {} for name in BUS_NAMES}
        for message in self.signal_map.receive:
            rx_ids[message.bus].append(message.frame_id)
            codec = self._dbs[message.bus].codecs[message.frame_id]
            plan = _RxMessage(codec, message.signals, message.enums)
            self._rx_plans[message.bus][codec.key] = plan
        self.receivers = {
            name: BusReceiver(name, self._dbs[name], rx_ids[name]) for name in BUS_NAMES
        }
        self._nan: dict[tuple[str, int], bool] = {
            (m.bus, m.frame_id): False for m in self.signal_map.receive
        }
        self._groups = tuple(
            (group + "_valid", self.signal_map.group_sources[group]) for group in INPUT_GROUPS
        )
        self._tx = tuple(
            _TxMessage(m.bus, self._dbs[m.bus].codecs[m.frame_id], m.signals, m.enums)
            for m in self.signal_map.send
        )
        self._next_cycle_ns: int | None = None
        self._next_send_ns = 0
        """No message is due before this: most polls return without looking at any."""
        self.next_poll_ns = 0
        """A poll before this does nothing (the next cycle or send): the bench skips those."""
        self.sent: dict[str, int] = {name: 0 for name in BUS_NAMES}
        self.send_errors: dict[str, int] = {name: 0 for name in BUS_NAMES}
        self.cycles = 0

    # ------------------------------------------------------------------ properties
    @property
    def poll_grid_ns(self) -> int:
        """The period every useful poll falls on: the gcd of the 10 ms cycle and the send periods.

        Cycles and sends start at the first poll and move by whole periods, so a clock that
        offers only the times ``first + k * poll_grid_ns`` misses nothing a poll every
        :data:`POLL_PERIOD_NS` would do (a lock-step client asks for this tick: one round trip
        per 10 ms instead of per 1 ms).  Falls back to :data:`POLL_PERIOD_NS` when a period is
        zero or the gcd is not a whole number of poll periods."""
        grid = CYCLE_NS
        for tx in self._tx:
            if tx.cycle_ns <= 0:
                return POLL_PERIOD_NS
            grid = math.gcd(grid, tx.cycle_ns)
        return grid if grid % POLL_PERIOD_NS == 0 else POLL_PERIOD_NS

    def field_bindings(
        self,
    ) -> tuple[
        list[tuple[str, str, MessageCodec, tuple[tuple[str, str], ...]]], list[tuple[str, str, str]]
    ]:
        """(direction, bus, codec, (signal, field) pairs) of every mapped message, and the
        (bus, message, signal) bound by value-table name: what a bench checks the fields'
        signals against (the TCU itself knows no plant quantities)."""
        messages = [
            (direction, m.bus, self._dbs[m.bus].codecs[m.frame_id], m.signals)
            for direction, group in (
                ("receive", self.signal_map.receive),
                ("send", self.signal_map.send),
            )
            for m in group
        ]
        enums = [
            (m.bus, m.name, signal)
            for m in (*self.signal_map.receive, *self.signal_map.send)
            for signal, _ in m.enums
        ]
        return messages, enums

    @property
    def used_codecs(self) -> dict[str, tuple[MessageCodec, ...]]:
        """Per bus, the compiled messages the TCU reads or sends (for cross-checks)."""
        return {
            name: tuple(
                self._dbs[name].codecs[m.frame_id]
                for m in (*self.signal_map.receive, *self.signal_map.send)
                if m.bus == name
            )
            for name in BUS_NAMES
        }

    @property
    def outputs(self) -> TcuOutputs:
        """The controller's last outputs (what the node sends)."""
        return self.controller.out

    @property
    def frame_counts(self) -> dict[str, dict[str, object]]:
        """Per bus: frames sent, send errors and the receiver's counts."""
        return {
            name: {
                "sent": self.sent[name],
                "send_errors": self.send_errors[name],
                **self.receivers[name].counts,
                "diagnostic": self.diagnostic_frames if name == self._uds_bus else 0,
            }
            for name in BUS_NAMES
        }

    # ------------------------------------------------------------------ work
    def poll(self, now_ns: int) -> None:
        """On each 10 ms cycle: receive, supervise, run the controller; then send what is due.

        Frames wait in the bus's queue until the next cycle (the controller acts on the newest
        values only, as an ECU's task reads its receive buffers); supervision timestamps them at
        the cycle, so the timeout resolution is one cycle.  Never blocks.
        """
        if self._next_cycle_ns is None:
            self._next_cycle_ns = now_ns
        if now_ns >= self._next_cycle_ns:
            self._now_ns = now_ns
            self._receive(now_ns)
            self._update_validity()
            self._update_ignition()
            self.controller.step(self.inputs, now_ns)
            if self.uds is not None:
                self.uds.step()
            self.cycles += 1
            self._next_cycle_ns += CYCLE_NS
            if self._next_cycle_ns <= now_ns:  # fell behind (real time): do not burst
                self._next_cycle_ns = now_ns + CYCLE_NS
        if now_ns >= self._next_send_ns:
            self._send_due(now_ns)
        self.next_poll_ns = min(self._next_cycle_ns, self._next_send_ns)

    def _receive(self, now_ns: int) -> None:
        inputs = self.inputs
        nan_flags = self._nan
        for name in BUS_NAMES:
            bus = self._buses[name]
            receiver = self.receivers[name]
            plans = self._rx_plans[name]
            waiting = self._waiting[name]
            errors = 0
            uds = self.uds if name == self._uds_bus else None
            uds_ids = uds.rx_ids if uds is not None else frozenset()
            while waiting is None or waiting():
                try:
                    msg = bus.recv(0)
                    if msg is None:
                        break
                    if msg.arbitration_id in uds_ids and uds is not None and uds.feed(msg):
                        self.diagnostic_frames += 1
                        continue
                    parts = receiver.split(msg) if receiver.has_containers else None
                    if parts is not None:  # a container frame: each PDU on its own
                        for part in parts:
                            self._accept_one(name, receiver, plans, part, now_ns)
                        continue
                    codec = receiver.check(msg, now_ns)
                except Exception:  # a datagram the driver cannot unpack, a
                    # frame no decoder expects: counted as rejected, and the TCU goes on
                    receiver.count_malformed()
                    errors += 1
                    if errors >= _MAX_RECEIVE_ERRORS:  # a channel that fails on every call
                        break
                    continue
                if codec is None:
                    continue
                plan = plans[codec.key]
                nan_flags[(name, codec.key)] = plan.apply(plan.unpack(msg.data), inputs)
            receiver.poll(now_ns)

    def _accept_one(
        self,
        bus: str,
        receiver: BusReceiver,
        plans: Mapping[int, _RxMessage],
        msg: can.Message,
        now_ns: int,
    ) -> None:
        """Check and apply one frame (a PDU of a container frame)."""
        codec = receiver.check(msg, now_ns)
        if codec is not None:
            plan = plans[codec.key]
            self._nan[(bus, codec.key)] = plan.apply(plan.unpack(msg.data), self.inputs)

    def _update_validity(self) -> None:
        inputs = self.inputs
        receivers = self.receivers
        nan_flags = self._nan
        for flag, sources in self._groups:
            valid = bool(sources)
            for bus, frame_id in sources:
                if not receivers[bus].is_valid(frame_id) or nan_flags[(bus, frame_id)]:
                    valid = False
                    break
            setattr(inputs, flag, valid)

    # ------------------------------------------------------------------ ignition and ECU
    def _update_ignition(self) -> None:
        """Follow terminal 15: a valid frame sets it, a missing message keeps the last state."""
        inputs = self.inputs
        if not self._has_ignition:
            on = True
        elif inputs.ignition_valid:
            on = inputs.ignition >= 0.5
        else:
            on = self.ignition_on
        if on and not self.ignition_on:
            self.ignition_on = True
            self.ignition_cycles += 1
            self.memory.start_cycle()
            self._new_controller()
        elif not on and self.ignition_on:
            self.ignition_on = False
            self.memory.end_cycle()
            self.controller.ignition_on = False
        elif not on:
            self.controller.ignition_on = False

    def _new_controller(self) -> None:
        """A fresh strategy (volatile state cleared) on the same fault memory."""
        out = self.controller.out
        self.controller = TcuController(self.calibration, self.memory)
        self.controller.ignition_on = self.ignition_on
        # the frames keep what they sent until the new controller's first cycle
        self.controller.out = out
        for did, values in self._written.items():
            self._apply_written(did, values)

    def _apply_written(self, did: int, values: tuple[float, ...]) -> None:
        if did == 0x0110:
            self.controller.engage.creep_torque_nm = values[0]

    def _send_diagnostic(self, msg: can.Message) -> None:
        assert self._uds_bus is not None
        msg.timestamp = self._now_ns / 1e9
        try:
            self._buses[self._uds_bus].send(msg)
        except can.CanError:
            self.send_errors[self._uds_bus] += 1
            return
        self.sent[self._uds_bus] += 1

    # EcuPort: what the UDS server reads and does ------------------------------------------
    def did_values(self) -> dict[int, tuple[float, ...]]:
        return self.controller.diagnostic_values()

    def write_did(self, did: int, values: tuple[float, ...]) -> None:
        self._written[did] = values
        self._apply_written(did, values)

    def vehicle_speed_kmh(self) -> float:
        return self.controller.diagnostic_values()[0x0100][0]

    def hard_reset(self) -> None:
        self.resets += 1
        self._new_controller()

    def clear_dtcs(self) -> None:
        self.memory.clear()
        self.controller.diagnostics.restart_monitors()

    def _send_due(self, now_ns: int) -> None:
        outputs = self.controller.out
        next_send = 1 << 62
        for tx in self._tx:
            if tx.due_ns is None:
                tx.due_ns = now_ns
            if now_ns < tx.due_ns:
                next_send = min(next_send, tx.due_ns)
                continue
            values: Sequence[float] = tx.outputs(outputs)
            if tx.enums:
                values = list(values)
                for position, table in tx.enums:
                    values[position] = table.get(values[position], math.nan)
            codec = tx.codec
            data = codec.container_header + tx.pack(values, tx.counter)
            tx.counter = codec.next_counter(tx.counter)
            tx.due_ns += tx.cycle_ns
            if tx.due_ns <= now_ns:
                tx.due_ns = now_ns + tx.cycle_ns
            next_send = min(next_send, tx.due_ns)
            message = Frame.data_frame(
                codec.frame_id,
                data,
                is_extended_id=codec.is_extended,
                is_fd=codec.is_fd,
                bitrate_switch=codec.brs,
                timestamp=now_ns / 1e9,
            )
            try:
                self._buses[tx.bus].send(message)
            except can.CanError:
                self.send_errors[tx.bus] += 1
                continue
            self.sent[tx.bus] += 1
        self._next_send_ns = next_send

    def run(self, clock: Clock, stop_event: threading.Event, until_ns: int | None = None) -> None:
        """Poll every millisecond on ``clock`` until ``stop_event`` is set (or ``until_ns``)."""
        deadline = clock.now_ns()
        while not stop_event.is_set():
            now = clock.now_ns()
            if until_ns is not None and now >= until_ns:
                break
            self.poll(now)
            deadline += POLL_PERIOD_NS
            if deadline <= now:
                deadline = now + POLL_PERIOD_NS
            clock.wait_until(deadline)
