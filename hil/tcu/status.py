"""The reference TCU's modes and the status it reports from them.

The strategy (:mod:`hil.tcu.controller`) is a mode machine; what the TCU tells the vehicle about
itself (TcuState, limp home, the active DTC, the gear carrying the drive and the one it is going
to, the selector and the cluster's gear display) follows from the mode, the diagnostics and the
driver's lever, and is written here in one place.
"""

from __future__ import annotations

from hil.tcu.diagnostics import Diagnostics
from hil.tcu.driver import LEVER_N, LEVER_P, DriverCommands
from hil.tcu.gearbox import status_gear_code
from hil.tcu.values import TcuOutputs, TcuState

__all__ = ["CARRYING_MODES", "SLIPPING_MODES", "Mode", "write_status"]

_DISPLAY_P = 8
"""The gear display's code for P."""


class Mode:
    """The controller's modes; the status it reports (TCU state, shift active, the gear display)
    follows from the mode (:func:`tcu_state`, :func:`write_status`)."""

    INIT = "init"
    NEUTRAL = "neutral"
    ENGAGE = "engage"
    DRIVE = "drive"
    SHIFT = "shift"
    SAFE = "safe"


CARRYING_MODES = frozenset({Mode.ENGAGE, Mode.DRIVE, Mode.SHIFT})
"""Modes in which a clutch carries the drive, or is taking it up."""
SLIPPING_MODES = frozenset({Mode.ENGAGE, Mode.SHIFT})
"""Modes that slip a clutch on purpose (a launch, a shift)."""


def tcu_state(mode: str, diag: Diagnostics) -> int:
    """The TcuState code: safe, limp home, degraded or normal (Init until the inputs came)."""
    if mode == Mode.INIT:
        return TcuState.SAFE_STATE if diag.safe_state else TcuState.INIT
    if diag.safe_state or mode == Mode.SAFE:
        return TcuState.SAFE_STATE
    if diag.limp:
        return TcuState.LIMP_HOME
    if diag.degraded:
        return TcuState.DEGRADED
    return TcuState.NORMAL


def write_status(
    out: TcuOutputs,
    mode: str,
    diag: Diagnostics,
    driver: DriverCommands,
    gear: int,
    target_gear: int,
) -> None:
    """The status fields of ``out``; ``gear`` is the strategy's gear (the from-gear during a
    shift), ``target_gear`` the one it is going to."""
    state = tcu_state(mode, diag)
    out.tcu_state = state
    out.limp_home = 1 if state >= TcuState.LIMP_HOME else 0
    out.active_dtc = diag.memory.active_dtc
    out.dtc_count = diag.memory.count
    carrying = gear if mode in CARRYING_MODES else 0
    out.gear_actual = status_gear_code(carrying)
    out.gear_target = status_gear_code(target_gear)
    out.shift_active = 1 if mode == Mode.SHIFT else 0
    lever = driver.lever
    selector = driver.selector
    out.selector_actual = selector
    out.display_mode = selector
    if lever == LEVER_P:
        out.display_gear = _DISPLAY_P
    elif lever == LEVER_N:
        out.display_gear = 0
    else:
        out.display_gear = status_gear_code(target_gear if mode == Mode.SHIFT else carrying)
