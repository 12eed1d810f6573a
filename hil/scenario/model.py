"""A validated scenario as frozen data: what to run, what to inject, what to expect.

:func:`hil.scenario.loader.load_scenario` builds these from YAML; the runner only reads them.
Times are integer bench nanoseconds (the clock's unit) so windows and timeline changes land on
exact steps; the YAML speaks seconds and milliseconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from hil.can.channels import BusSpec
from hil.description.model import TcuDescription
from hil.faults import Fault
from hil.fmi.spec import FmuNodeSpec
from hil.uds.addressing import UdsAddressing

from .expressions import Expression
from .measurements import Validator
from .uds_actions import UdsAction
from .uds_checks import UdsCheck
from .windows import CalibratedWindow

__all__ = [
    "SELECTOR_CODES",
    "Allowance",
    "Check",
    "ConditionCheck",
    "InputChange",
    "MeasureCheck",
    "MetricCheck",
    "Scenario",
    "TcuSpec",
    "Trigger",
]

#: Selector lever positions as the SELECTOR message codes them.
SELECTOR_CODES: dict[str, int] = {"P": 0, "R": 1, "N": 2, "D": 3, "S": 4}

TcuKind = Literal["reference", "external", "fmu"]


@dataclass(frozen=True)
class TcuSpec:
    """Which TCU the bench talks to."""

    kind: TcuKind = "reference"
    calibration: str = "paper_dsg"
    """The reference TCU's calibration: a shipped name or a path (resolved against the file)."""
    startup_timeout_s: float = 2.0
    """The TCU's actuating messages must be valid this long after t = 0, or the run stops."""
    step_timeout_s: float = 5.0
    """Lock-step watchdog: wall-clock seconds an external TCU may take to answer one step."""
    connect_timeout_s: float = 60.0
    """Lock-step: wall-clock seconds the bench waits for the external TCU to connect."""
    tcu_map: str | None = None
    """The reference TCU's signal map (a path); None: hil/tcu/default_tcu_map.yaml.  Needed
    with a foreign DBC, where the TCU's messages have other names."""
    description: TcuDescription | None = None
    """What the TCU under test declares (docs/tcu-description.md), resolved when the scenario
    is loaded: ``--tcu-description`` / ``--hil-tcu-description``, else the scenario's
    ``tcu.description``, else ``builtin:reference`` for the reference TCU; None: an external
    TCU that describes nothing (judged only on what the bench observes)."""
    fmu: str | None = None
    """``kind: fmu``: the TCU's FMU (FMI 3.0 with an FMI-LS-BUS CAN terminal per bus)."""


@dataclass(frozen=True, slots=True)
class InputChange:
    """One timeline change of one plant input: a step (``ramp_ns`` 0) or a linear ramp.

    A ramp starts at ``at_ns`` from whatever the input holds then and reaches ``value`` at
    ``at_ns + ramp_ns``.
    """

    channel: str
    """A :class:`~plant.interface.PlantInputs` field (``pedal_pct``, ``selector`` ...)."""
    at_ns: int
    value: float
    ramp_ns: int = 0


@dataclass(frozen=True)
class MetricCheck:
    """A run metric (see :mod:`hil.scenario.metrics`) against a validator."""

    name: str
    metric: str
    unit: str
    validator: Validator
    shifts: str | None = None
    """For per-shift metrics: ``"1-2"``, ``"up"``, ``"down"`` or None (all shifts)."""


@dataclass(frozen=True)
class Trigger:
    """Opens a check's window when ``expression`` first becomes true (``after: EXPR``).

    The window then runs from the trigger instant (+ ``skip_ns``) for ``within_ns`` (or to the
    check's static end).  A trigger that never fires fails the check.
    """

    expression: Expression
    skip_ns: int = 0
    within_ns: int | None = None


@dataclass(frozen=True)
class ConditionCheck:
    """A condition over a window of time.

    ``always``: true at every sample of the window; ``never``: false at every sample;
    ``eventually``: true at some sample.  ``latency`` makes an eventually-check report the time
    from the window start to the first true sample in ms (the "within 200 ms of the fault" form).
    """

    name: str
    mode: Literal["always", "never", "eventually"]
    expression: Expression
    start_ns: int
    end_ns: int
    latency: bool = False
    trigger: Trigger | None = None
    """With a trigger, [start_ns, end_ns] is where the trigger is looked for."""
    dtc_classes: tuple[str, ...] = ()
    """``dtc: CLASS``: the fault classes whose status codes (the TCU description's) the
    expression compares ``tcu_active_dtc`` with; resolved before the run."""
    latched: bool = False
    """``dtc: CLASS, latched: true``: applies to DTCs the description declares latched."""
    window: CalibratedWindow | None = None
    """A window that follows the TCU's calibration (resolved into start_ns/end_ns)."""


@dataclass(frozen=True)
class MeasureCheck:
    """A statistic of an expression over a window: ``min``, ``max``, ``mean``, ``first``,
    ``last`` or ``range`` (max - min: 0 when the value never changed)."""

    name: str
    expression: Expression
    stat: Literal["min", "max", "mean", "first", "last", "range"]
    unit: str
    validator: Validator
    start_ns: int
    end_ns: int
    trigger: Trigger | None = None


Check = MetricCheck | ConditionCheck | MeasureCheck | UdsCheck


@dataclass(frozen=True)
class Allowance:
    """``allow:`` entry: a received message may be invalid inside this window without failing
    the run (see :mod:`hil.scenario.validity`)."""

    message: str
    start_ns: int
    end_ns: int | None = None
    """None: to the end of the run."""
    bus: str | None = None
    reason: str = ""

    def describe(self) -> str:
        end = "end" if self.end_ns is None else f"{self.end_ns / 1e9:g}"
        return f"allow {self.start_ns / 1e9:g}-{end} s"


@dataclass(frozen=True)
class Scenario:
    """Everything one run needs, validated."""

    name: str
    path: Path
    duration_ns: int
    description: str = ""
    seed: int = 0
    step_ns: int = 1_000_000
    trace_ns: int = 10_000_000
    vehicle: str = "paper_dsg"
    signal_map: Path | None = None
    tcu: TcuSpec = field(default_factory=TcuSpec)
    buses: tuple[BusSpec, ...] = ()
    fmus: tuple[FmuNodeSpec, ...] = ()
    """FMI-LS-BUS nodes on the buses (``fmus:`` and ``--fmu BUS=PATH``; docs/fmi.md)."""
    initial: tuple[tuple[str, float], ...] = ()
    """Plant inputs at t = 0 (selector P, road from ``road:``), as (field, value)."""
    changes: tuple[InputChange, ...] = ()
    faults: tuple[Fault, ...] = ()
    checks: tuple[Check, ...] = ()
    allow: tuple[Allowance, ...] = ()
    """Declared invalid periods of received messages (besides those a fault explains)."""
    uds_actions: tuple[UdsAction, ...] = ()
    """Timeline requests of the bench's UDS tester."""
    diagnostics: UdsAddressing | None = None
    """Where the TCU serves UDS (the signal map's, or the scenario's ``diagnostics:``)."""
    tags: tuple[str, ...] = ()
    requires: tuple[str, ...] = ()
    """Capabilities of the library's vocabulary the scenario exercises: a TCU whose description
    lacks one is not judged by it (every check not applicable)."""
    unobserved: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """(check name, TCU status signals) of checks that read a status signal the signal map
    does not observe (a TCU map without that field): not applicable on this matrix."""
    check_requires: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """(check name, capabilities) of checks with their own ``requires:``: such a check does
    not apply to a TCU whose description lacks one of them."""
    xfail: str = ""
    """A known failure and its reason (e.g. a TCU bug): pytest reports the item as a strict
    xfail; ``hil run`` still gives the true verdict."""
    source: str = field(default="", repr=False, compare=False)
    """The scenario file's text as it was loaded (the run folder's ``scenario.yaml``), so an
    edit or a deletion during the run cannot change what the record says was run."""

    @property
    def duration_s(self) -> float:
        return self.duration_ns / 1e9
