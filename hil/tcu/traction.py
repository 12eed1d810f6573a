"""Wheel-slip limiting at launch: the TCU's share of traction control.

The driven wheels turn at the output speed, the car at the ESP's vehicle speed; their
difference is the driven wheels' slip.  When it exceeds the activation threshold (a standing
start at full throttle asks for more torque than the tyres can carry in first gear), a PI
controller lowers an upper bound on the torque entering the gearbox until the slip sits at its
target, and lets it rise again slowly once the slip has gone.  The bound caps the launch
clutch's torque and the engine torque (limit intervention), so the car accelerates at the grip
limit instead of spinning its wheels, and the shift schedule sees the car's real speed.
"""

from __future__ import annotations

import math

from hil.tcu.calibration import TcuCalibration

__all__ = ["TractionLimiter"]


class TractionLimiter:
    """Input-torque bound from driven-wheel slip (``limit_nm`` is inf while inactive)."""

    def __init__(self, cal: TcuCalibration) -> None:
        t = cal.traction
        self._target = t.slip_target_kmh
        self._on = t.activate_slip_kmh
        self._kp = t.kp_nm_per_kmh
        self._ki = t.ki_nm_per_kmh_s
        self._release = t.release_rate_nm_per_s
        self._min = t.min_torque_nm
        self._kd = t.kd_nm_per_kmh_s
        self._start_fraction = t.start_fraction
        self._released_s = 0.0
        self._prev_slip = 0.0
        self._slip_rate = 0.0
        self.active = False
        self.limit_nm = math.inf
        self._base = 0.0

    def reset(self) -> None:
        self.active = False
        self.limit_nm = math.inf
        self._slip_rate = 0.0

    def update(
        self, slip_kmh: float, input_torque_nm: float, demand_nm: float, dt_s: float
    ) -> float:
        """New bound from the slip, the torque now entering the gearbox and the driver's demand."""
        rate = (slip_kmh - self._prev_slip) / dt_s
        self._prev_slip = slip_kmh
        self._slip_rate += (rate - self._slip_rate) * dt_s / (0.02 + dt_s)
        if not self.active:
            if slip_kmh <= self._on:
                return self.limit_nm
            self.active = True
            # start below the torque that made the wheels spin
            self._base = self._start_fraction * input_torque_nm
            self._released_s = 0.0
        error = slip_kmh - self._target
        if error > 0.0:
            self._base -= self._ki * error * dt_s
        else:
            self._base += self._release * dt_s
        if self._base < self._min:
            self._base = self._min
        limit = self._base - self._kd * self._slip_rate
        if error > 0.0:
            limit -= self._kp * error
        if limit < self._min:
            limit = self._min
        if limit > demand_nm + 30.0 and error < 0.0:
            self._released_s += dt_s
            if self._released_s >= 0.5:
                self.active = False
                self.limit_nm = math.inf
                return self.limit_nm
        else:
            self._released_s = 0.0
        self.limit_nm = limit
        return limit
