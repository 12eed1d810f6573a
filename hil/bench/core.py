"""The bench: the plant, its buses and the collaborators that bind them, stepped on a clock.

:class:`Bench` builds the parts and wires them (see :mod:`hil.bench`); its step calls each in
the order of DESIGN.md's data flow through bound methods looked up once, so the split into
collaborators costs the hot path no indirection.
"""

from __future__ import annotations

import contextlib
import math
import random
from collections.abc import Callable, Sequence
from typing import Any, cast

import can

from hil.bench.actuator_faults import apply_actuator_faults
from hil.bench.can_faults import RxFaults, bus_wide
from hil.bench.config import NS, BenchConfig
from hil.bench.echoes import pending_echoes
from hil.bench.fault_schedule import FaultSchedule
from hil.bench.nodes import EveryStep, Node, Observer, ScheduledNode, StepObserver
from hil.bench.rx import Receiver, receive_maps
from hil.bench.safe import SafeStates
from hil.bench.sender import ChannelCounts, FrameSender
from hil.bench.sensor_faults import SensorFaults
from hil.bench.timing_faults import DelayLine, Flooder
from hil.bench.tx import Transmitter
from hil.can.channels import BusSpec, check_distinct_channels, default_bus_specs, open_bus
from hil.can.event_log import EventLog
from hil.can.supervision import BusReceiver, SupervisionEvent
from hil.clock import Clock, TimingStats
from hil.errors import ConfigError, MapError
from hil.faults import Fault
from hil.recorder import CanRecorder
from hil.recorder_mf4 import Mf4Recorder
from hil.signal_map import SignalMap, load_signal_map
from hil.uds.addressing import UdsAddressing
from plant import Plant, PlantConfigError, load_vehicle
from plant.interface import PlantInputs, Sensors

__all__ = ["Bench"]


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
        # another plant with the same interface (a plant FMU: hil.fmi), or the built-in one
        self.plant = plant if plant is not None else _builtin_plant(config)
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
        """One stream for every random fault (drops, noise), in step order: reruns agree."""
        self._nodes: list[ScheduledNode] = []
        """Nodes with a ``next_poll_ns`` (the others wrapped in :class:`EveryStep`)."""
        self._observers: list[Observer] = []
        self.now_ns = 0
        self.steps = 0
        self._tx_at_tick = config.tx_at_tick
        self.bus_specs: dict[str, BusSpec] = _bus_specs(config, self.map)
        check_distinct_channels(self.bus_specs.values())
        self.buses: dict[str, can.BusABC] = {}
        try:
            for name, bus_map in self.map.buses.items():
                db = bus_map.db
                self.buses[name] = open_bus(
                    self.bus_specs[name],
                    bitrate=db.bitrate,
                    fd=db.is_fd,
                    data_bitrate=db.data_bitrate,
                )
            self._build(faults)
        except BaseException:
            self.close()  # the buses open by now: never leave them behind
            raise

    def _build(self, faults: Sequence[Fault]) -> None:
        """Build the collaborators on the open buses and wire them."""
        echoes = pending_echoes(self.bus_specs)
        sender = FrameSender(self.buses, self.counts, self.event_log, self.recorder, echoes)
        delays = DelayLine(sender.send)
        flooder = Flooder(sender.send)
        sensors = self.plant.sensors
        tx = Transmitter(
            self.map, self.config, sender.send, self.counts, delays, self._rng, sensors
        )
        rx_maps = receive_maps(self.map)
        schedule = FaultSchedule(faults, self.map)
        schedule.validate(
            self.buses,
            {(s.bus, s.codec.name) for s in tx.states}
            | {(bus, rm.codec.name) for (bus, _), rm in rx_maps.items()},
        )
        tx.bind(schedule.faults)
        safe = SafeStates(rx_maps, self.inputs, sensors)
        rx_faults = RxFaults(rx_maps, delays, self._rng)
        rx = Receiver(
            self.map,
            self.config,
            self.buses,
            self.counts,
            own_ids={name: tx.own_ids(name) | schedule.flood_ids(name) for name in self.buses},
            echoes=echoes,
            faults=rx_faults,
            delays=delays,
            safe=safe,
            inputs=self.inputs,
            observed=self.observed,
            event_log=self.event_log,
            recorder=self.recorder,
        )
        delays.deliver = rx.deliver
        self.receivers: dict[str, BusReceiver] = rx.receivers
        # Diagnostics (UDS) frames are not DBC messages: the response id is handed to the
        # tester (when one is attached), the request ids are the bench's own.
        self.diagnostics: UdsAddressing | None = self.map.diagnostics
        if self.diagnostics is not None and self.diagnostics.bus in self.buses:
            rx.set_diagnostics(self.diagnostics, None)
        self._sender, self._tx, self._rx, self._schedule = sender, tx, rx, schedule
        self._flooder, self._rx_faults = flooder, rx_faults
        self._sensor_faults = SensorFaults(self._rng)
        self._next_fault_instant = 0
        self._apply_fault_instant(0)
        # the step's calls, bound once (the hot path: no lookup through the collaborators)
        self._transmit = tx.transmit
        self._receive = rx.receive
        self._floods = flooder.floods
        self._flood = flooder.flood
        self._delayed = delays.heap
        self._release_delayed = delays.release

    def _apply_fault_instant(self, t_ns: int) -> None:
        """Hand each collaborator the faults now active; called only at fault start/end."""
        active = self._schedule.active_at(t_ns)
        self._tx.set_faults(active)
        self._rx_faults.set_active(active)
        bus_faults = bus_wide(active)
        self._sender.silenced = self._rx.silenced = frozenset(
            bus for bus, fl in bus_faults.items() if any(f.kind == "silence" for f in fl)
        )
        self._flooder.set_active(bus_faults)
        sensor_faults = self._sensor_faults
        sensor_faults.set_active(active, self.plant.sensors)
        self._tx.faulted_sensors = sensor_faults.apply if sensor_faults.active else None
        apply_actuator_faults(self.plant.faults, active)
        self._next_fault_instant = self._schedule.next_instant

    # ---------------------------------------------------------------- public API
    def add_node(self, node: Node) -> None:
        """Run ``node.poll(now_ns)`` after every bench step (an in-process TCU), or only from
        its ``next_poll_ns`` on when it has one (see :class:`~hil.bench.nodes.Node`)."""
        scheduled = hasattr(node, "next_poll_ns")
        self._nodes.append(cast(ScheduledNode, node) if scheduled else EveryStep(node))

    def add_observer(self, every_ns: int, fn: StepObserver) -> None:
        """Call ``fn(bench, now_ns)`` every ``every_ns`` of bench time, after the step."""
        self._observers.append(Observer(every_ns, fn))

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
        self._rx.set_diagnostics(d, sink)

    def send_frame(self, bus: str, msg: can.Message) -> None:
        """Send one frame that is no DBC message (a UDS request) now: counted, logged, and
        subject to a silenced channel like any other."""
        self._sender.send(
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
        return self._tx.send_now(quantity, value, self.now_ns)

    @property
    def sensors(self) -> Sensors:
        return cast(Sensors, self.plant.sensors())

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
        if self._floods:  # a flood keeps its own rate, whether or not a message is due
            self._flood(t_ns)
        if self._delayed:
            self._release_delayed(t_ns)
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
        self.buses.clear()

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


def _builtin_plant(config: BenchConfig) -> Plant:
    try:
        return Plant(load_vehicle(config.vehicle), dt_s=config.step_ns / NS)
    except PlantConfigError as exc:
        raise ConfigError(str(exc)) from None


def _bus_specs(config: BenchConfig, signal_map: SignalMap) -> dict[str, BusSpec]:
    """Each bus of the map's spec: the config's, else the default one, else a private virtual
    channel of this run."""
    specs = dict(config.buses) if config.buses is not None else {}
    unknown = set(specs) - set(signal_map.buses)
    if unknown:
        raise MapError(
            f"{signal_map.path}: no bus named {sorted(unknown)[0]!r} in the signal map "
            f"(it has {sorted(signal_map.buses)})"
        )
    defaults = default_bus_specs(config.run_tag)
    return {
        name: specs.get(name)
        or defaults.get(name)
        or BusSpec(name=name, interface="virtual", channel=f"{config.run_tag}-{name}")
        for name in signal_map.buses
    }
