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


def quantise(value: float, resolution: float) -> float:
    """Round ``value`` to the nearest multiple of ``resolution``."""
    return round(value / resolution) * resolution


def fill_sensors(plant: Plant, out: Sensors) -> None:
    """Write the plant's present sensor readings into ``out``."""
    res = plant.params.sensors
    eng = plant._engine
    inputs = plant._inputs
    r = plant._r
    rpm = res.speed_rpm
    nm = res.torque_nm
    out.engine_speed_rpm = quantise(plant._we * _RPM, rpm)
    out.engine_torque_nm = quantise(eng.torque_nm, nm)
    out.engine_torque_demand_nm = quantise(eng.demand_nm, nm)
    out.engine_torque_max_nm = quantise(eng.full_nm, nm)
    out.engine_torque_drag_nm = quantise(eng.drag_nm, nm)
    out.engine_intervention_active = eng.intervention_active
    out.engine_running = 1 if eng.running else 0
    out.coolant_temp_c = quantise(plant.params.engine.coolant_temp_c, res.coolant_temp_c)
    out.pedal_pct = quantise(inputs.pedal_pct, res.pedal_pct)
    out.selector_lever = inputs.selector
    out.paddle_up = inputs.paddle_up
    out.paddle_down = inputs.paddle_down

    out.shaft1_speed_rpm = quantise(abs(plant._w1) * _RPM, rpm)
    out.shaft2_speed_rpm = quantise(abs(plant._w2) * _RPM, rpm)
    out.output_speed_rpm = quantise(plant._ww * _RPM, rpm)

    wheel = res.wheel_speed_kmh
    driven = quantise(abs(plant._ww) * r * 3.6, wheel)
    rolling = quantise(abs(plant._wb) * r * 3.6, wheel)
    if plant.params.body.driven_axle == "front":
        out.wheel_speed_fl_kmh = out.wheel_speed_fr_kmh = driven
        out.wheel_speed_rl_kmh = out.wheel_speed_rr_kmh = rolling
    else:
        out.wheel_speed_fl_kmh = out.wheel_speed_fr_kmh = rolling
        out.wheel_speed_rl_kmh = out.wheel_speed_rr_kmh = driven
    v = plant._wb * r
    speed_kmh = abs(v) * 3.6
    out.vehicle_speed_kmh = quantise(speed_kmh, res.vehicle_speed_kmh)
    if speed_kmh < res.standstill_kmh:
        out.driving_direction = 0
    else:
        out.driving_direction = 1 if v > 0.0 else 2
    gravity = plant.params.body.gravity_mps2
    out.longitudinal_accel_mps2 = quantise(plant._accel + gravity * plant._sin, res.accel_mps2)
    out.brake_pressure_bar = quantise(inputs.brake_pressure_bar, res.brake_pressure_bar)
    out.brake_pedal_pressed = (
        1 if inputs.brake_pressure_bar >= plant.params.brakes.pedal_switch_bar else 0
    )

    bar = res.pressure_bar
    out.clutch1_pressure_bar = quantise(plant._act1.pressure_bar, bar)
    out.clutch2_pressure_bar = quantise(plant._act2.pressure_bar, bar)
    out.line_pressure_bar = quantise(plant._line, bar)
    mm = res.position_mm
    pos = plant._rail_pos
    out.rail1_position_mm = quantise(pos[0], mm)
    out.rail2_position_mm = quantise(pos[1], mm)
    out.rail3_position_mm = quantise(pos[2], mm)
    out.rail4_position_mm = quantise(pos[3], mm)
    deg = res.temperature_c
    th = plant._thermal
    out.oil_temp_c = quantise(th.oil_c, deg)
    out.clutch1_temp_c = quantise(th.clutch1_c, deg)
    out.clutch2_temp_c = quantise(th.clutch2_c, deg)
