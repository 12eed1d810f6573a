"""The receive path: frames taken off each bus, logged as they came, told apart (the bench's own
echoes, another sender of its ids, UDS responses), passed through the RX faults, supervised
(timeout, counter, CRC: :class:`hil.can.supervision.BusReceiver`), decoded and written into
the plant's inputs; supervision events go to the event log and invalid ones to the safe states.

What a step walks is looked up once (:attr:`Receiver._paths`, one tuple per bus, and per
received message its decoder of exactly the mapped signals), so an idle bus costs one probe.
"""

from __future__ import annotations

import math
import struct
from collections import deque
from collections.abc import Callable, Mapping

import can

from hil.bench.can_faults import RxFaults
from hil.bench.config import ALL_WAITING, WHOLE_INPUTS, BenchConfig, frames_per_step
from hil.bench.echoes import take_echo
from hil.bench.safe import SafeStates
from hil.bench.sender import ChannelCounts
from hil.bench.timing_faults import DelayLine
from hil.can.channels import waiting_probe
from hil.can.codegen import Unpacker
from hil.can.event_log import EventLog
from hil.can.supervision import BusReceiver
from hil.recorder import CanRecorder
from hil.recorder_mf4 import Mf4Recorder
from hil.signal_map import ReceiveMessage, ReceiveSignal, SignalMap
from hil.uds.addressing import UdsAddressing
from plant.interface import PlantInputs

__all__ = ["Receiver", "receive_maps"]

_MAX_RECEIVE_ERRORS = 64
"""Receive errors in one drain of one bus before the bench moves on to the next step."""

RxPlan = tuple[ReceiveMessage, Unpacker, tuple[tuple[ReceiveSignal, bool], ...]]
"""A received message's map entry, the decoder of exactly its signals, and each signal with
whether its plant input is a whole number (``WHOLE_INPUTS``)."""
DiagSink = Callable[[can.Message, int], None]
RxPath = tuple[
    str,
    can.BusABC,
    BusReceiver,
    ChannelCounts,
    frozenset[int],
    frozenset[int],
    Callable[[], int] | None,
    int,
]
"""What :meth:`Receiver.receive` walks per bus: (name, bus, its supervision, its counts, the
bench's own ids, the diagnostic ids, an "anything waiting?" probe or None, the drain limit)."""


def receive_maps(signal_map: SignalMap) -> dict[tuple[str, int], ReceiveMessage]:
    """Every received message of the map by (bus, key in the bus database)."""
    return {
        (name, rm.codec.key): rm
        for name, bus_map in signal_map.buses.items()
        for rm in bus_map.receive
    }


class Receiver:
    """Drains every bus once per step (:meth:`receive`) and applies what it received."""

    def __init__(
        self,
        signal_map: SignalMap,
        config: BenchConfig,
        buses: Mapping[str, can.BusABC],
        counts: Mapping[str, ChannelCounts],
        *,
        own_ids: dict[str, frozenset[int]],
        echoes: Mapping[str, deque[tuple[int, bytes]]],
        faults: RxFaults,
        delays: DelayLine,
        safe: SafeStates,
        inputs: PlantInputs,
        observed: dict[str, float],
        event_log: EventLog,
        recorder: CanRecorder | Mf4Recorder | None,
    ) -> None:
        self._map = signal_map
        self._config = config
        self._buses = buses
        self._counts = counts
        self._own_ids = own_ids
        self._echoes = echoes
        self._faults = faults
        self._delays = delays
        self._safe = safe
        self._inputs = inputs
        self._observed = observed
        self._event_log = event_log
        self._recorder = recorder
        self.silenced: frozenset[str] = frozenset()
        """Channels a ``silence`` fault holds (set by the fault schedule)."""
        self.receivers: dict[str, BusReceiver] = {}
        self._plans: dict[tuple[str, int], RxPlan] = {}
        for name, bus_map in signal_map.buses.items():
            self.receivers[name] = BusReceiver(
                name, bus_map.db, [m.codec.key for m in bus_map.receive]
            )
            for rm in bus_map.receive:
                unpack = rm.codec.unpacker(tuple(s.signal for s in rm.signals))
                targets = tuple((s, s.input in WHOLE_INPUTS) for s in rm.signals)
                self._plans[(name, rm.codec.key)] = (rm, unpack, targets)
        self._diag_ids: dict[str, frozenset[int]] = {name: frozenset() for name in buses}
        self._diag_sink: DiagSink | None = None
        self._paths: tuple[RxPath, ...] = ()
        self._build_paths()

    def set_diagnostics(self, d: UdsAddressing, sink: DiagSink | None) -> None:
        """Frames with ``d``'s response id go to ``sink(msg, t_ns)`` (when one is given), its
        request ids are the bench's own."""
        self._diag_ids = {name: frozenset() for name in self._buses}
        self._diag_ids[d.bus] = frozenset({d.response_id})
        self._own_ids[d.bus] = self._own_ids[d.bus] | {d.request_id, d.functional_id}
        self._diag_sink = sink
        self._build_paths()

    def _build_paths(self) -> None:
        self._paths = tuple(
            (
                name,
                bus,
                self.receivers[name],
                self._counts[name],
                self._own_ids[name],
                self._diag_ids[name],
                waiting_probe(bus),
                frames_per_step(self._map.buses[name].db.bitrate, self._config.step_ns)
                if self._config.rx_at_bus_pace
                else ALL_WAITING,
            )
            for name, bus in self._buses.items()
        )

    def receive(self, t_ns: int) -> None:
        """Take and apply what every bus has waiting; then each bus's supervision events."""
        drain = self._drain
        for name, bus, receiver, counts, own_ids, diag_ids, waiting, limit in self._paths:
            if waiting is None or waiting():
                drain(name, bus, receiver, counts, own_ids, diag_ids, t_ns, limit, waiting)
            events = receiver.poll(t_ns)
            if events:
                for event in events:
                    self._event_log.add(event)
                    if not event.valid:
                        self._safe.on_invalid(name, event)

    def _drain(
        self,
        name: str,
        bus: can.BusABC,
        receiver: BusReceiver,
        counts: ChannelCounts,
        own_ids: frozenset[int],
        diag_ids: frozenset[int],
        t_ns: int,
        limit: int = ALL_WAITING,
        waiting: Callable[[], int] | None = None,
    ) -> None:
        """Take the frames waiting on ``bus`` (at most ``limit``; -1: all) and handle each;
        with a ``waiting`` probe, stop when it says the queue is empty (no empty ``recv``)."""
        silenced = name in self.silenced
        rx_faults = self._faults.by_key
        held = self._delays.queues
        log = self._log_received
        accept = self._accept
        faulted = self._faulted
        errors = 0
        taken = 0
        while taken != limit and (waiting is None or waiting()):
            try:
                msg = bus.recv(0)
            except Exception:  # any driver: a datagram it cannot unpack, ...
                # ... a frame it refuses: counted, and the bench goes on (never a crash)
                counts.rejected += 1
                receiver.count_malformed()
                errors += 1
                if errors >= _MAX_RECEIVE_ERRORS:  # a channel that fails on every call
                    break
                continue
            if msg is None:
                break
            taken += 1
            if msg.arbitration_id in own_ids and not msg.is_error_frame:
                echoes = self._echoes.get(name)
                if echoes is not None and take_echo(echoes, msg):
                    counts.own_echoes += 1
                    continue
                # someone else sends one of the bench's own ids: in the record, not supervised
                counts.foreign += 1
                log(name, msg, counts, receiver, t_ns)
                continue
            if silenced:
                counts.dropped_by_fault += 1
                continue
            # counted and logged as it came off the bus: the log holds what was on the wire;
            # what an RX fault then does to the frame shows in the supervision events
            if not log(name, msg, counts, receiver, t_ns):
                continue
            if msg.arbitration_id in diag_ids and not msg.is_error_frame:
                counts.diagnostic += 1
                if self._diag_sink is not None:
                    self._diag_sink(msg, t_ns)
                continue
            parts = receiver.split(msg) if receiver.has_containers else None
            # a container frame: each contained PDU faulted and supervised on its own
            for part in (msg,) if parts is None else parts:
                if rx_faults or held:
                    after = faulted(name, part, counts, t_ns)
                    if after is None:
                        continue
                    part = after
                accept(name, receiver, counts, part, t_ns)

    def _faulted(
        self, name: str, msg: can.Message, counts: ChannelCounts, t_ns: int
    ) -> can.Message | None:
        """``msg`` through the RX faults (and behind the frames of its message still delayed);
        None when dropped (counted) or held (the delay line delivers it later)."""
        delayed_before = self._delays.seq
        out = self._faults.apply(name, msg, t_ns)
        if out is None and self._delays.seq == delayed_before:  # dropped, not merely delayed
            counts.dropped_by_fault += 1
        return out

    def _log_received(
        self, name: str, msg: can.Message, counts: ChannelCounts, receiver: BusReceiver, t_ns: int
    ) -> bool:
        """Count and log a received frame; False (counted as rejected) when no CAN frame can
        be what it holds (an id or DLC out of range, only an unchecked Message has those)."""
        if self._recorder is not None:
            try:
                self._recorder.log(msg, name, True, t_ns)
            except (ValueError, TypeError, OverflowError, struct.error):
                counts.rejected += 1
                receiver.count_malformed()
                return False
            counts.logged += 1
        counts.received += 1
        return True

    def deliver(self, bus: str, msg: can.Message, t_ns: int) -> None:
        """A received frame whose delay is over (already counted and logged when it came); a
        container frame is split here, each of its PDUs supervised on its own."""
        receiver = self.receivers[bus]
        counts = self._counts[bus]
        parts = receiver.split(msg) if receiver.has_containers else None
        for part in (msg,) if parts is None else parts:
            self._accept(bus, receiver, counts, part, t_ns)

    def _accept(
        self, bus: str, receiver: BusReceiver, counts: ChannelCounts, msg: can.Message, t_ns: int
    ) -> None:
        """Supervise, decode and apply one received frame (already counted and logged)."""
        try:
            codec = receiver.check(msg, t_ns)
        except Exception:  # an unchecked frame no decoder expects
            receiver.count_malformed()
            codec = None
        if codec is None:
            counts.rejected += 1  # an invalidating reject reaches receive as an event
            return
        plan = self._plans.get((bus, codec.key))
        if plan is None or not receiver.is_valid(codec.key):
            return
        rm, unpack, targets = plan
        inputs = self._inputs
        for (s, whole), decoded in zip(targets, unpack(msg.data), strict=True):
            value = math.nan if decoded is None else decoded  # None: not on this mux page
            if s.enum is not None:
                value = s.enum.get(value, math.nan)
            if s.observe is not None:
                self._observed[s.observe] = value
            elif value != value:  # NaN: the sender says Init/Error -> treat as invalid
                self._safe.apply_signal(rm, s)
            elif whole:  # a code: a fraction is no value of it -> treat as invalid
                if float(value).is_integer():
                    setattr(inputs, s.input, int(value))  # type: ignore[arg-type]
                else:
                    self._safe.apply_signal(rm, s)
            else:
                setattr(inputs, s.input, value)  # type: ignore[arg-type]
