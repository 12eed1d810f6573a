"""The names a scenario's conditions may read, and live getters for them on a bench.

Bare names resolve in this order: the plant's :class:`~plant.interface.Truth` fields (``gear``,
``clutch1_locked``, ``vehicle_accel_mps2`` ...), the derived ``speed_kmh``, the values the signal
map *observes* from the TCU (``tcu_gear_target``, ``tcu_limp_home``, ``tcu_active_dtc`` ...;
NaN until the first valid frame, and NaN compares false), then the plant's
:class:`~plant.interface.PlantInputs` (``pedal_pct``, ``clutch1_pressure_cmd_bar`` ...).
``truth.X``, ``sensors.X`` (the quantised sensor readings, before any sensor fault the bench
puts on the bus) and ``inputs.X`` name one source explicitly; ``valid.MESSAGE`` is 1 while the
bench's supervision holds a received message valid (its name in the signal map, e.g.
``valid.TCU_CLUTCH_CMD``), 0 while it is timed out or corrupt, so a check can say which of the
TCU's messages went missing.  Enumerations keep their bus
codes: TCU gear 7 is reverse, Truth gear -1 is reverse.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

from plant.interface import PlantInputs, Sensors, Truth, field_names

from .expressions import Getter

__all__ = ["DERIVED", "RowReader", "SignalNames"]

DERIVED: dict[str, str] = {
    "speed_kmh": "vehicle speed in km/h (Truth.vehicle_speed_mps x 3.6)",
}
_TRUTH = frozenset(field_names(Truth))
_SENSORS = frozenset(field_names(Sensors))
_INPUTS = frozenset(field_names(PlantInputs))


class SignalNames:
    """The namespace of one configuration (its signal map decides the observed names)."""

    def __init__(self, observed: Iterable[str], received: Iterable[str] = ()) -> None:
        self.observed = frozenset(observed)
        self.received = frozenset(received)
        """Names of the messages the bench receives (for ``valid.MESSAGE``)."""

    def known(self, name: str) -> bool:
        source, _ = self.resolve(name)
        return source != ""

    def resolve(self, name: str) -> tuple[str, str]:
        """``(source, field)`` for ``name``; source "" when unknown."""
        qualifier, dot, field = name.partition(".")
        if dot:
            table = {
                "truth": _TRUTH,
                "sensors": _SENSORS,
                "inputs": _INPUTS,
                "valid": self.received,
            }.get(qualifier)
            return (qualifier, field) if table is not None and field in table else ("", name)
        if name in _TRUTH:
            return "truth", name
        if name in DERIVED:
            return "derived", name
        if name in self.observed:
            return "observed", name
        if name in _INPUTS:
            return "inputs", name
        return "", name

    def getters(self, bench: Any, names: Iterable[str]) -> dict[str, Getter]:
        """Zero-argument getters reading ``names`` live from ``bench`` (a
        :class:`~hil.bench.Bench`)."""
        out: dict[str, Getter] = {}
        for name in names:
            source, field = self.resolve(name)
            out[name] = _getter(bench, source, field)
        return out

    def row_reader(self, bench: Any, names: Sequence[str]) -> RowReader:
        """One reader of all of ``names`` live from ``bench``, giving their values in that
        order (what :meth:`getters` gives one by one, at a fraction of the cost per row)."""
        parts: list[Callable[[], tuple[Any, ...]]] = []
        run: list[str] = []  # fields of one holder, next to each other in ``names``
        run_source = ""
        for name in names:
            source, field = self.resolve(name)
            if run and source != run_source:
                parts.append(_run_reader(bench, run_source, run))
                run = []
            if source in _HOLDERS:
                run_source = source
                run.append(field)
            else:
                parts.append(_one_reader(_getter(bench, source, field)))
        if run:
            parts.append(_run_reader(bench, run_source, run))
        return RowReader(tuple(parts))


_HOLDERS = frozenset({"truth", "sensors", "inputs", "observed"})
"""The sources whose fields live on one object (read many at once by :class:`RowReader`)."""


@dataclass(frozen=True)
class RowReader:
    """Reads a row of signals in parts, each a tuple: a run of neighbouring fields of one
    object (Truth, the sensors, the inputs, the observed values) with one C call of an
    attribute or item getter, a computed signal (``speed_kmh``, ``valid.MESSAGE``) alone."""

    parts: tuple[Callable[[], tuple[Any, ...]], ...]

    def __call__(self) -> list[Any]:
        row: list[Any] = []
        for part in self.parts:
            row.extend(part())
        return row


def _run_reader(bench: Any, source: str, fields: Sequence[str]) -> Callable[[], tuple[Any, ...]]:
    """Reads ``fields`` of ``source``'s object at once, always as a tuple (a getter of one
    name gives the value itself)."""
    holder = _holder(bench, source)
    make = operator.itemgetter if source == "observed" else operator.attrgetter
    read = make(*fields)
    if len(fields) == 1:
        return lambda: (read(holder()),)
    return lambda: read(holder())


def _one_reader(get: Getter) -> Callable[[], tuple[Any, ...]]:
    return lambda: (get(),)


def _holder(bench: Any, source: str) -> Callable[[], Any]:
    """The object holding ``source``'s fields now (the sensors are computed once a step)."""
    plant = bench.plant
    if source == "truth":
        return partial(getattr, plant, "truth")
    if source == "sensors":
        sensors: Callable[[], Any] = plant.sensors
        return sensors
    if source == "inputs":
        return partial(getattr, bench, "inputs")
    observed: Mapping[str, float] = bench.observed
    return lambda: observed


def _getter(bench: Any, source: str, field: str) -> Getter:
    plant = bench.plant
    if source == "truth":
        return partial(operator.attrgetter(f"truth.{field}"), plant)
    if source == "inputs":
        return partial(operator.attrgetter(f"inputs.{field}"), bench)
    if source == "sensors":
        read = operator.attrgetter(field)
        sensors: Callable[[], Any] = plant.sensors
        return lambda: read(sensors())
    if source == "observed":
        observed: Mapping[str, float] = bench.observed
        return partial(observed.__getitem__, field)
    if source == "valid":
        for bus, bus_map in bench.map.buses.items():
            for rm in bus_map.receive:
                if rm.codec.name == field or field in rm.aliases:
                    is_valid = bench.receivers[bus].is_valid
                    frame_id = rm.codec.key
                    return lambda: 1.0 if is_valid(frame_id) else 0.0
        raise KeyError(f"the bench receives no message {field!r}")
    if source == "derived" and field == "speed_kmh":
        speed = operator.attrgetter("truth.vehicle_speed_mps")
        return lambda: speed(plant) * 3.6
    raise KeyError(f"unknown signal {field!r}")
