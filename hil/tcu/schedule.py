"""Shift schedule: which gear the driver's pedal and the vehicle speed call for.

Upshift and downshift lines over pedal (vehicle speed per pedal breakpoint) come from the
calibration; the gap between a downshift line and the upshift line below it is the hysteresis
that stops the gearbox hunting.  Past the kickdown point the downshift lines jump to the
kickdown lines.  S scales the lines up (capped by the manual rpm limits).  Manual mode takes
paddle requests and refuses those that would over- or under-rev the engine, and still upshifts at
the rev limit and downshifts at the low limit.  Pure functions of plain floats, no state.
"""

from __future__ import annotations

import math
from bisect import bisect_right

from hil.tcu.calibration import TcuCalibration

__all__ = ["ShiftSchedule", "interp"]


def interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Piecewise-linear interpolation clamped at the ends (plain floats, no numpy per cycle)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect_right(xs, x)
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


class ShiftSchedule:
    """Gear choice from pedal and speed; one gear step per decision."""

    def __init__(self, cal: TcuCalibration) -> None:
        sched = cal.schedule
        self._cal = cal
        self._pedal = sched.pedal_pct
        self._kickdown_pct = sched.kickdown_pedal_pct
        self._sport = sched.sport_factor
        # index g holds the line for leaving gear g (up: g->g+1, down: g->g-1); unused ends empty
        self._up: list[tuple[float, ...]] = [()] * 8
        self._down: list[tuple[float, ...]] = [()] * 8
        self._kickdown: list[float] = [0.0] * 8
        self._kmh_per_rpm: list[float] = [0.0] * 8
        for gear in range(1, 7):
            self._kmh_per_rpm[gear] = self._speed_factor() / cal.gearbox.overall_ratio(gear)
        for gear in range(1, 6):
            self._up[gear] = sched.upshift_kmh[f"{gear}-{gear + 1}"]
        for gear in range(2, 7):
            self._down[gear] = sched.downshift_kmh[f"{gear}-{gear - 1}"]
            self._kickdown[gear] = sched.kickdown_kmh[f"{gear}-{gear - 1}"]
        self._max_rpm = sched.manual_max_rpm
        self._min_rpm = sched.manual_min_rpm

    def _speed_factor(self) -> float:
        """km/h per (rpm of the differential): v = n * 2 pi / 60 * r * 3.6."""
        return 2.0 * math.pi / 60.0 * self._cal.gearbox.wheel_radius_m * 3.6

    def engine_rpm(self, gear: int, speed_kmh: float) -> float:
        """Input-shaft speed of a forward gear at a vehicle speed."""
        return speed_kmh / self._kmh_per_rpm[gear]

    def upshift_kmh(self, gear: int, pedal_pct: float, sport: bool = False) -> float:
        if gear >= 6:
            return math.inf
        speed = interp(pedal_pct, self._pedal, self._up[gear])
        if sport:
            speed = min(speed * self._sport, self._max_rpm * 0.95 * self._kmh_per_rpm[gear])
        return speed

    def downshift_kmh(self, gear: int, pedal_pct: float, sport: bool = False) -> float:
        if gear <= 1:
            return -math.inf
        speed = interp(pedal_pct, self._pedal, self._down[gear])
        if pedal_pct >= self._kickdown_pct:
            speed = max(speed, self._kickdown[gear])
        if sport:
            speed = min(speed * self._sport, 0.9 * self.upshift_kmh(gear - 1, pedal_pct, True))
        return speed

    def automatic(self, gear: int, pedal_pct: float, speed_kmh: float, sport: bool) -> int:
        """The gear to be in next: ``gear`` or one step from it."""
        if speed_kmh > self.upshift_kmh(gear, pedal_pct, sport):
            return gear + 1
        if speed_kmh < self.downshift_kmh(gear, pedal_pct, sport):
            return gear - 1
        return gear

    def gear_for_speed(self, pedal_pct: float, speed_kmh: float, sport: bool = False) -> int:
        """The gear to engage when rolling with no gear carrying the drive."""
        gear = 1
        while gear < 6 and speed_kmh > self.upshift_kmh(gear, pedal_pct, sport):
            gear += 1
        return gear

    def manual(self, gear: int, up: bool, down: bool, speed_kmh: float) -> int:
        """Manual mode: honour a paddle within the rpm limits; protect the engine otherwise."""
        if up and gear < 6 and self.engine_rpm(gear + 1, speed_kmh) >= self._min_rpm:
            return gear + 1
        if down and gear > 1 and self.engine_rpm(gear - 1, speed_kmh) <= self._max_rpm:
            return gear - 1
        if gear < 6 and self.engine_rpm(gear, speed_kmh) > self._max_rpm:
            return gear + 1
        if gear > 1 and self.engine_rpm(gear, speed_kmh) < self._min_rpm * 0.9:
            return gear - 1
        return gear
