"""Clutch pressure actuator: dead time, then first-order lag, capped by the line pressure.

The command travels through a ring buffer of ``round(dead_time / dt)`` steps (valve and fill
dead time), then the pressure follows it with time constant ``lag_s``.  A stuck valve holds the
present pressure whatever arrives; the line pressure (pump and leak faults) caps it from above.
"""

from __future__ import annotations

import math

__all__ = ["PressureActuator", "clutch_capacity"]


class PressureActuator:
    """One clutch's pressure path from command to clutch piston, on plain floats."""

    __slots__ = ("_alpha", "_buf", "_idx", "_n", "pressure_bar")

    def __init__(self, dead_time_s: float, lag_s: float, dt_s: float) -> None:
        self._n = round(dead_time_s / dt_s)
        self._buf = [0.0] * self._n
        self._idx = 0
        self._alpha = 1.0 - math.exp(-dt_s / lag_s) if lag_s > 0.0 else 1.0
        self.pressure_bar = 0.0

    def update(self, command_bar: float, line_bar: float, stuck: bool) -> float:
        """Advance one step; return the clutch pressure (bar)."""
        if self._n:
            idx = self._idx
            delayed = self._buf[idx]
            self._buf[idx] = command_bar
            idx += 1
            self._idx = 0 if idx == self._n else idx
        else:
            delayed = command_bar
        p = self.pressure_bar
        if not stuck:
            if delayed < 0.0:
                delayed = 0.0
            p += self._alpha * (delayed - p)
        if p > line_bar:
            p = line_bar
        self.pressure_bar = p
        return p


def clutch_capacity(pressure_bar: float, kiss_bar: float, gain_nm_per_bar: float) -> float:
    """Torque capacity of a wet clutch: ``gain · max(0, p - p_kiss)``."""
    return (pressure_bar - kiss_bar) * gain_nm_per_bar if pressure_bar > kiss_bar else 0.0
