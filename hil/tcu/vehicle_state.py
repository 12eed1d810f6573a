"""What the reference TCU believes about the vehicle this cycle, from its inputs and substitutes.

A real TCU does not see the plant: it reads speeds, torques and fork positions off the bus, and
when a signal is invalid (or the diagnostics distrust it) it falls back on another that implies
the same quantity: the output speed from the ESP's vehicle speed or from the wheels, an input
shaft's speed from the output speed through the gear engaged on it, the engine speed from the
shaft that carries the drive.  :class:`VehicleState` holds those beliefs, one update per cycle,
for every part of the strategy to read (the launch, the shift sequencer, the gear choice, the
engine guard), so the fallbacks are written once.
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.diagnostics import Diagnostics
from hil.tcu.gearbox import shaft_of_gear
from hil.tcu.rails import ShaftRails
from hil.tcu.values import TcuInputs

__all__ = ["VehicleState"]

_ACCEL_FILTER_S = 0.04
"""Time constant of the output-speed derivative's low-pass filter."""


class VehicleState:
    """Speeds, torques, pedal, brake, wheel slip and fork positions as the TCU believes them.

    ``ratio[gear]`` is the overall ratio (gearbox x final drive) and ``kmh_per_rpm`` converts
    the output shaft's speed to vehicle speed, both from the calibration's gearbox.
    """

    def __init__(
        self, cal: TcuCalibration, diagnostics: Diagnostics, rails: dict[int, ShaftRails]
    ) -> None:
        self._cal = cal
        self._diagnostics = diagnostics
        self._rails = rails
        gb = cal.gearbox
        self.ratio = gb.overall_ratios()
        self.kmh_per_rpm = 2.0 * 3.141592653589793 / 60.0 * gb.wheel_radius_m * 3.6
        self.positions = [0.0, 0.0, 0.0, 0.0]
        """The four forks' last valid positions (mm)."""
        self.out_rpm = 0.0
        """Output speed, signed (negative rolling backwards)."""
        self.out_accel = 0.0
        """Output speed's derivative (rpm/s), low-pass filtered."""
        self._prev_out: float | None = None
        self.speed = 0.0
        """Vehicle speed from the output speed (km/h, unsigned)."""
        self.n_e = 0.0
        self.te = 0.0
        """Engine torque now (Nm)."""
        self.td = 0.0
        """The driver's torque demand (Nm; the engine torque when not sent)."""
        self.engine_max = 0.0
        """Full-load torque now (0: unknown, so no torque-phase boost is asked for)."""
        self.pedal = 0.0
        self.brake = False
        self.wheel_slip = 0.0
        """Driven minus undriven speed (km/h): what traction control works on."""

    def shaft_speed(self, shaft: int, inp: TcuInputs) -> float:
        """Measured input-shaft speed, or output speed x ratio of the gear engaged on it."""
        if inp.shaft_speeds_valid and self._diagnostics.shaft_ok[shaft]:
            return inp.shaft1_speed_rpm if shaft == 1 else inp.shaft2_speed_rpm
        gear = self._rails[shaft].engaged_gear
        return self.out_rpm * self.ratio[gear]

    def gear_speed(self, gear: int) -> float:
        """Input-shaft speed the gear would impose at the present output speed."""
        return self.out_rpm * self.ratio[gear]

    def read(self, inp: TcuInputs, dt: float, gear: int) -> None:
        """This cycle's beliefs from ``inp``; ``gear`` carries the drive (0 none): its shaft
        stands in for a missing engine speed."""
        rails = self._rails
        if inp.rails_valid:
            p = self.positions
            p[0] = inp.rail1_position_mm
            p[1] = inp.rail2_position_mm
            p[2] = inp.rail3_position_mm
            p[3] = inp.rail4_position_mm
        rails[1].read_engaged(self.positions)
        rails[2].read_engaged(self.positions)
        self._read_output_speed(inp, dt)
        if inp.engine_valid:
            self.n_e = inp.engine_speed_rpm
            self.te = inp.engine_torque_nm
            self.pedal = inp.pedal_pct
        else:
            shaft = shaft_of_gear(gear)
            self.n_e = self.shaft_speed(shaft, inp) if shaft else self._cal.engine.idle_rpm
            self.te = 0.0
            self.pedal = 0.0
        self.td = inp.engine_torque_demand_nm if inp.engine_torques_valid else self.te
        self.engine_max = inp.engine_torque_max_nm if inp.engine_torques_valid else 0.0
        if inp.shaft_speeds_valid and inp.brake_valid and self._diagnostics.vehicle_speed_ok:
            self.wheel_slip = self.speed - inp.vehicle_speed_kmh
        elif inp.shaft_speeds_valid and inp.wheels_valid:
            # the ESP's speed is not believed: the undriven rear wheels give the car's speed
            # (front-wheel drive, as the output-speed substitute assumes too)
            rear = 0.5 * (inp.wheel_speed_rl_kmh + inp.wheel_speed_rr_kmh)
            self.wheel_slip = self.speed - rear
        else:
            self.wheel_slip = 0.0
        self.brake = inp.brake_valid and inp.brake_pedal_pressed > 0.5

    def _read_output_speed(self, inp: TcuInputs, dt: float) -> None:
        """The output speed measured, else from the ESP's vehicle speed, else from the front
        wheels, else as last known; its filtered derivative; the vehicle speed."""
        if inp.shaft_speeds_valid:
            out_rpm = inp.output_speed_rpm
        elif inp.brake_valid and self._diagnostics.vehicle_speed_ok:
            sign = -1.0 if inp.driving_direction == 2 else 1.0
            out_rpm = sign * inp.vehicle_speed_kmh / self.kmh_per_rpm
        elif inp.wheels_valid:
            mean = 0.5 * (inp.wheel_speed_fl_kmh + inp.wheel_speed_fr_kmh)
            out_rpm = (-1.0 if self.out_rpm < 0.0 else 1.0) * mean / self.kmh_per_rpm
        else:
            out_rpm = self.out_rpm
        if self._prev_out is not None:
            raw = (out_rpm - self._prev_out) / dt
            self.out_accel += (raw - self.out_accel) * dt / (_ACCEL_FILTER_S + dt)
        self._prev_out = out_rpm
        self.out_rpm = out_rpm
        self.speed = abs(out_rpm) * self.kmh_per_rpm
