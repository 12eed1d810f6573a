"""Which gear the reference TCU wants: to launch in, to drive in, to hold ready on the other shaft.

The shift schedule (:mod:`hil.tcu.schedule`) says what a healthy gearbox would do; this module
applies it to the gearbox there is.  Limp home narrows the gears that may be used: a shaft the
diagnostics distrust (its clutch or its speed sensor) and a gear whose synchroniser gave up are
not :meth:`GearChoice.allowed`; the strategy then takes the allowed gear nearest to the wanted one
that keeps the engine in range (:meth:`GearChoice.best_forward`).  ``hold_gear`` (speeds or fork
positions unknown) freezes the gear.  Manual mode takes the paddles' request one step at a time.
The preselection (:meth:`GearChoice.neighbour`) keeps the gear the next shift most likely needs
synchronised on the idle shaft.
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.diagnostics import Diagnostics
from hil.tcu.driver import DriverCommands
from hil.tcu.gearbox import REVERSE, shaft_of_gear
from hil.tcu.rails import ShaftRails
from hil.tcu.schedule import ShiftSchedule
from hil.tcu.vehicle_state import VehicleState

__all__ = ["GearChoice"]

_ROLLING_KMH = 8.0
"""Above this the vehicle is rolling: launch in the gear the speed calls for, not in 1st."""


class GearChoice:
    """The gear decisions of one cycle, from the schedule, the limp-home limits and the driver."""

    def __init__(
        self,
        cal: TcuCalibration,
        schedule: ShiftSchedule,
        diagnostics: Diagnostics,
        rails: dict[int, ShaftRails],
        state: VehicleState,
        driver: DriverCommands,
    ) -> None:
        self._schedule_cal = cal.schedule
        self._preselect_cal = cal.preselect
        self.schedule = schedule
        self._diagnostics = diagnostics
        self._rails = rails
        self._state = state
        self._driver = driver

    def allowed(self, gear: int) -> bool:
        """Whether limp home lets the strategy use ``gear`` (neutral always)."""
        if gear == 0:
            return True
        shaft = shaft_of_gear(gear)
        return self._diagnostics.shaft_ok[shaft] and gear not in self._rails[shaft].failed_gears

    def best_forward(self, wanted: int) -> int:
        """The allowed forward gear nearest to ``wanted`` that keeps the engine in range."""
        if self.allowed(wanted):
            return wanted
        s = self._schedule_cal
        state = self._state
        best, best_cost = 0, 1e9
        for gear in (1, 2, 3, 4, 5, 6):
            if not self.allowed(gear):
                continue
            rpm = state.gear_speed(gear)
            cost = abs(gear - wanted) + (10.0 if rpm > s.manual_max_rpm else 0.0)
            if gear > 1 and rpm < s.manual_min_rpm and state.speed > _ROLLING_KMH:
                cost += 5.0
            if cost < best_cost:
                best, best_cost = gear, cost
        return best

    def launch_gear(self, reverse: bool) -> int:
        """The gear to take up the drive in (0: none allowed)."""
        if reverse:
            return REVERSE if self.allowed(REVERSE) else 0
        state = self._state
        if state.speed < _ROLLING_KMH:
            return self.best_forward(1)
        wanted = self.schedule.gear_for_speed(state.pedal, state.speed, self._driver.sport)
        return self.best_forward(wanted)

    def drive_target(self, gear: int) -> int:
        """The gear to shift to from ``gear`` (``gear`` itself: stay), driving."""
        if gear == REVERSE or self._diagnostics.hold_gear:
            return gear
        state = self._state
        if not self.allowed(gear):
            target = self.best_forward(gear)
        elif self._driver.manual:
            target = self._manual_target(gear)
        else:
            target = self.schedule.automatic(gear, state.pedal, state.speed, self._driver.sport)
        if target != gear and not self.allowed(target):
            target = self.best_forward(target)
            if target == gear - 2 or target == gear + 2:
                # a same-shaft change is a slow shift: only when the engine leaves its range
                rpm = state.n_e
                s = self._schedule_cal
                if s.manual_min_rpm < rpm < s.manual_max_rpm:
                    target = gear
        return target

    def _manual_target(self, gear: int) -> int:
        """Manual mode: the paddle request pending (a pull lasts one cycle, the shift longer),
        moved by this cycle's pulls, within one step of ``gear`` and the rpm limits."""
        driver = self._driver
        pending = driver.manual_gear
        base = pending if pending and abs(pending - gear) == 1 else gear
        target = self.schedule.manual(base, driver.edge_up, driver.edge_down, self._state.speed)
        if abs(target - gear) > 1:
            target = base
        driver.manual_gear = target if target != gear else 0
        return target

    def neighbour(self, gear: int, shaft: int) -> int:
        """The gear to hold ready on ``shaft`` next to ``gear`` (0 for none)."""
        state = self._state
        if gear == REVERSE or gear == 0:
            return 2 if shaft == 2 and self.allowed(2) and state.speed < _ROLLING_KMH else 0
        up, down = gear + 1, gear - 1
        pre = self._preselect_cal
        pedal = state.pedal
        prefer_down = (
            state.out_accel * state.kmh_per_rpm / 3.6 < pre.decel_threshold_mps2 or state.brake
        ) and not pedal > 50.0
        if not prefer_down and gear < 6 and pedal < 5.0:
            mid = (
                0.5
                * (
                    self.schedule.upshift_kmh(gear, pedal)
                    + self.schedule.downshift_kmh(gear, pedal)
                )
                if gear > 1
                else 0.0
            )
            prefer_down = state.speed < mid
        order = (down, up) if prefer_down else (up, down)
        for cand in order:
            if 1 <= cand <= 6 and shaft_of_gear(cand) == shaft and self.allowed(cand):
                rpm = abs(state.gear_speed(cand))
                if rpm <= pre.max_shaft_rpm and (
                    cand > down or rpm >= pre.min_shaft_rpm or cand == 1
                ):
                    return cand
        return 0
