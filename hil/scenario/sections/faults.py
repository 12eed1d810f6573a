"""``faults:``: what the bench does to the CAN traffic, the sensors and the actuators, and
when; each fault's message, signal and quantity checked against the signal map and plant."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hil.faults import (
    ACTUATOR_FAULT_KINDS,
    CAN_FAULT_KINDS,
    SENSOR_FAULT_KINDS,
    ActuatorFault,
    CanFault,
    Fault,
    SensorFault,
    Window,
)
from hil.signal_map import SignalMap
from plant.interface import RAIL_GEARS, Sensors, field_names

from ..source import Node, require
from .context import FaultRef, Section, to_ns

__all__ = [
    "ACTUATOR_PARAMS",
    "CAN_PARAMS",
    "FAULT_COMMON",
    "RX_KINDS",
    "SENSOR_PARAMS",
    "read_faults",
]

# Fault parameters per kind (besides the common start_s, duration_s, label).
CAN_PARAMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # kind: (required, optional)
    "drop": (("message",), ("bus", "probability")),
    "stop": (("message",), ("bus",)),
    "delay": (("message", "delay_ms"), ("bus",)),
    "freeze_payload": (("message",), ("bus",)),
    "freeze_counter": (("message",), ("bus",)),
    "skip_counter": (("message",), ("bus", "step")),
    "bad_crc": (("message",), ("bus",)),
    "bad_dlc": (("message",), ("bus", "length")),
    "cycle_time": (("message", "cycle_ms"), ("bus",)),
    "override_signal": (("message", "signal", "value"), ("bus",)),
    "flood": (("bus", "rate_hz"), ("frame_id",)),
    "silence": (("bus",), ()),
}
SENSOR_PARAMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "stuck": (("quantity",), ()),
    "offset": (("quantity", "offset"), ()),
    "noise": (("quantity", "sigma"), ()),
    "dropout": (("quantity",), ()),
}
ACTUATOR_PARAMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "clutch_stuck": (("clutch",), ()),
    "clutch_weak": (("clutch", "factor"), ()),
    "sync_fail": ((), ("rail", "gear")),
    "line_pressure_loss": (("factor",), ()),
    "clutch_overheat": (("clutch", "heat_w"), ()),
}
FAULT_COMMON = ("start_s", "duration_s", "label")
#: What the bench can do to a frame it receives from the TCU
#: (:class:`hil.bench.can_faults.RxFaults`).
RX_KINDS = ("stop", "drop", "delay", "bad_crc", "bad_dlc")


def read_faults(
    node: Node | None, section: Section
) -> tuple[tuple[Fault, ...], dict[str, FaultRef]]:
    """The faults in the order written, and the labelled ones' windows (for the checks)."""
    refs: dict[str, FaultRef] = {}
    if node is None:
        return (), refs
    return tuple(_fault(entry, section, refs) for entry in node.sequence()), refs


def _fault(entry: Node, section: Section, refs: dict[str, FaultRef]) -> Fault:
    m = entry.mapping()
    families = [k for k in ("can", "sensor", "actuator") if k in m]
    if len(families) != 1:
        entry.fail(
            "a fault needs exactly one of 'can: KIND', 'sensor: KIND' or 'actuator: KIND'"
            + (f" (got {', '.join(families)})" if families else "")
        )
    family = families[0]
    kinds, params = {
        "can": (CAN_FAULT_KINDS, CAN_PARAMS),
        "sensor": (SENSOR_FAULT_KINDS, SENSOR_PARAMS),
        "actuator": (ACTUATOR_FAULT_KINDS, ACTUATOR_PARAMS),
    }[family]
    kind = m[family].choice(tuple(k for k in kinds if k in params))
    required, optional = params[kind]
    entry.mapping((family, *FAULT_COMMON, *required, *optional))
    for key in required:
        require(m, key, entry)
    start_ns = section.time(require(m, "start_s", entry), end_ok=False)
    end_ns: int | None = None
    if "duration_s" in m:
        end_ns = start_ns + to_ns(m["duration_s"].number(positive=True))
    window = Window(start_ns, end_ns)
    label = m["label"].string() if "label" in m else ""
    if label:
        if label in refs:
            m["label"].fail(f"fault label {label!r} is used twice")
        refs[label] = FaultRef(label, start_ns, end_ns)
    if family == "can":
        return _can_fault(kind, m, window, label, section.map)
    if family == "sensor":
        return _sensor_fault(kind, m, window, label)
    return _actuator_fault(kind, m, entry, window, label)


#: The numeric parameters of a CAN fault and their bounds, read in this order.
_CAN_NUMBERS: dict[str, Callable[[Node], float | int]] = {
    "probability": lambda n: n.number(minimum=0.0, maximum=1.0),
    "delay_ms": lambda n: n.number(positive=True, maximum=10_000.0),
    "step": lambda n: n.integer(minimum=2, maximum=14),
    "cycle_ms": lambda n: n.number(minimum=1.0, maximum=10_000.0),
    "rate_hz": lambda n: n.number(positive=True, maximum=20_000.0),
    "frame_id": lambda n: n.integer(minimum=0, maximum=0x1FFFFFFF),
    "length": lambda n: n.integer(minimum=0, maximum=64),
}


def _can_fault(
    kind: str, m: dict[str, Node], window: Window, label: str, signal_map: SignalMap
) -> CanFault:
    bus = m["bus"].choice(tuple(signal_map.buses)) if "bus" in m else None
    message = None
    kw: dict[str, Any] = {}
    if "message" in m:
        given = None
        if kind == "override_signal" and "signal" in m:
            # the library's MESSAGE.SIGNAL: the message of this map carrying its quantity
            for bus_name in (bus,) if bus is not None else tuple(signal_map.buses):
                target = signal_map.resolve_target(
                    bus_name, str(m["message"].value), str(m["signal"].value)
                )
                if target is not None:
                    given = target[0]
                    break
        message, bus = _message(m["message"], bus, signal_map, given)
        received = {r.codec.name for r in signal_map.buses[bus].receive}
        if message in received and kind not in RX_KINDS:
            m[_family_key(m)].fail(
                f"{message} is sent by the TCU; on what the bench receives it can only "
                f"{', '.join(RX_KINDS)} (not {kind})"
            )
    assert bus is not None  # required for bus-wide kinds; found from the message otherwise
    for key, read in _CAN_NUMBERS.items():
        if key in m:
            kw[key] = read(m[key])
    if kind == "override_signal":
        assert message is not None
        kw["signal"], kw["value"] = _override(
            m["signal"], m["value"], bus, message, str(m["message"].value), signal_map
        )
        if kw["signal"] != m["signal"].value:
            kw["named_signal"] = str(m["signal"].value)
    if message is not None and message != m["message"].value:
        kw["named"] = str(m["message"].value)  # a library name, landed on this matrix
    return CanFault(kind=kind, bus=bus, window=window, message=message, label=label, **kw)


def _message(
    node: Node, bus: str | None, signal_map: SignalMap, given: str | None = None
) -> tuple[str, str]:
    """Find the message on the bench's buses; return (message, bus)."""
    given = given if given is not None else node.string()
    where: list[str] = []
    resolved: dict[str, str] = {}
    for bus_name, bus_map in signal_map.buses.items():
        names = {m.codec.name for m in bus_map.send} | {m.codec.name for m in bus_map.receive}
        # a library name (ENG_1 ...) stands for the message of this map with its quantities
        resolved[bus_name] = signal_map.resolve_message(bus_name, given)
        if resolved[bus_name] in names:
            where.append(bus_name)
    name = resolved[where[0]] if len(where) == 1 else given
    if bus is not None:
        if bus not in where:
            node.fail(f"bus {bus!r} has no message {given!r} that the bench sends or receives")
        return resolved[bus], bus
    if not where:
        known = sorted(
            {s.codec.name for b in signal_map.buses.values() for s in b.send}
            | {r.codec.name for b in signal_map.buses.values() for r in b.receive}
        )
        node.fail(f"no bus carries a message {name!r} (known: {', '.join(known)})")
    if len(where) > 1:
        node.fail(f"message {name!r} is on buses {', '.join(where)}; say which with 'bus:'")
    return name, where[0]


def _override(
    sig: Node, val: Node, bus: str, message: str, named: str, signal_map: SignalMap
) -> tuple[str, float]:
    """``override_signal``'s signal (a DBC name or the library's) and value (a number in the
    signal's range, or a value-table name such as SNA)."""
    db = signal_map.buses[bus].db
    codec = db.by_name(message)
    signal = sig.string()
    target = signal_map.resolve_target(bus, named, signal)
    if target is not None and target[0] == message:
        signal = target[1]
    if signal not in codec.signal_names:
        sig.fail(
            f"message {message!r} has no signal {signal!r} (it has {', '.join(codec.signal_names)})"
        )
    dbc_signal = db.cantools_signal(message, signal)
    if isinstance(val.value, str):  # a value-table name, e.g. SNA: sent as it is
        labels = {str(v).strip().lower(): int(r) for r, v in (dbc_signal.choices or {}).items()}
        raw = labels.get(val.value.strip().lower())
        if raw is None:
            val.fail(
                f"{message}.{signal} has no value named {val.value!r} (it has "
                f"{', '.join(str(v) for v in (dbc_signal.choices or {}).values()) or 'none'})"
            )
        if raw in codec.layouts[signal].reserved:
            return signal, float("nan")  # the encoder sends the reserved value (SNA/Error)
        return signal, raw * float(dbc_signal.scale) + float(dbc_signal.offset)
    value = val.number()
    lo, hi = dbc_signal.minimum, dbc_signal.maximum
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        val.fail(
            f"{value:g} is outside {message}.{signal}'s range "
            f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
        )
    return signal, value


def _sensor_fault(kind: str, m: dict[str, Node], window: Window, label: str) -> Fault:
    quantity = m["quantity"].choice(
        field_names(Sensors), "sensor quantity of the plant (plant.interface.Sensors)"
    )
    offset = m["offset"].number() if "offset" in m else 0.0
    sigma = m["sigma"].number(positive=True) if "sigma" in m else 0.0
    return SensorFault(kind, quantity, window, offset=offset, sigma=sigma, label=label)


def _actuator_fault(
    kind: str, m: dict[str, Node], entry: Node, window: Window, label: str
) -> Fault:
    clutch = m["clutch"].integer(minimum=1, maximum=2) if "clutch" in m else 0
    factor = 1.0
    if "factor" in m:
        factor = m["factor"].number(minimum=0.0, maximum=1.0)
        if factor == 1.0:
            m["factor"].fail("a factor of 1 is no fault; use a value below 1")
    heat_w = m["heat_w"].number(positive=True, maximum=1e6) if "heat_w" in m else 0.0
    rail = 0
    if kind == "sync_fail":
        if ("rail" in m) == ("gear" in m):
            entry.fail("sync_fail needs exactly one of 'rail: 1-4' or 'gear: 1-6|R'")
        if "rail" in m:
            rail = m["rail"].integer(minimum=1, maximum=4)
        else:
            rail = _rail_of_gear(m["gear"])
    return ActuatorFault(
        kind, window, clutch=clutch, rail=rail, factor=factor, heat_w=heat_w, label=label
    )


def _rail_of_gear(node: Node) -> int:
    gear = -1 if node.value == "R" else node.integer(minimum=1, maximum=6)
    for i, pair in enumerate(RAIL_GEARS):
        if gear in pair:
            return i + 1
    node.fail(f"no rail carries gear {node.value}")


def _family_key(m: dict[str, Node]) -> str:
    """The family key (``can``/``sensor``/``actuator``) of a fault entry."""
    return next(k for k in ("can", "sensor", "actuator") if k in m)
