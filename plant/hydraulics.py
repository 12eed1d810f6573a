"""Hydraulics: line pressure from the engine-driven pump, each clutch's pressure and capacity.

* Line pressure: nominal pressure times the pump's share of its full delivery (proportional to
  engine speed up to ``pump_full_speed_rpm``), times a leak fault factor.
* Clutch pressure (:class:`PressureActuator`): the command travels through a ring buffer of
  ``round(dead_time / dt)`` steps (valve and fill dead time), then the pressure follows it with
  time constant ``lag_s``.  A stuck valve holds the present pressure whatever arrives; the line
  pressure caps it from above.
* Torque capacity of a wet clutch: ``gain · max(0, p - p_kiss)``, scaled by an actuator fault
  (:func:`clutch_capacity`); each actuator computes the capacity of the clutch it presses
  whenever it moves.

A settled actuator (the same command for longer than the dead time, the lag at its fixed point,
below the line pressure, the same fault factor) is skipped: its update would change nothing.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from plant.interface import ActuatorFaults, PlantInputs
from plant.params import ClutchParams

if TYPE_CHECKING:
    from plant.branch import GearboxBranch

__all__ = ["Hydraulics", "PressureActuator", "clutch_capacity"]

_RAD_S_PER_RPM = math.pi / 30.0
_MOVING = math.nan
"""An actuator's rest command while it moves (no command compares equal to it)."""


class PressureActuator:
    """One clutch's pressure path from command to clutch piston, on plain floats."""

    __slots__ = (
        "_alpha",
        "_buf",
        "_factor",
        "_gain",
        "_idx",
        "_kiss",
        "_n",
        "_rest_bar",
        "capacity_nm",
        "pressure_bar",
    )

    def __init__(
        self,
        dead_time_s: float,
        lag_s: float,
        dt_s: float,
        kiss_bar: float = 0.0,
        gain_nm_per_bar: float = 0.0,
    ) -> None:
        self._n = round(dead_time_s / dt_s)
        self._buf = [0.0] * self._n
        self._idx = 0
        self._alpha = 1.0 - math.exp(-dt_s / lag_s) if lag_s > 0.0 else 1.0
        self.pressure_bar = 0.0
        self._rest_bar = _MOVING
        """The command this actuator is at rest for (NaN: moving): every buffered command is
        it and the lag sits at its fixed point, so an update with it would change nothing."""
        self._kiss = kiss_bar
        self._gain = gain_nm_per_bar
        self.capacity_nm = 0.0
        """Torque capacity of the clutch this actuator presses (N·m): :func:`clutch_capacity`
        at ``pressure_bar``, times the fault factor."""
        self._factor = math.nan
        """Fault factor ``capacity_nm`` was computed with."""

    def hold(self, pressure_bar: float) -> None:
        """Start at a steady ``pressure_bar``, as if it had been commanded for a long time."""
        self.pressure_bar = pressure_bar
        self._buf[:] = [pressure_bar] * self._n
        self._rest_bar = _MOVING

    def update(
        self, command_bar: float, line_bar: float, stuck: bool, factor: float = 1.0
    ) -> float:
        """Advance one step; return the clutch pressure (bar).  ``factor`` scales the capacity
        (an actuator fault)."""
        self.advance(command_bar, line_bar, stuck, factor)
        return self.pressure_bar

    def advance(self, command_bar: float, line_bar: float, stuck: bool, factor: float) -> float:
        """Advance one step; return the torque capacity of the clutch (N·m)."""
        p = self.pressure_bar
        if command_bar == self._rest_bar and factor == self._factor and not stuck and p <= line_bar:
            return self.capacity_nm  # at rest: this update would change nothing
        n = self._n
        if n:
            idx = self._idx
            delayed = self._buf[idx]
            self._buf[idx] = command_bar
            idx += 1
            self._idx = 0 if idx == n else idx
        else:
            delayed = command_bar
        rest = _MOVING
        if not stuck:
            target = 0.0 if delayed < 0.0 else delayed
            new = p + self._alpha * (target - p)
            if new == p and delayed == command_bar and self._buf.count(command_bar) == n:
                rest = command_bar  # the lag at its fixed point on this command, all buffered
            p = new
        if p > line_bar:
            p = line_bar
            rest = _MOVING
        self._rest_bar = rest
        self.pressure_bar = p
        self._factor = factor
        kiss = self._kiss
        if p > kiss:
            cap = (p - kiss) * self._gain * factor
            cap = cap if not cap < 0.0 else 0.0
        else:
            cap = 0.0
        self.capacity_nm = cap
        return cap


def clutch_capacity(pressure_bar: float, kiss_bar: float, gain_nm_per_bar: float) -> float:
    """Torque capacity of a wet clutch: ``gain · max(0, p - p_kiss)``."""
    return (pressure_bar - kiss_bar) * gain_nm_per_bar if pressure_bar > kiss_bar else 0.0


class Hydraulics:
    """The pump and both clutch actuators; sets each clutch's capacity on its branch."""

    __slots__ = ("_branches", "_inv_full_speed", "_nominal_bar", "line_bar")

    def __init__(self, cl: ClutchParams, branches: tuple[GearboxBranch, GearboxBranch]) -> None:
        self._nominal_bar = cl.line_pressure_bar
        self._inv_full_speed = 1.0 / (cl.pump_full_speed_rpm * _RAD_S_PER_RPM)
        self._branches = branches
        self.line_bar = cl.line_pressure_bar

    def update(self, engine_rad_s: float, inputs: PlantInputs, faults: ActuatorFaults) -> None:
        """Advance the line pressure and both clutch pressures; set each clutch's capacity."""
        pump = engine_rad_s * self._inv_full_speed
        if pump > 1.0:
            pump = 1.0
        elif pump < 0.0:
            pump = 0.0
        line = self._nominal_bar * faults.line_pressure_factor * pump
        self.line_bar = line
        b1, b2 = self._branches
        b1.cap = b1.actuator.advance(
            inputs.clutch1_pressure_cmd_bar,
            line,
            faults.clutch1_stuck,
            faults.clutch1_capacity_factor,
        )
        b2.cap = b2.actuator.advance(
            inputs.clutch2_pressure_cmd_bar,
            line,
            faults.clutch2_stuck,
            faults.clutch2_capacity_factor,
        )
