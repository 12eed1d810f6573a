"""Clutch characteristic: torque capacity <-> pressure, and the capacity a locked clutch needs.

Capacity T = gain x max(0, p - kiss point).  A torque of zero commands the pre-fill pressure
(just below the kiss point: no torque, but the piston is filled and answers quickly) or zero bar
when the clutch must be truly open (the idle shaft while its synchroniser works).
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration

__all__ = ["ClutchModel"]


class ClutchModel:
    def __init__(self, cal: TcuCalibration) -> None:
        c = cal.clutch
        self.kiss_bar = c.kiss_point_bar
        self.gain = c.torque_per_bar_nm
        self.max_bar = c.max_pressure_bar
        self.prefill_bar = c.prefill_bar
        self.margin_factor = c.lock_margin_factor
        self.margin_nm = c.lock_margin_nm
        self.max_torque_nm = self.gain * (self.max_bar - self.kiss_bar)

    def pressure_for(self, torque_nm: float, prefill: bool = True) -> float:
        """Pressure command for a torque capacity (clamped to the line pressure)."""
        if torque_nm <= 0.0:
            return self.prefill_bar if prefill else 0.0
        pressure = self.kiss_bar + torque_nm / self.gain
        return pressure if pressure < self.max_bar else self.max_bar

    def torque_at(self, pressure_bar: float) -> float:
        excess = pressure_bar - self.kiss_bar
        return self.gain * excess if excess > 0.0 else 0.0

    def lock_torque(self, engine_torque_nm: float, demand_nm: float) -> float:
        """Capacity that keeps a clutch locked with margin against the present and asked torque."""
        t = abs(engine_torque_nm)
        d = abs(demand_nm)
        if d > t:
            t = d
        return self.margin_factor * t + self.margin_nm
