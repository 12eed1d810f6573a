"""Safe states: what a plant input becomes when the frame or signal that carries it is invalid.

A message whose map entry says ``on_invalid: safe`` puts every input it carries to its safe
value (a constant of the map, or a sensor quantity of the plant's) when supervision declares
the message invalid; a single signal that says Init/Error (NaN), or a code that is no whole
number, does the same for its input alone.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from hil.bench.config import WHOLE_INPUTS
from hil.can.supervision import SupervisionEvent
from hil.signal_map import ReceiveMessage, ReceiveSignal
from plant.interface import PlantInputs, Sensors

__all__ = ["SafeStates"]


class SafeStates:
    """Writes safe values into the plant's inputs."""

    def __init__(
        self,
        rx_maps: Mapping[tuple[str, int], ReceiveMessage],
        inputs: PlantInputs,
        sensors: Callable[[], Sensors],
    ) -> None:
        self._inputs = inputs
        self._sensors = sensors
        self._by_name: dict[tuple[str, str], list[ReceiveMessage]] = {}
        """(bus, message name) -> its map entries (what an event names)."""
        for (bus, _), rm in rx_maps.items():
            self._by_name.setdefault((bus, rm.codec.name), []).append(rm)

    def on_invalid(self, bus: str, event: SupervisionEvent) -> None:
        """Supervision declared ``event.message`` on ``bus`` invalid."""
        for rm in self._by_name.get((bus, event.message), ()):
            self.apply_message(rm)

    def apply_message(self, rm: ReceiveMessage) -> None:
        if rm.on_invalid != "safe":
            return
        for s in rm.signals:
            self.apply_signal(rm, s)

    def apply_signal(self, rm: ReceiveMessage, s: ReceiveSignal) -> None:
        """Set the plant input ``s`` drives to its safe value (a number, or a sensor quantity
        read now: a fork's target becomes its present position); observed signals are left."""
        if s.input is None:
            return
        if s.safe_quantity is not None:
            value = getattr(self._sensors(), s.safe_quantity)
        elif s.safe_value is not None:
            value = s.safe_value
        else:
            return
        if s.input in WHOLE_INPUTS:
            value = round(value)  # the map's safe value for a code (a float from the file)
        setattr(self._inputs, s.input, value)
