"""Check windows that follow the TCU's own calibration: its debounce, heal time and aging.

A library scenario cannot know how long a customer TCU debounces a fault or how many operation
cycles it takes to age a DTC out; the TCU description says so (:mod:`hil.description`).  So a
check states only its *reaction budget* (``reaction_ms``: what the TCU may take beyond its own
calibration -- its detection of the fault, its task cycle, the bench's poll) and which
calibrated instant the window hangs on; :func:`hil.scenario.applicability.resolve` turns
that into bounds once the description is known, or makes the check not applicable when the
description does not declare the calibration.  scenarios/README.md ("Windows that follow the
TCU's calibration") gives the rules per check kind.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["CalibratedWindow", "WindowKind"]

WindowKind = Literal["debounce", "heal", "aging", "before_aging", "below_debounce"]


@dataclass(frozen=True)
class CalibratedWindow:
    """A window whose bounds come from the TCU description plus ``budget_ns``.

    * ``debounce`` (``after_fault: L, reaction_ms: B``): from the fault's start to start +
      the DTC's ``debounce_ms`` + B (a latency check);
    * ``heal`` (``after_heal: L``): from the fault's end + the DTC's ``heal_ms`` + B to
      ``end_ns`` (``to_s``) or the end of the run;
    * ``aging`` (``after_aging: L``): from the end of the operation cycle that ages the DTC
      out (the cycle with the fault, then ``aging_cycles`` cycles without it, counted on the
      timeline's ignition-off instants) + B, to ``end_ns`` or the run's end;
    * ``before_aging`` (``before_aging: L``): from ``start_ns`` (``from_s``) to the end of
      the cycle that ages it out - B;
    * ``below_debounce`` (``below_debounce: L``): from the fault's start to ``end_ns`` or the
      run's end, applicable only when the fault's duration + B is shorter than every DTC's
      ``debounce_ms`` of the class (a fault the TCU must not report).
    """

    kind: WindowKind
    fault_class: str
    """The fault class whose DTCs' calibration (debounce_ms, heal_ms; aging_cycles) counts."""
    fault: str
    """The fault's label."""
    fault_start_ns: int
    fault_end_ns: int | None
    budget_ns: int
    run_end_ns: int
    start_ns: int | None = None
    """``from_s`` (before_aging)."""
    end_ns: int | None = None
    """``to_s`` (heal, aging)."""
    ignition_offs: tuple[int, ...] = ()
    """Where the timeline switches the ignition off (operation cycles end there)."""

    @property
    def latency(self) -> bool:
        """A debounce window times the reaction from the fault's start."""
        return self.kind == "debounce"
