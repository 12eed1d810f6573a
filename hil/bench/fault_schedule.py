"""The run's faults, in the signal map's names, checked against the bench, and when they change.

The bench re-evaluates which faults are active only at the instants one starts or ends
(:attr:`FaultSchedule.next_instant`), and hands each collaborator the ones it acts on.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence

from hil.errors import ConfigError
from hil.faults import CanFault, Fault, FaultTimeline, SensorFault
from hil.signal_map import SignalMap
from plant.interface import Sensors

__all__ = ["FaultSchedule"]

_NEVER = 1 << 62


class FaultSchedule:
    """The faults of one run on one bench."""

    def __init__(self, faults: Iterable[Fault], signal_map: SignalMap) -> None:
        self._map = signal_map
        self.timeline = FaultTimeline(tuple(self._resolve(f) for f in faults))
        self.faults: tuple[Fault, ...] = self.timeline.faults
        self.next_instant = 0
        """The next bench time at which a fault starts or ends."""

    def _resolve(self, f: Fault) -> Fault:
        """A CAN fault naming the library's message and signal names, in this map's names."""
        if not isinstance(f, CanFault) or f.message is None:
            return f
        message = self._map.resolve_message(f.bus, f.message)
        signal = f.signal
        if signal is not None:
            signal = self._map.resolve_signal(f.bus, message, signal)
        if (message, signal) == (f.message, f.signal):
            return f
        return dataclasses.replace(f, message=message, signal=signal)

    def validate(
        self,
        buses: Iterable[str],
        messages: Iterable[tuple[str, str]],
    ) -> None:
        """Refuse a fault on a bus the bench has not, on a message it neither sends nor
        receives (``messages``: (bus, name) pairs), or on a quantity no sensor has."""
        buses = set(buses)
        messages = set(messages)
        sensor_names = set(Sensors.__dataclass_fields__)
        for f in self.faults:
            if isinstance(f, CanFault):
                if f.bus not in buses:
                    raise ConfigError(f"fault {f.label or f.kind}: no bus named {f.bus!r}")
                if f.message is not None and (f.bus, f.message) not in messages:
                    raise ConfigError(
                        f"fault {f.label or f.kind}: bus {f.bus!r} has no message {f.message!r} "
                        "that the bench sends or receives"
                    )
            elif isinstance(f, SensorFault) and f.quantity not in sensor_names:
                raise ConfigError(
                    f"fault {f.label or f.kind}: {f.quantity!r} is not a sensor quantity"
                )

    def flood_ids(self, bus: str) -> frozenset[int]:
        """The frame ids the run's floods send on ``bus`` (the bench's own)."""
        return frozenset(
            f.frame_id
            for f in self.faults
            if isinstance(f, CanFault) and f.kind == "flood" and f.bus == bus
        )

    def active_at(self, t_ns: int) -> Sequence[Fault]:
        """The faults active at ``t_ns`` (an instant of change); moves :attr:`next_instant`."""
        later = [i for i in self.timeline.instants if i > t_ns]
        self.next_instant = later[0] if later else _NEVER
        return self.timeline.active(t_ns)
