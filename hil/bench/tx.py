"""The transmit path: each periodic message of the map encoded (counter, CRC) from the plant's
sensors when it is due, with its CAN faults, and handed to the sender.

What a frame needs is looked up once per message (:class:`TxState`: the sensor getter, the
generated packer, the positions of the signals a fault may override), so a due message costs
one getter call, one pack and one send.
"""

from __future__ import annotations

import math
import operator
import random
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import cast

from hil.bench.can_faults import tx_effects
from hil.bench.config import BenchConfig
from hil.bench.sender import ChannelCounts
from hil.bench.timing_faults import DelayLine
from hil.can.codec import MessageCodec
from hil.can.codegen import Packer
from hil.errors import ConfigError, MapError
from hil.faults import CanFault, Fault
from hil.signal_map import SendMessage, SignalMap
from plant.interface import Sensors

__all__ = ["Transmitter", "TxState"]

Send = Callable[..., None]
""":meth:`hil.bench.sender.FrameSender.send`."""


@dataclass
class TxState:
    """Per transmitted message: its counter, schedule and last payload (for faults)."""

    send: SendMessage
    bus: str
    codec: MessageCodec
    getter: Callable[[Sensors], tuple[float, ...]]
    names: tuple[str, ...]
    cycle_ns: int
    next_ns: int
    counter: int = 0
    counter_modulo: int = 16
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


class Transmitter:
    """The periodic messages of every bus, sent when due (:meth:`transmit`, once per step)."""

    def __init__(
        self,
        signal_map: SignalMap,
        config: BenchConfig,
        send: Send,
        counts: Mapping[str, ChannelCounts],
        delays: DelayLine,
        rng: random.Random,
        sensors: Callable[[], Sensors],
    ) -> None:
        self._map = signal_map
        self._send = send
        self._counts = counts
        self._delays = delays
        self._delay_queues = delays.queues
        self._rng = rng
        self._sensors = sensors
        self.faulted_sensors: Callable[[Sensors, int], Sensors] | None = None
        """What the active sensor faults make of the sensors (None: none active)."""
        self.states: list[TxState] = [
            self._make_state(name, sm, config.step_ns)
            for name, bus_map in signal_map.buses.items()
            for sm in bus_map.send
        ]
        if config.tx_phase == "spread":
            by_cycle = sorted(self.states, key=lambda s: (s.cycle_ns, s.bus, s.codec.frame_id))
            for i, state in enumerate(by_cycle):
                state.next_ns = config.step_ns + (i * config.step_ns) % state.cycle_ns
        elif config.tx_phase != "aligned":
            raise ConfigError(f"tx_phase {config.tx_phase!r}: expected 'aligned' or 'spread'")
        self.states.sort(key=_TX_ORDER)

    def _make_state(self, bus: str, sm: SendMessage, step_ns: int) -> TxState:
        codec = sm.codec
        cycle_ms = codec.cycle_time_ms
        if not cycle_ms:
            raise MapError(
                f"{self._map.path}: buses.{bus}.send.{codec.name}: the DBC gives no cycle time "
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
        selector, pages = _mux_pages(codec, {s for s, _ in sm.signals})
        return TxState(
            send=sm,
            bus=bus,
            codec=codec,
            getter=getter,
            names=tuple(s for s, _ in sm.signals),
            cycle_ns=round(cycle_ms * 1_000_000),
            next_ns=step_ns,  # first frames with the first step, then every cycle
            counter_modulo=codec.e2e.counter_modulo if codec.e2e is not None else 16,
            mux_selector=selector,
            mux_pages=pages,
            enums=sm.enums,
        )

    def bind(self, faults: Sequence[Fault]) -> None:
        """Bind each message's packer for the run's faults (once, before the first step)."""
        for state in self.states:
            state.bind(faults)

    def set_faults(self, active: Sequence[Fault]) -> None:
        """The faults now active (those on a transmitted message act)."""
        for state in self.states:
            state.faults = [
                f
                for f in active
                if isinstance(f, CanFault) and f.bus == state.bus and f.message == state.codec.name
            ]

    def own_ids(self, bus: str) -> frozenset[int]:
        """The frame ids the bench sends on ``bus``."""
        return frozenset(s.codec.frame_id for s in self.states if s.bus == bus)

    def transmit(self, t_ns: int) -> None:
        """Send every message due by ``t_ns`` (in id order), from the sensors now."""
        tx = self.states
        if tx[0].next_ns > t_ns:
            return
        sensors = self._sensors()
        if self.faulted_sensors is not None:
            sensors = self.faulted_sensors(sensors, t_ns)
        n = 1
        while n < len(tx) and tx[n].next_ns <= t_ns:  # tx is sorted by next_ns
            n += 1
        send_one = self._send_one
        for state in tx[:n]:
            send_one(state, sensors, t_ns)
        tx.sort(key=_TX_ORDER)

    def _send_one(self, state: TxState, sensors: Sensors, t_ns: int) -> None:
        codec = state.codec
        # the map's signals, then the extra ones at their start value (None) unless set below
        values: list[float | None] = [*state.getter(sensors), *state.extra_values]
        if state.mux_selector is not None:  # one page per cycle, in turn
            values[state.positions[state.mux_selector]] = state.mux_pages[state.mux_index]
            state.mux_index = (state.mux_index + 1) % len(state.mux_pages)
        fx = None
        cycle = state.cycle_ns
        if state.faults:
            fx = tx_effects(state.faults, codec, cycle, values, state.positions, self._rng)
            cycle = fx.cycle_ns
        for i, table in state.enum_positions:  # after overrides: a fault speaks the bench's codes
            values[i] = table.get(cast(float, values[i]), math.nan)  # a map signal: never None
        state.next_ns += cycle
        if state.next_ns <= t_ns:  # a cycle change or a stall: never send bursts to catch up
            state.next_ns = t_ns + cycle
        if fx is None or not (fx.frozen and state.last_payload):
            assert state.pack is not None  # bound before the first step
            counter = state.counter
            if fx is None:
                payload = state.pack(values, counter, False)
                state.counter = (counter + 1) % state.counter_modulo
            else:
                payload = state.pack(values, counter, fx.corrupt)
                state.counter = (counter + fx.counter_step) % state.counter_modulo
            state.last_payload = payload
        else:
            payload = state.last_payload
        if fx is not None and fx.drop:
            self._counts[state.bus].dropped_by_fault += 1
            return
        if codec.container_header:  # a contained PDU: in a container frame of its own
            payload = codec.container_header + payload
        delay_ns = 0
        if fx is not None:
            if fx.wrong_length is not None:
                payload = payload[: fx.wrong_length].ljust(fx.wrong_length, b"\0")
            delay_ns = fx.delay_ns
        if delay_ns or (self._delay_queues and self._delays.held_back(state.bus, codec, rx=False)):
            self._delays.hold_sent(t_ns + delay_ns, state.bus, codec, payload)
            return
        self._send_frame(state, payload, t_ns)

    def send_now(self, quantity: str, value: float, t_ns: int) -> bool:
        """Send the message that carries sensor ``quantity`` at once, with ``value`` in its
        place; False if none carries it."""
        sensors = self._sensors()
        for state in self.states:
            signals = [s for s, q in state.send.signals if q == quantity]
            if not signals:
                continue
            values = dict(zip(state.names, state.getter(sensors), strict=True))
            for signal in signals:
                values[signal] = value
            codec = state.codec
            payload = codec.container_header + codec.encode(values, state.counter)
            state.counter = (state.counter + 1) % state.counter_modulo
            self._send_frame(state, payload, t_ns)
            return True
        return False

    def _send_frame(self, state: TxState, payload: bytes, t_ns: int) -> None:
        """``payload`` out as ``state``'s message: its id, id kind, FD and BRS flags."""
        codec = state.codec
        self._send(
            state.bus,
            codec.frame_id,
            codec.is_extended,
            payload,
            t_ns,
            fd=codec.is_fd,
            brs=codec.brs,
        )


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
