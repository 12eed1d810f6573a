"""Faults a scenario injects, as plain data the bench consults while it steps.

Each fault has a start and an optional duration (``None``: until the end of the run).  CAN faults
act on one message of one bus (or a whole bus), sensor faults on one sensor quantity, actuator
faults through :class:`plant.interface.ActuatorFaults`.  Randomness (noise, random drops) comes
from a generator seeded by the scenario, so a run is reproducible.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

__all__ = [
    "ACTUATOR_FAULT_KINDS",
    "CAN_FAULT_KINDS",
    "SENSOR_FAULT_KINDS",
    "ActuatorFault",
    "CanFault",
    "Fault",
    "SensorFault",
    "Window",
]

CAN_FAULT_KINDS = (
    "drop",  # lose frames: every frame, or each with `probability`
    "stop",  # the message is no longer sent
    "delay",  # frames go out `delay_ms` late
    "freeze_payload",  # the last payload is repeated unchanged (counter and CRC included)
    "freeze_counter",  # the counter stops; the CRC is recomputed (a stuck sender)
    "skip_counter",  # the counter advances by `step` (lost-frame pattern)
    "bad_crc",  # the CRC byte is wrong
    "bad_dlc",  # frames carry `length` bytes instead of the message's length
    "cycle_time",  # the message is sent every `cycle_ms`
    "override_signal",  # `signal` is sent with `value`
    "flood",  # a high-priority frame `frame_id` floods the bus at `rate_hz`
    "silence",  # the bench's channel is silent both ways (bus-off)
)
SENSOR_FAULT_KINDS = ("stuck", "offset", "noise", "dropout")
ACTUATOR_FAULT_KINDS = (
    "clutch_stuck",
    "clutch_weak",
    "sync_fail",
    "line_pressure_loss",
    "clutch_overheat",
)


@dataclass(frozen=True)
class Window:
    """When a fault is active, in bench nanoseconds: ``start <= t < end`` (end None: forever)."""

    start_ns: int
    end_ns: int | None = None

    def active(self, t_ns: int) -> bool:
        return t_ns >= self.start_ns and (self.end_ns is None or t_ns < self.end_ns)


@dataclass(frozen=True)
class CanFault:
    kind: str
    bus: str
    window: Window
    message: str | None = None
    """The DBC message name; None for bus-wide kinds (flood, silence)."""
    probability: float = 1.0
    delay_ms: float = 0.0
    step: int = 2
    cycle_ms: float = 0.0
    signal: str | None = None
    value: float = 0.0
    frame_id: int = 0
    rate_hz: float = 0.0
    length: int | None = None
    """``bad_dlc``: the payload length sent (None: one byte short; an FD frame: the next
    shorter FD length)."""
    label: str = ""
    named: str | None = None
    """The message as the scenario names it (a library name such as ``ENG_1`` landed on
    ``message`` of another matrix; None: the same as ``message``)."""
    named_signal: str | None = None
    """``override_signal``: the signal as the scenario names it (None: the same as ``signal``)."""

    def landing(self) -> dict[str, str | None]:
        """Where the fault's names landed on the run's matrix (summary.json ``faults``)."""
        return {
            "label": self.label,
            "kind": self.kind,
            "bus": self.bus,
            "named": self.named or self.message,
            "message": self.message,
            "named_signal": self.named_signal or self.signal,
            "signal": self.signal,
        }


@dataclass(frozen=True)
class SensorFault:
    kind: str
    quantity: str
    window: Window
    offset: float = 0.0
    sigma: float = 0.0
    label: str = ""


@dataclass(frozen=True)
class ActuatorFault:
    kind: str
    window: Window
    clutch: int = 0
    rail: int = 0
    factor: float = 1.0
    heat_w: float = 0.0
    label: str = ""


Fault = CanFault | SensorFault | ActuatorFault


@dataclass
class FaultTimeline:
    """Sorted start/end instants of a fault list, so the bench re-evaluates only at those."""

    faults: tuple[Fault, ...]
    instants: list[int] = field(init=False)

    def __post_init__(self) -> None:
        points: set[int] = set()
        for f in self.faults:
            points.add(f.window.start_ns)
            if f.window.end_ns is not None:
                points.add(f.window.end_ns)
        self.instants = sorted(points)

    def active(self, t_ns: int) -> tuple[Fault, ...]:
        return tuple(f for f in self.faults if f.window.active(t_ns))


Direction = Literal["tx", "rx"]
