"""Sensor readings from the plant's state, quantised to each sensor's resolution.

Computed only when asked (:meth:`plant.model.Plant.sensors`), at message cycle times, so the
per-step hot path carries none of this.  Resolutions come from the vehicle file's ``sensors``
section (the default DBC's signal factors).  Speed sensors on the input shafts and wheels are
Hall sensors without direction, so they read magnitudes; the output (differential) speed and the
accelerometer are signed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from plant.interface import Sensors

if TYPE_CHECKING:
    from plant.model import Plant

__all__ = ["fill_sensors", "quantise"]

_RPM = 30.0 / 3.141592653589793
_SNAP = 1.5 * 2.0**52
"""``(x + _SNAP) - _SNAP`` is ``x`` rounded to the nearest integer, ties to even: exactly what
``round(x)`` gives for ``|x| < 2**51`` (the float unit does the rounding), without a call."""


def quantise(value: float, resolution: float) -> float:
    """Round ``value`` to the nearest multiple of ``resolution``."""
    return round(value / resolution) * resolution


def fill_sensors(plant: Plant, out: Sensors) -> None:
    """Write the plant's present sensor readings into ``out``.

    Each reading is quantised like :func:`quantise` does it, written out as
    ``((value / res + _SNAP) - _SNAP) * res``, which equals ``round(value / res) * res`` for every
    reading a car can have (``|value / res| < 2**51``) and costs no call: this runs at every
    message cycle.  (A NaN or infinite value stays NaN or infinite where ``round`` would raise.)
    """
    res = plant.params.sensors
    eng = plant._engine
    dl = plant._driveline
    b1, b2 = dl.branches
    inputs = plant._inputs
    r = plant._r
    rpm = res.speed_rpm
    nm = res.torque_nm
    out.engine_speed_rpm = (((dl.we * _RPM) / rpm + _SNAP) - _SNAP) * rpm
    out.engine_torque_nm = ((eng.torque_nm / nm + _SNAP) - _SNAP) * nm
    out.engine_torque_demand_nm = ((eng.demand_nm / nm + _SNAP) - _SNAP) * nm
    out.engine_torque_max_nm = ((eng.full_nm / nm + _SNAP) - _SNAP) * nm
    out.engine_torque_drag_nm = ((eng.drag_nm / nm + _SNAP) - _SNAP) * nm
    out.engine_intervention_active = eng.intervention_active
    out.engine_running = 1 if eng.running else 0
    deg = res.coolant_temp_c
    out.coolant_temp_c = ((plant.params.engine.coolant_temp_c / deg + _SNAP) - _SNAP) * deg
    pct = res.pedal_pct
    out.pedal_pct = ((inputs.pedal_pct / pct + _SNAP) - _SNAP) * pct
    out.selector_lever = inputs.selector
    out.paddle_up = inputs.paddle_up
    out.paddle_down = inputs.paddle_down
    out.ignition = inputs.ignition

    out.shaft1_speed_rpm = (((abs(b1.w) * _RPM) / rpm + _SNAP) - _SNAP) * rpm
    out.shaft2_speed_rpm = (((abs(b2.w) * _RPM) / rpm + _SNAP) - _SNAP) * rpm
    out.output_speed_rpm = (((dl.ww * _RPM) / rpm + _SNAP) - _SNAP) * rpm

    wheel = res.wheel_speed_kmh
    # the driven wheels turn with the final drive on a rigid driveline, with the car on a
    # compliant one unless the tyres slip (the half-shafts' twist is between them)
    hub = dl.ww if dl.kc == 0.0 or dl.tsat else dl.wb
    driven = (((abs(hub) * r * 3.6) / wheel + _SNAP) - _SNAP) * wheel
    rolling = (((abs(dl.wb) * r * 3.6) / wheel + _SNAP) - _SNAP) * wheel
    if plant.params.body.driven_axle == "front":
        out.wheel_speed_fl_kmh = out.wheel_speed_fr_kmh = driven
        out.wheel_speed_rl_kmh = out.wheel_speed_rr_kmh = rolling
    else:
        out.wheel_speed_fl_kmh = out.wheel_speed_fr_kmh = rolling
        out.wheel_speed_rl_kmh = out.wheel_speed_rr_kmh = driven
    v = dl.wb * r
    speed_kmh = abs(v) * 3.6
    out.vehicle_speed_kmh = (
        (speed_kmh / res.vehicle_speed_kmh + _SNAP) - _SNAP
    ) * res.vehicle_speed_kmh
    if speed_kmh < res.standstill_kmh:
        out.driving_direction = 0
    else:
        out.driving_direction = 1 if v > 0.0 else 2
    gravity = plant.params.body.gravity_mps2
    accel = plant._accel + gravity * plant._road.sin
    out.longitudinal_accel_mps2 = ((accel / res.accel_mps2 + _SNAP) - _SNAP) * res.accel_mps2
    bar = res.brake_pressure_bar
    out.brake_pressure_bar = ((inputs.brake_pressure_bar / bar + _SNAP) - _SNAP) * bar
    out.brake_pedal_pressed = (
        1 if inputs.brake_pressure_bar >= plant.params.brakes.pedal_switch_bar else 0
    )

    bar = res.pressure_bar
    out.clutch1_pressure_bar = ((b1.actuator.pressure_bar / bar + _SNAP) - _SNAP) * bar
    out.clutch2_pressure_bar = ((b2.actuator.pressure_bar / bar + _SNAP) - _SNAP) * bar
    out.line_pressure_bar = ((plant._hydraulics.line_bar / bar + _SNAP) - _SNAP) * bar
    mm = res.position_mm
    pos = plant._rails.pos
    out.rail1_position_mm = ((pos[0] / mm + _SNAP) - _SNAP) * mm
    out.rail2_position_mm = ((pos[1] / mm + _SNAP) - _SNAP) * mm
    out.rail3_position_mm = ((pos[2] / mm + _SNAP) - _SNAP) * mm
    out.rail4_position_mm = ((pos[3] / mm + _SNAP) - _SNAP) * mm
    deg = res.temperature_c
    th = plant._thermal
    out.oil_temp_c = ((th.oil_c / deg + _SNAP) - _SNAP) * deg
    out.clutch1_temp_c = ((th.clutch1_c / deg + _SNAP) - _SNAP) * deg
    out.clutch2_temp_c = ((th.clutch2_c / deg + _SNAP) - _SNAP) * deg
