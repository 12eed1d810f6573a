"""The bench: binds the plant to CAN through the signal map, with faults, supervision, recorder.

One plant step (DESIGN.md "data flow"): receive frames → faults on RX → supervision (timeout,
counter, CRC) → decode → actuator inputs → ``plant.step`` → sensors → sensor faults → for each
TX message due: encode (+counter, CRC) → faults on TX → send → recorder → nodes that share the
clock (the in-process reference TCU) → samplers (trace, metrics).

The same code path serves virtual and real time: only the injected clock differs.  The bench never
knows who is on the other side of its buses.
"""

from __future__ import annotations

import contextlib
import dataclasses
import heapq
import math
import operator
import random
import struct
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, cast, get_type_hints

import can

from hil.can.channels import (
    BusSpec,
    check_distinct_channels,
    default_bus_specs,
    echoes_own_frames,
    open_bus,
    waiting_probe,
)
from hil.can.codec import FD_LENGTHS, MessageCodec, frame_key
from hil.can.codegen import Packer, Unpacker
from hil.can.event_log import SEND_FAILED, EventLog
from hil.can.frame import Frame
from hil.can.supervision import BusReceiver, SupervisionEvent
from hil.clock import Clock, TimingStats
from hil.errors import ConfigError, MapError
from hil.faults import ActuatorFault, CanFault, Fault, FaultTimeline, SensorFault
from hil.recorder import CanRecorder
from hil.recorder_mf4 import Mf4Recorder
from hil.signal_map import ReceiveMessage, ReceiveSignal, SendMessage, SignalMap, load_signal_map
from hil.uds.addressing import UdsAddressing
from plant import Plant, PlantConfigError, load_vehicle
from plant.interface import ActuatorFaults, PlantInputs, Sensors

__all__ = ["Bench", "BenchConfig", "Node", "StepObserver", "frames_per_step"]

_NS = 1_000_000_000
_MAX_RECEIVE_ERRORS = 64
"""Receive errors in one drain of one bus before the bench moves on to the next step."""
_MAX_PENDING_ECHOES = 4096
_ECHO_LOOKAHEAD = 16
"""How far past the oldest pending echo a frame is looked for (echoes lost in between)."""


_SHORTEST_FRAME_BITS = 47
"""A classic data frame with an 11-bit id, no data and no stuff bit, and its interframe space:
the most frames a bus can carry in a given time."""
_DEFAULT_BITRATE = 1_000_000
"""For a DBC that gives no ``Baudrate``: the fastest classic CAN bus."""
_ALL_WAITING = -1
"""A drain limit no count reaches: take every frame waiting."""
#: Plant inputs declared ``int`` (codes: intervention type, lever, paddles, ignition).  A decoded
#: CAN value is a float; the bench writes these as ints, as the scenario timeline does, so the
#: plant gets the types it declares (the optional compiled plant checks them).
_WHOLE_INPUTS = frozenset(name for name, t in get_type_hints(PlantInputs).items() if t is int)


def frames_per_step(bitrate: int | None, step_ns: int) -> int:
    """The most frames a bus at ``bitrate`` (None: 1 Mbit/s) can deliver within one step."""
    bits = (bitrate or _DEFAULT_BITRATE) * step_ns / 1e9
    return max(1, math.ceil(bits / _SHORTEST_FRAME_BITS))


class Node(Protocol):
    """Anything that runs on the bench's clock in the same process (the reference TCU).

    A node may also have an attribute ``next_poll_ns``: the bench time before which a poll
    would do nothing (the reference TCU's next cycle or send); the bench then skips the polls
    before it.  A node without one is polled after every step.
    """

    def poll(self, now_ns: int) -> None: ...


class _ScheduledNode(Protocol):
    next_poll_ns: int

    def poll(self, now_ns: int) -> None: ...


class _EveryStep:
    """A node without a schedule of its own: polled after every step."""

    __slots__ = ("next_poll_ns", "node")

    def __init__(self, node: Node) -> None:
        self.node = node
        self.next_poll_ns = 0

    def poll(self, now_ns: int) -> None:
        self.node.poll(now_ns)


StepObserver = Callable[["Bench", int], None]


@dataclass(frozen=True)
class BenchConfig:
    """Station data for one bench: what car, which map, which buses, how fine a step."""

    vehicle: str | Path = "paper_dsg"
    signal_map: Path | None = None
    step_ns: int = 1_000_000
    buses: Mapping[str, BusSpec] | None = None
    """Bus specs by bus name; None: a private virtual channel per bus."""
    seed: int = 0
    run_tag: str = "bench"
    """Makes default virtual channel names unique to this run."""
    tx_phase: str = "aligned"
    """When each periodic message is first sent: ``"aligned"``, every message with the first
    step (then every cycle, so messages of related cycles leave in the same step); or
    ``"spread"``, the i-th message (by cycle, bus, frame id) ``i`` steps later modulo its cycle,
    so a step sends one or two frames instead of up to all of them back to back.  In real time
    on a socket bus each send costs ≈ 20 µs, so aligned frames leave up to ≈ 150 µs after the
    step and their timing jitters with how many share the step; spread keeps every frame
    within a few µs of its schedule."""
    tx_at_tick: bool = False
    """Send the frames due at ``t`` first, encoded from the state the previous step computed,
    then compute the step (one step of latency, none of jitter: in real time a frame leaves at
    its tick instead of after the step's work); False: compute the step, then send the frames
    due at ``t`` with its state (virtual time: frames carry the state at their timestamp)."""
    rx_at_bus_pace: bool = False
    """Take from each channel per step at most the frames its bitrate can carry in one step
    (:func:`frames_per_step`); the rest wait in the interface's queue for the next steps, as a
    CAN controller would deliver them.  For real time: a transport that bunches frames (UDP
    from a process that woke late) then cannot make one step do the work of many and overrun;
    the bench still keeps up with a saturated bus.  False: every waiting frame, every step."""


@dataclass
class _TxState:
    """Per transmitted message: its counter, schedule and last payload (for faults)."""

    send: SendMessage
    bus: str
    codec: MessageCodec
    getter: Callable[[Sensors], tuple[float, ...]]
    names: tuple[str, ...]
    cycle_ns: int
    next_ns: int
    counter: int = 0
    last_payload: bytes = b""
    faults: list[CanFault] = field(default_factory=list)
    mux_selector: str | None = None
    """For a multiplexed message: the multiplexer signal, and the pages sent in turn."""
    mux_pages: tuple[int, ...] = ()
    mux_index: int = 0
    enums: tuple[tuple[str, Mapping[float, float]], ...] = ()
    """Enum signals: the bench's code -> the DBC's value (by value-table name)."""
    pack: Packer | None = None
    """The payload from the values of ``names`` then ``extra_names`` (generated for exactly
    these signals: :meth:`MessageCodec.packer`); bound once the faults are known."""
    extra_names: tuple[str, ...] = ()
    """Signals sent only when a fault or the multiplexer sets them (otherwise their start
    value): the mux selector, the signals a fault of the scenario overrides."""
    positions: Mapping[str, int] = field(default_factory=dict)
    """Signal -> its position in the packed values."""
    enum_positions: tuple[tuple[int, Mapping[float, float]], ...] = ()
    extra_values: tuple[None, ...] = ()

    def bind(self, faults: Iterable[Fault]) -> None:
        """Bind the packer for the map's signals and whatever ``faults`` may override."""
        extra = [] if self.mux_selector is None else [self.mux_selector]
        for f in faults:
            if (
                isinstance(f, CanFault)
                and (f.bus, f.message) == (self.bus, self.codec.name)
                and f.signal is not None
                and f.signal in self.codec.layouts  # any other name: nothing to send
            ):
                extra.append(f.signal)
        self.extra_names = tuple(n for n in dict.fromkeys(extra) if n not in self.names)
        order = (*self.names, *self.extra_names)
        self.positions = {name: i for i, name in enumerate(order)}
        self.enum_positions = tuple((self.positions[name], table) for name, table in self.enums)
        self.pack = self.codec.packer(order)
        self.extra_values = (None,) * len(self.extra_names)


_TX_ORDER = operator.attrgetter("next_ns", "codec.frame_id")
"""The transmit list's order: next due first, then by id (the order frames of a tick leave in)."""


class _Observer:
    """A step observer and when it is next due (mutable: updated in place every call)."""

    __slots__ = ("every_ns", "fn", "next_ns")

    def __init__(self, every_ns: int, fn: StepObserver) -> None:
        self.every_ns = every_ns
        self.next_ns = 0
        self.fn = fn


@dataclass
class ChannelCounts:
    sent: int = 0
    received: int = 0
    logged: int = 0
    rejected: int = 0
    dropped_by_fault: int = 0
    diagnostic: int = 0
    """Received UDS frames (the diagnostics response id): logged, handed to the tester, never
    supervised or counted as rejected."""
    own_echoes: int = 0
    """Frames the bench sent that its own channel handed back (udp_multicast loops every frame
    back to its sender); neither logged again nor supervised."""
    foreign: int = 0
    """Frames of one of the bench's own ids that are not its echoes: another sender of the
    bench's messages (a spoofer); counted in ``received`` and logged, never supervised."""

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


class Bench:
    """Plant + buses + supervision + faults + recorder, stepped on an injected clock."""

    def __init__(
        self,
        config: BenchConfig,
        clock: Clock,
        *,
        faults: Sequence[Fault] = (),
        recorder: CanRecorder | Mf4Recorder | None = None,
        signal_map: SignalMap | None = None,
        plant: Any = None,
    ) -> None:
        self.config = config
        self.clock = clock
        if plant is not None:  # another plant with the same interface (a plant FMU: hil.fmi)
            self.plant = plant
        else:
            try:
                self.plant = Plant(load_vehicle(config.vehicle), dt_s=config.step_ns / _NS)
            except PlantConfigError as exc:
                raise ConfigError(str(exc)) from None
        self.map = signal_map if signal_map is not None else load_signal_map(config.signal_map)
        self.inputs = PlantInputs()
        self.observed: dict[str, float] = {n: math.nan for n in self.map.observed_names()}
        self.event_log = EventLog()
        """Every supervision event (and refused send) counted, the latest kept, the full list
        handed to the log's sinks (the runner streams it into the run folder)."""
        self.recorder = recorder
        self.timing = TimingStats(step_ns=config.step_ns)
        self.counts: dict[str, ChannelCounts] = {name: ChannelCounts() for name in self.map.buses}
        self._rng = random.Random(config.seed)
        self._nodes: list[_ScheduledNode] = []
        """Nodes with a ``next_poll_ns`` (the others wrapped in :class:`_EveryStep`)."""
        self._observers: list[_Observer] = []
        self._delayed: list[tuple[int, int, str, bytes, int, bool]] = []
        self._delay_seq = 0
        self._delay_queues: dict[tuple[str, int, bool], list[int]] = {}
        """Per message (bus, key, rx) with frames still held by a delay: [count, last due ns].
        A frame of such a message waits behind them, also once the fault has ended, so a delay
        never reorders a message's frames (its counters stay in sequence)."""
        self.now_ns = 0
        self.steps = 0
        self._tx_at_tick = config.tx_at_tick

        specs = dict(config.buses) if config.buses is not None else {}
        defaults = default_bus_specs(config.run_tag)
        unknown = set(specs) - set(self.map.buses)
        if unknown:
            raise MapError(
                f"{self.map.path}: no bus named {sorted(unknown)[0]!r} in the signal map "
                f"(it has {sorted(self.map.buses)})"
            )
        self.bus_specs: dict[str, BusSpec] = {}
        self.buses: dict[str, can.BusABC] = {}
        self.receivers: dict[str, BusReceiver] = {}
        self._rx_maps: dict[tuple[str, int], ReceiveMessage] = {}
        self._rx_plans: dict[
            tuple[str, int], tuple[ReceiveMessage, Unpacker, tuple[tuple[ReceiveSignal, bool], ...]]
        ] = {}
        """Per received message: its map entry, the decoder of exactly its signals, and each
        signal with whether its plant input is a whole number (``_WHOLE_INPUTS``)."""
        self._tx: list[_TxState] = []
        for name in self.map.buses:
            self.bus_specs[name] = (
                specs.get(name)
                or defaults.get(name)
                or BusSpec(name=name, interface="virtual", channel=f"{config.run_tag}-{name}")
            )
        check_distinct_channels(self.bus_specs.values())
        try:
            for name, bus_map in self.map.buses.items():
                spec = self.bus_specs[name]
                self.buses[name] = open_bus(
                    spec,
                    bitrate=bus_map.db.bitrate,
                    fd=bus_map.db.is_fd,
                    data_bitrate=bus_map.db.data_bitrate,
                )
                rx_ids = [m.codec.key for m in bus_map.receive]
                self.receivers[name] = BusReceiver(name, bus_map.db, rx_ids)
                for rm in bus_map.receive:
                    self._rx_maps[(name, rm.codec.key)] = rm
                    unpack = rm.codec.unpacker(tuple(s.signal for s in rm.signals))
                    targets = tuple((s, s.input in _WHOLE_INPUTS) for s in rm.signals)
                    self._rx_plans[(name, rm.codec.key)] = (rm, unpack, targets)
                for sm in bus_map.send:
                    self._tx.append(self._make_tx(name, sm))
        except BaseException:
            self.close()
            raise
        # Buses that hand the bench its own frames back: what was sent and not yet seen again
        # (in send order; bounded, so a channel that stops echoing costs no memory).
        self._echoes: dict[str, deque[tuple[int, bytes]]] = {
            name: deque(maxlen=_MAX_PENDING_ECHOES)
            for name, spec in self.bus_specs.items()
            if echoes_own_frames(spec)
        }
        if config.tx_phase == "spread":
            by_cycle = sorted(self._tx, key=lambda s: (s.cycle_ns, s.bus, s.codec.frame_id))
            for i, state in enumerate(by_cycle):
                state.next_ns = config.step_ns + (i * config.step_ns) % state.cycle_ns
        elif config.tx_phase != "aligned":
            self.close()
            raise ConfigError(f"tx_phase {config.tx_phase!r}: expected 'aligned' or 'spread'")
        self._tx.sort(key=_TX_ORDER)

        self._silenced: frozenset[str] = frozenset()
        self._timeline = FaultTimeline(tuple(self._resolve_fault(f) for f in faults))
        try:
            self._validate_faults()
        except BaseException:
            self.close()  # the buses are open by now: never leave them behind
            raise
        for state in self._tx:
            state.bind(self._timeline.faults)
        self._next_fault_instant = 0
        self._sensor_faults: list[SensorFault] = []
        self._rx_faults: dict[tuple[str, int], list[CanFault]] = {}
        self._bus_faults: dict[str, list[CanFault]] = {}
        self._flood_next: dict[int, int] = {}
        self._stuck_values: dict[str, float] = {}
        self._apply_fault_instant(0)
        self._own_ids: dict[str, frozenset[int]] = {
            name: frozenset(s.codec.frame_id for s in self._tx if s.bus == name)
            | {
                f.frame_id
                for f in self._timeline.faults
                if isinstance(f, CanFault) and f.kind == "flood" and f.bus == name
            }
            for name in self.buses
        }
        # Diagnostics (UDS) frames are not DBC messages: the response id is handed to the
        # tester (when one is attached), the request ids are the bench's own.
        self.diagnostics = self.map.diagnostics
        self._diag_ids: dict[str, frozenset[int]] = {name: frozenset() for name in self.buses}
        self._diag_sink: Callable[[can.Message, int], None] | None = None
        if self.diagnostics is not None and self.diagnostics.bus in self.buses:
            d = self.diagnostics
            self._diag_ids[d.bus] = frozenset({d.response_id})
            self._own_ids[d.bus] = self._own_ids[d.bus] | {d.request_id, d.functional_id}
        self._build_rx_paths()

    def _build_rx_paths(self) -> None:
        # What _receive walks every step, looked up once: (name, bus, receiver, counts,
        # own ids, diagnostic ids, "anything waiting?" probe or None).
        self._rx_paths = tuple(
            (
                name,
                bus,
                self.receivers[name],
                self.counts[name],
                self._own_ids[name],
                self._diag_ids[name],
                waiting_probe(bus),
                frames_per_step(self.map.buses[name].db.bitrate, self.config.step_ns)
                if self.config.rx_at_bus_pace
                else _ALL_WAITING,
            )
            for name, bus in self.buses.items()
        )

    # ---------------------------------------------------------------- construction helpers
    def _make_tx(self, bus: str, sm: SendMessage) -> _TxState:
        codec = sm.codec
        cycle_ms = codec.cycle_time_ms
        if not cycle_ms:
            raise MapError(
                f"{self.map.path}: buses.{bus}.send.{codec.name}: the DBC gives no cycle time "
                "(GenMsgCycleTime) for a message the bench must send periodically; set cycle_ms"
            )
        quantities = tuple(q for _, q in sm.signals)
        getter: Callable[[Sensors], tuple[float, ...]]
        if len(quantities) == 1:
            single = operator.attrgetter(quantities[0])

            def getter(s: Sensors) -> tuple[float, ...]:
                return (single(s),)
        else:
            getter = operator.attrgetter(*quantities)
        cycle_ns = round(cycle_ms * 1_000_000)
        selector, pages = _mux_pages(codec, {s for s, _ in sm.signals})
        return _TxState(
            send=sm,
            bus=bus,
            codec=codec,
            getter=getter,
            names=tuple(s for s, _ in sm.signals),
            cycle_ns=cycle_ns,
            next_ns=self.config.step_ns,  # first frames with the first step, then every cycle
            mux_selector=selector,
            mux_pages=pages,
            enums=sm.enums,
        )

    def _resolve_fault(self, f: Fault) -> Fault:
        """A CAN fault naming the library's message and signal names, in this map's names."""
        if not isinstance(f, CanFault) or f.message is None:
            return f
        message = self.map.resolve_message(f.bus, f.message)
        signal = f.signal
        if signal is not None:
            signal = self.map.resolve_signal(f.bus, message, signal)
        if (message, signal) == (f.message, f.signal):
            return f
        return dataclasses.replace(f, message=message, signal=signal)

    def _validate_faults(self) -> None:
        tx_names = {(s.bus, s.codec.name) for s in self._tx}
        rx_names = {(b, rm.codec.name) for (b, _), rm in self._rx_maps.items()}
        sensor_names = set(Sensors.__dataclass_fields__)
        for f in self._timeline.faults:
            if isinstance(f, CanFault):
                if f.bus not in self.buses:
                    raise ConfigError(f"fault {f.label or f.kind}: no bus named {f.bus!r}")
                if f.message is not None and (f.bus, f.message) not in tx_names | rx_names:
                    raise ConfigError(
                        f"fault {f.label or f.kind}: bus {f.bus!r} has no message {f.message!r} "
                        "that the bench sends or receives"
                    )
            elif isinstance(f, SensorFault) and f.quantity not in sensor_names:
                raise ConfigError(
                    f"fault {f.label or f.kind}: {f.quantity!r} is not a sensor quantity"
                )

    # ---------------------------------------------------------------- public API
    def add_node(self, node: Node) -> None:
        """Run ``node.poll(now_ns)`` after every bench step (an in-process TCU), or only from
        its ``next_poll_ns`` on when it has one (see :class:`Node`)."""
        scheduled = hasattr(node, "next_poll_ns")
        self._nodes.append(cast(_ScheduledNode, node) if scheduled else _EveryStep(node))

    def add_observer(self, every_ns: int, fn: StepObserver) -> None:
        """Call ``fn(bench, now_ns)`` every ``every_ns`` of bench time, after the step."""
        self._observers.append(_Observer(every_ns, fn))

    def attach_tester(
        self,
        sink: Callable[[can.Message, int], None],
        addressing: UdsAddressing | None = None,
    ) -> None:
        """Hand every received frame with the diagnostics response id to ``sink(msg, t_ns)``
        (after it is counted and logged): the UDS tester's receive path.  ``addressing``
        (a scenario's own) replaces the signal map's."""
        d = addressing if addressing is not None else self.diagnostics
        if d is None or d.bus not in self.buses:
            raise ConfigError(f"{self.map.path}: no diagnostics address on the bench's buses")
        self.diagnostics = d
        self._diag_ids = {name: frozenset() for name in self.buses}
        self._diag_ids[d.bus] = frozenset({d.response_id})
        self._own_ids[d.bus] = self._own_ids[d.bus] | {d.request_id, d.functional_id}
        self._build_rx_paths()
        self._diag_sink = sink

    def send_frame(self, bus: str, msg: can.Message) -> None:
        """Send one frame that is no DBC message (a UDS request) now: counted, logged, and
        subject to a silenced channel like any other."""
        self._send_payload(
            bus,
            msg.arbitration_id,
            msg.is_extended_id,
            bytes(msg.data),
            self.now_ns,
            fd=msg.is_fd,
            brs=msg.bitrate_switch,
        )

    def send_now(self, quantity: str, value: float) -> bool:
        """Send the message that carries sensor ``quantity`` at once, with ``value`` in its
        place (the ignition off before t = 0 and after the run); False if none carries it."""
        sensors = self.plant.sensors()
        for state in self._tx:
            signals = [s for s, q in state.send.signals if q == quantity]
            if not signals:
                continue
            values = dict(zip(state.names, state.getter(sensors), strict=True))
            for signal in signals:
                values[signal] = value
            codec = state.codec
            payload = codec.container_header + codec.encode(values, state.counter)
            modulo = codec.e2e.counter_modulo if codec.e2e is not None else 16
            state.counter = (state.counter + 1) % modulo
            self._send_payload(
                state.bus,
                codec.frame_id,
                codec.is_extended,
                payload,
                self.now_ns,
                fd=codec.is_fd,
                brs=codec.brs,
            )
            return True
        return False

    @property
    def sensors(self) -> Sensors:
        return self.plant.sensors()

    @property
    def actuator_faults(self) -> ActuatorFaults:
        return self.plant.faults

    def run(self, duration_ns: int, *, should_stop: Callable[[], bool] | None = None) -> None:
        """Step until ``duration_ns`` of bench time has passed (or ``should_stop()``)."""
        step = self.config.step_ns
        end = self.now_ns + duration_ns
        clock = self.clock
        virtual = clock.is_virtual
        record = self.timing.record
        while self.now_ns < end:
            deadline = self.now_ns + step
            lateness = clock.wait_until(deadline)
            if not virtual:
                record(lateness)
            self.step_to(deadline)
            if should_stop is not None and should_stop():
                break

    def step_to(self, t_ns: int) -> None:
        """One plant step ending at bench time ``t_ns`` (the clock has reached it)."""
        self.now_ns = t_ns
        self.steps += 1
        if t_ns >= self._next_fault_instant:
            self._apply_fault_instant(t_ns)
        if self._tx_at_tick:
            self._transmit(t_ns)
        self._receive(t_ns)
        self.plant.step(self.inputs)
        if not self._tx_at_tick:
            self._transmit(t_ns)
        if self._bus_faults:  # a flood keeps its own rate, whether or not a message is due
            self._flood(t_ns)
        if self._delayed:
            self._send_delayed(t_ns)
        for node in self._nodes:
            if t_ns >= node.next_poll_ns:
                node.poll(t_ns)
        if self.recorder is not None:
            self.recorder.flush_due(t_ns)
        for observer in self._observers:
            if t_ns >= observer.next_ns:
                observer.fn(self, t_ns)
                observer.next_ns += observer.every_ns

    def close(self) -> None:
        """Shut every bus down (idempotent)."""
        for bus in self.buses.values():
            with contextlib.suppress(Exception):
                bus.shutdown()
        self.buses = {}

    def __enter__(self) -> Bench:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def events(self) -> list[SupervisionEvent]:
        """The most recent supervision events, oldest first (at most
        :data:`~hil.can.event_log.EVENT_WINDOW`; ``event_log`` counts them all)."""
        return list(self.event_log.recent)

    def frame_counts(self) -> dict[str, dict[str, int]]:
        return {name: c.as_dict() for name, c in self.counts.items()}

    def rx_counts(self) -> dict[str, dict[str, object]]:
        return {name: r.counts for name, r in self.receivers.items()}

    # ---------------------------------------------------------------- receive side
    def _receive(self, t_ns: int) -> None:
        for name, bus, receiver, counts, own_ids, diag_ids, waiting, limit in self._rx_paths:
            if waiting is None or waiting():
                self._drain(name, bus, receiver, counts, own_ids, diag_ids, t_ns, limit, waiting)
            events = receiver.poll(t_ns)
            if events:
                for event in events:
                    self.event_log.add(event)
                    if not event.valid:
                        self._apply_safe(name, event)

    def _drain(
        self,
        name: str,
        bus: can.BusABC,
        receiver: BusReceiver,
        counts: ChannelCounts,
        own_ids: frozenset[int],
        diag_ids: frozenset[int],
        t_ns: int,
        limit: int = _ALL_WAITING,
        waiting: Callable[[], int] | None = None,
    ) -> None:
        """Take the frames waiting on ``bus`` (at most ``limit``; -1: all) and handle each;
        with a ``waiting`` probe, stop when it says the queue is empty (no empty ``recv``)."""
        silenced = name in self._silenced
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
                if echoes is not None and _take_echo(echoes, msg):
                    counts.own_echoes += 1
                    continue
                # someone else sends one of the bench's own ids: in the record, not supervised
                counts.foreign += 1
                self._log_received(name, msg, counts, receiver, t_ns)
                continue
            if silenced:
                counts.dropped_by_fault += 1
                continue
            # counted and logged as it came off the bus: the log holds what was on the wire;
            # what an RX fault then does to the frame shows in the supervision events
            if not self._log_received(name, msg, counts, receiver, t_ns):
                continue
            if msg.arbitration_id in diag_ids and not msg.is_error_frame:
                counts.diagnostic += 1
                if self._diag_sink is not None:
                    self._diag_sink(msg, t_ns)
                continue
            if self._rx_faults or self._delay_queues:
                delayed_before = self._delay_seq
                msg = self._rx_fault(name, msg, t_ns)
                if msg is None:
                    if self._delay_seq == delayed_before:  # dropped, not merely delayed
                        counts.dropped_by_fault += 1
                    continue
            parts = receiver.split(msg) if receiver.has_containers else None
            if parts is None:
                self._accept(name, receiver, counts, msg, t_ns)
            else:  # a container frame: each contained PDU supervised on its own
                for part in parts:
                    self._accept(name, receiver, counts, part, t_ns)

    def _log_received(
        self, name: str, msg: can.Message, counts: ChannelCounts, receiver: BusReceiver, t_ns: int
    ) -> bool:
        """Count and log a received frame; False (counted as rejected) when no CAN frame can
        be what it holds (an id or DLC out of range, only an unchecked Message has those)."""
        if self.recorder is not None:
            try:
                self.recorder.log(msg, name, True, t_ns)
            except (ValueError, TypeError, OverflowError, struct.error):
                counts.rejected += 1
                receiver.count_malformed()
                return False
            counts.logged += 1
        counts.received += 1
        return True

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
            counts.rejected += 1  # an invalidating reject reaches _receive as an event
            return
        plan = self._rx_plans.get((bus, codec.key))
        if plan is None or not receiver.is_valid(codec.key):
            return
        rm, unpack, targets = plan
        inputs = self.inputs
        for (s, whole), decoded in zip(targets, unpack(msg.data), strict=True):
            value = math.nan if decoded is None else decoded  # None: not on this mux page
            if s.enum is not None:
                value = s.enum.get(value, math.nan)
            if s.observe is not None:
                self.observed[s.observe] = value
            elif value != value:  # NaN: the sender says Init/Error -> treat as invalid
                self._apply_safe_signal(rm, s)
            elif whole:  # a code: a fraction is no value of it -> treat as invalid
                if float(value).is_integer():
                    setattr(inputs, s.input, int(value))  # type: ignore[arg-type]
                else:
                    self._apply_safe_signal(rm, s)
            else:
                setattr(inputs, s.input, value)  # type: ignore[arg-type]

    def _apply_safe(self, bus: str, event: SupervisionEvent) -> None:
        for (b, _), rm in self._rx_maps.items():
            if b == bus and rm.codec.name == event.message:
                self._apply_safe_message(rm)

    def _apply_safe_message(self, rm: ReceiveMessage) -> None:
        if rm.on_invalid != "safe":
            return
        for s in rm.signals:
            self._apply_safe_signal(rm, s)

    def _apply_safe_signal(self, rm: ReceiveMessage, s: ReceiveSignal) -> None:
        if s.input is None:
            return
        if s.safe_quantity is not None:
            value = getattr(self.plant.sensors(), s.safe_quantity)
        elif s.safe_value is not None:
            value = s.safe_value
        else:
            return
        if s.input in _WHOLE_INPUTS:
            value = round(value)  # the map's safe value for a code (a float from the file)
        setattr(self.inputs, s.input, value)

    def _rx_fault(self, bus: str, msg: can.Message, t_ns: int) -> can.Message | None:
        key = frame_key(msg.arbitration_id, msg.is_extended_id)
        faults = self._rx_faults.get((bus, key))
        if not faults:
            if self._delay_queues and self._held_back(bus, msg, rx=True):
                self._delay(t_ns, bus, bytes(msg.data), msg, rx=True)  # behind the delayed
                return None
            return msg
        data = bytearray(msg.data)
        rm = self._rx_maps[(bus, key)]
        for f in faults:
            kind = f.kind
            if kind == "stop" or (kind == "drop" and self._rng.random() < f.probability):
                return None
            crc_byte = rm.codec.crc_byte_index()
            if kind == "bad_crc" and crc_byte is not None and crc_byte < len(data):
                data[crc_byte] ^= 0xA5
            elif kind == "bad_dlc":
                length = _wrong_length(rm.codec, f.length)
                data = bytearray(bytes(data[:length]).ljust(length, b"\0"))
            elif kind == "delay":
                self._delay(t_ns + int(f.delay_ms * 1_000_000), bus, bytes(data), msg, rx=True)
                return None
        if self._delay_queues and self._held_back(bus, msg, rx=True):
            self._delay(t_ns, bus, bytes(data), msg, rx=True)  # behind the ones still delayed
            return None
        return can.Message(
            arbitration_id=msg.arbitration_id,
            data=bytes(data),
            is_extended_id=msg.is_extended_id,
            is_fd=msg.is_fd,
            bitrate_switch=msg.bitrate_switch,
            timestamp=msg.timestamp,
        )

    # ---------------------------------------------------------------- transmit side
    def _transmit(self, t_ns: int) -> None:
        tx = self._tx
        if tx[0].next_ns > t_ns:
            return
        sensors = self.plant.sensors()
        if self._sensor_faults:
            sensors = self._faulted_sensors(sensors, t_ns)
        n = 1
        while n < len(tx) and tx[n].next_ns <= t_ns:  # tx is sorted by next_ns
            n += 1
        for state in tx[:n]:
            self._send_one(state, sensors, t_ns)
        tx.sort(key=_TX_ORDER)

    def _send_one(self, state: _TxState, sensors: Sensors, t_ns: int) -> None:
        codec = state.codec
        cycle = state.cycle_ns
        # the map's signals, then the extra ones at their start value (None) unless set below
        values: list[float | None] = [*state.getter(sensors), *state.extra_values]
        positions = state.positions
        if state.mux_selector is not None:  # one page per cycle, in turn
            values[positions[state.mux_selector]] = state.mux_pages[state.mux_index]
            state.mux_index = (state.mux_index + 1) % len(state.mux_pages)
        counter = state.counter
        corrupt = False
        payload: bytes | None = None
        wrong_length: int | None = None
        drop = False
        delay_ns = 0
        step = 1
        for f in state.faults:
            kind = f.kind
            if kind == "stop":
                drop = True
            elif kind == "drop":
                drop = drop or self._rng.random() < f.probability
            elif kind == "cycle_time":
                cycle = int(f.cycle_ms * 1_000_000)
            elif kind == "override_signal" and f.signal is not None and f.signal in positions:
                values[positions[f.signal]] = f.value
            elif kind == "bad_crc":
                corrupt = True
            elif kind == "freeze_counter":
                step = 0
            elif kind == "skip_counter":
                step = f.step
            elif kind == "freeze_payload" and state.last_payload:
                payload = state.last_payload
            elif kind == "bad_dlc":
                wrong_length = _wrong_length(codec, f.length)
            elif kind == "delay":
                delay_ns = int(f.delay_ms * 1_000_000)
        for i, table in state.enum_positions:  # after overrides: a fault speaks the bench's codes
            values[i] = table.get(cast(float, values[i]), math.nan)  # a map signal: never None
        state.next_ns += cycle
        if state.next_ns <= t_ns:  # a cycle change or a stall: never send bursts to catch up
            state.next_ns = t_ns + cycle
        if payload is None:
            assert state.pack is not None  # bound in __init__
            payload = state.pack(values, counter, corrupt)
            modulo = codec.e2e.counter_modulo if codec.e2e is not None else 16
            state.counter = (counter + step) % modulo
            state.last_payload = payload
        if drop:
            self.counts[state.bus].dropped_by_fault += 1
            return
        if codec.container_header:  # a contained PDU: in a container frame of its own
            payload = codec.container_header + payload
        if wrong_length is not None:
            payload = payload[:wrong_length].ljust(wrong_length, b"\0")
        if delay_ns or (self._delay_queues and self._held_back(state.bus, codec, rx=False)):
            self._delay(t_ns + delay_ns, state.bus, payload, codec, rx=False)
            return
        self._send_payload(
            state.bus,
            codec.frame_id,
            codec.is_extended,
            payload,
            t_ns,
            fd=codec.is_fd,
            brs=codec.brs,
        )

    def _send_payload(
        self,
        bus: str,
        frame_id: int,
        extended: bool,
        payload: bytes,
        t_ns: int,
        *,
        fd: bool,
        brs: bool | None = None,
    ) -> None:
        """Send one frame now (FD frames switch bitrate unless ``brs`` is False)."""
        if bus in self._silenced:
            self.counts[bus].dropped_by_fault += 1
            return
        msg = Frame.data_frame(
            frame_id,
            payload,
            is_extended_id=extended,
            is_fd=fd,
            bitrate_switch=fd and brs is not False,
            timestamp=t_ns / _NS,
        )
        try:
            self.buses[bus].send(msg)
        except can.CanError as exc:
            # A real channel can refuse a frame (bus-off, full queue): count it, keep the bench up.
            self.counts[bus].dropped_by_fault += 1
            self.event_log.add(
                SupervisionEvent(
                    time_ns=t_ns,
                    bus=bus,
                    message=f"0x{frame_id:X}",
                    valid=False,
                    reason=f"{SEND_FAILED}: {exc}",
                )
            )
            return
        counts = self.counts[bus]
        counts.sent += 1
        echoes = self._echoes.get(bus)
        if echoes is not None:
            echoes.append((frame_id, payload))
        if self.recorder is not None:
            self.recorder.log(msg, bus, False, t_ns)
            counts.logged += 1

    @staticmethod
    def _delay_key(source: object) -> int:
        if isinstance(source, can.Message):
            frame_id, extended, fd = source.arbitration_id, source.is_extended_id, source.is_fd
        else:
            assert isinstance(source, MessageCodec)
            frame_id, extended, fd = source.frame_id, source.is_extended, source.is_fd
        return frame_id | (extended << 31) | (fd << 32)

    def _held_back(self, bus: str, source: object, *, rx: bool) -> bool:
        """Whether frames of this message are still held by a delay (a fresh one waits)."""
        return (bus, self._delay_key(source), rx) in self._delay_queues

    def _delay(self, due_ns: int, bus: str, payload: bytes, source: object, *, rx: bool) -> None:
        """Hold a frame until ``due_ns``, and never ahead of a frame of the same message held
        before it: when a delay ends (or shrinks), the fresh frames queue behind the delayed
        ones and leave with the last of them, in order, rather than overtake them."""
        key = self._delay_key(source)
        queue = self._delay_queues.get((bus, key, rx))
        if queue is None:
            self._delay_queues[(bus, key, rx)] = [1, due_ns]
        else:
            queue[0] += 1
            due_ns = queue[1] = max(due_ns, queue[1])
        self._delay_seq += 1
        heapq.heappush(self._delayed, (due_ns, self._delay_seq, bus, payload, key, rx))

    def _send_delayed(self, t_ns: int) -> None:
        while self._delayed and self._delayed[0][0] <= t_ns:
            _, _, bus, payload, key, rx = heapq.heappop(self._delayed)
            queue = self._delay_queues[(bus, key, rx)]
            queue[0] -= 1
            if not queue[0]:
                del self._delay_queues[(bus, key, rx)]
            frame_id, extended, fd = key & 0x1FFFFFFF, bool((key >> 31) & 1), bool(key >> 32)
            if rx:
                msg = can.Message(
                    arbitration_id=frame_id, data=payload, is_extended_id=extended, is_fd=fd
                )
                self._accept(bus, self.receivers[bus], self.counts[bus], msg, t_ns)
            else:
                self._send_payload(bus, frame_id, extended, payload, t_ns, fd=fd)

    def _flood(self, t_ns: int) -> None:
        for bus, faults in self._bus_faults.items():
            for f in faults:
                if f.kind != "flood" or f.rate_hz <= 0:
                    continue
                key = id(f)
                period = int(_NS / f.rate_hz)
                nxt = self._flood_next.setdefault(key, t_ns)
                while nxt <= t_ns:
                    self._send_payload(
                        bus, f.frame_id, f.frame_id > 0x7FF, bytes(8), t_ns, fd=False
                    )
                    nxt += period
                self._flood_next[key] = nxt

    # ---------------------------------------------------------------- faults
    def _apply_fault_instant(self, t_ns: int) -> None:
        """Re-evaluate which faults are active; called only at fault start/end instants."""
        active = self._timeline.active(t_ns)
        for state in self._tx:
            state.faults = [
                f
                for f in active
                if isinstance(f, CanFault) and f.bus == state.bus and f.message == state.codec.name
            ]
        self._rx_faults = {}
        for (bus, frame_id), rm in self._rx_maps.items():
            fl = [
                f
                for f in active
                if isinstance(f, CanFault) and f.bus == bus and f.message == rm.codec.name
            ]
            if fl:
                self._rx_faults[(bus, frame_id)] = fl
        self._bus_faults = {}
        for f in active:
            if isinstance(f, CanFault) and f.message is None:
                self._bus_faults.setdefault(f.bus, []).append(f)
        self._silenced = frozenset(
            bus for bus, fl in self._bus_faults.items() if any(f.kind == "silence" for f in fl)
        )
        previous = {f.quantity for f in self._sensor_faults if f.kind == "stuck"}
        self._sensor_faults = [f for f in active if isinstance(f, SensorFault)]
        now_stuck = {f.quantity for f in self._sensor_faults if f.kind == "stuck"}
        for q in now_stuck - previous:
            self._stuck_values[q] = getattr(self.plant.sensors(), q)
        for q in previous - now_stuck:
            self._stuck_values.pop(q, None)
        self._apply_actuator_faults(active)
        later = [i for i in self._timeline.instants if i > t_ns]
        self._next_fault_instant = later[0] if later else 1 << 62

    def _apply_actuator_faults(self, active: Iterable[Fault]) -> None:
        pf = self.plant.faults
        pf.clutch1_stuck = pf.clutch2_stuck = False
        pf.clutch1_capacity_factor = pf.clutch2_capacity_factor = 1.0
        pf.line_pressure_factor = 1.0
        pf.clutch1_heat_w = pf.clutch2_heat_w = 0.0
        rails: set[int] = set()
        for f in active:
            if not isinstance(f, ActuatorFault):
                continue
            if f.kind == "clutch_stuck":
                setattr(pf, f"clutch{f.clutch}_stuck", True)
            elif f.kind == "clutch_weak":
                setattr(pf, f"clutch{f.clutch}_capacity_factor", f.factor)
            elif f.kind == "line_pressure_loss":
                pf.line_pressure_factor = f.factor
            elif f.kind == "clutch_overheat":
                setattr(pf, f"clutch{f.clutch}_heat_w", f.heat_w)
            elif f.kind == "sync_fail":
                rails.add(f.rail)
        pf.sync_fail_rails = frozenset(rails)

    def _faulted_sensors(self, sensors: Sensors, t_ns: int) -> Sensors:
        faulted = Sensors(**{k: getattr(sensors, k) for k in Sensors.__dataclass_fields__})
        for f in self._sensor_faults:
            q = f.quantity
            if f.kind == "stuck":
                setattr(faulted, q, self._stuck_values.get(q, getattr(sensors, q)))
            elif f.kind == "offset":
                setattr(faulted, q, getattr(faulted, q) + f.offset)
            elif f.kind == "noise":
                setattr(faulted, q, getattr(faulted, q) + self._rng.gauss(0.0, f.sigma))
            elif f.kind == "dropout":
                setattr(faulted, q, math.nan)
        return faulted


def _take_echo(pending: deque[tuple[int, bytes]], msg: can.Message) -> bool:
    """True when ``msg`` is the bench's own frame handed back (and no longer pending).

    A channel echoes in send order, so the oldest pending frame is the one expected; one a few
    places later means the ones before it were lost (a full socket buffer)."""
    if not pending:
        return False
    key = (msg.arbitration_id, bytes(msg.data))
    if pending[0] == key:
        pending.popleft()
        return True
    for i in range(1, min(len(pending), _ECHO_LOOKAHEAD)):
        if pending[i] == key:
            for _ in range(i + 1):
                pending.popleft()
            return True
    return False


def _mux_pages(codec: MessageCodec, mapped: set[str]) -> tuple[str | None, tuple[int, ...]]:
    """The multiplexer signal of a multiplexed message and the pages that carry mapped signals
    (``(None, ())`` for a plain message)."""
    message = codec.cantools_message
    if not message.is_multiplexed():
        return None, ()
    selector = next(s.name for s in message.signals if s.is_multiplexer)
    pages = sorted(
        {page for s in message.signals if s.name in mapped for page in (s.multiplexer_ids or ())}
    )
    if not pages:
        pages = sorted({p for s in message.signals for p in (s.multiplexer_ids or ())})
    return selector, tuple(pages)


def _wrong_length(codec: MessageCodec, length: int | None) -> int:
    """The payload length a ``bad_dlc`` fault sends: ``length`` when given, else one byte short
    (an FD frame: the next shorter length a DLC gives)."""
    if length is not None:
        return length
    if codec.is_fd and codec.frame_length > 8:
        shorter = [n for n in FD_LENGTHS if n < codec.frame_length]
        return shorter[-1]
    return max(codec.length - 1, 0)
