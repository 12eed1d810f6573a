"""Sensors: quantised to the DBC resolutions, computed on request, cached within a step."""

from __future__ import annotations

import pytest
from plant_helpers import run

from plant import Plant, PlantInputs, Sensors, VehicleParams
from plant.interface import field_names
from plant.sensing import quantise

RESOLUTION = {
    "engine_speed_rpm": 0.25,
    "shaft1_speed_rpm": 0.25,
    "shaft2_speed_rpm": 0.25,
    "output_speed_rpm": 0.25,
    "wheel_speed_fl_kmh": 0.075,
    "wheel_speed_rr_kmh": 0.075,
    "vehicle_speed_kmh": 0.01,
    "clutch1_pressure_bar": 0.01,
    "clutch2_pressure_bar": 0.01,
    "rail1_position_mm": 0.01,
    "rail3_position_mm": 0.01,
    "oil_temp_c": 0.5,
    "clutch1_temp_c": 0.5,
    "engine_torque_nm": 0.25,
    "longitudinal_accel_mps2": 0.03125,
}


def test_quantise_rounds_to_the_nearest_step() -> None:
    assert quantise(750.1, 0.25) == 750.0
    assert quantise(750.13, 0.25) == 750.25
    assert quantise(750.2, 0.25) == 750.25
    assert quantise(-1.26, 0.25) == -1.25


def test_readings_are_multiples_of_the_dbc_resolution(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(73.3, 3)
    inputs = PlantInputs(pedal_pct=37.0, clutch1_pressure_cmd_bar=9.87, rail1_target_mm=8.0)
    run(plant, inputs, 0.333)
    s = plant.sensors()
    for name, res in RESOLUTION.items():
        value = getattr(s, name)
        assert value / res == pytest.approx(round(value / res), abs=1e-6), name
    t = plant.truth
    assert s.engine_speed_rpm == pytest.approx(t.engine_speed_rpm, abs=0.125)
    assert s.vehicle_speed_kmh == pytest.approx(abs(t.vehicle_speed_mps) * 3.6, abs=0.005)
    assert s.clutch1_pressure_bar == pytest.approx(9.87, abs=0.01)
    assert s.pedal_pct == pytest.approx(37.0, abs=0.2)
    assert s.driving_direction == 1


def test_sensors_are_cached_per_step_and_refreshed_after_one(paper: VehicleParams) -> None:
    plant = Plant(paper)
    inputs = PlantInputs(pedal_pct=50.0)
    plant.step(inputs)
    first = plant.sensors()
    speed = first.engine_speed_rpm
    assert plant.sensors() is first
    run(plant, inputs, 0.2)
    assert plant.sensors().engine_speed_rpm > speed


def test_every_sensor_field_is_filled(paper: VehicleParams) -> None:
    plant = Plant(paper)
    fresh = Sensors()
    for name in field_names(Sensors):
        setattr(fresh, name, -999)
    from plant.sensing import fill_sensors

    plant.step(PlantInputs(selector=3, brake_pressure_bar=12.34))
    fill_sensors(plant, fresh)
    for name in field_names(Sensors):
        assert getattr(fresh, name) != -999, name
    assert fresh.selector_lever == 3
    assert fresh.brake_pressure_bar == pytest.approx(12.3)
    assert fresh.brake_pedal_pressed == 1


def test_the_readings_round_like_quantise_does() -> None:
    """fill_sensors rounds with the float unit (``(x + _SNAP) - _SNAP``) rather than a call to
    ``round``: the same integer for every ``|x| < 2**51``, halves to even included."""
    from plant.sensing import _SNAP

    values = [k / 8.0 for k in range(-40_000, 40_000)]  # every half, quarter and eighth
    values += [2.0**e + f for e in range(0, 51) for f in (-0.5, 0.5, 0.49999999, 1.5)]
    values += [-v for v in values] + [0.0, -0.0, 2.0**51 - 1.5]
    for x in values:
        assert (x + _SNAP) - _SNAP == round(x), x
    assert quantise(750.13, 0.25) == ((750.13 / 0.25 + _SNAP) - _SNAP) * 0.25
