"""Sensor faults: what the bench's transmitted sensor values become while a fault is active.

The plant's own sensors stay true (the metrics read them); only the copy the transmit path
encodes is faulted, so a fault shows on the bus and nowhere else.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Iterable

from hil.faults import Fault, SensorFault
from plant.interface import Sensors

__all__ = ["SensorFaults"]

_FIELDS = tuple(Sensors.__dataclass_fields__)


class SensorFaults:
    """The active sensor faults and the values the ``stuck`` ones hold."""

    def __init__(self, rng: random.Random) -> None:
        self._rng = rng
        self.active: list[SensorFault] = []
        self._stuck_values: dict[str, float] = {}

    def set_active(self, active: Iterable[Fault], sensors: Callable[[], Sensors]) -> None:
        """The faults now active; a quantity newly stuck holds the value ``sensors()`` has now."""
        previous = {f.quantity for f in self.active if f.kind == "stuck"}
        self.active = [f for f in active if isinstance(f, SensorFault)]
        now_stuck = {f.quantity for f in self.active if f.kind == "stuck"}
        for q in now_stuck - previous:
            self._stuck_values[q] = getattr(sensors(), q)
        for q in previous - now_stuck:
            self._stuck_values.pop(q, None)

    def apply(self, sensors: Sensors, t_ns: int) -> Sensors:
        """A copy of ``sensors`` with the active faults applied."""
        faulted = Sensors(**{k: getattr(sensors, k) for k in _FIELDS})
        for f in self.active:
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
