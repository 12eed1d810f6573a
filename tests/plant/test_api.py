"""The plant's public API as the bench uses it."""

from __future__ import annotations

import pytest
from plant_helpers import run

from plant import ActuatorFaults, Plant, PlantConfigError, PlantInputs, Truth, VehicleParams


def test_initial_state_is_idling_standstill_neutral(paper: VehicleParams) -> None:
    plant = Plant(paper, dt_s=0.001)
    t = plant.truth
    assert isinstance(t, Truth) and isinstance(plant.faults, ActuatorFaults)
    assert t.engine_speed_rpm == pytest.approx(750.0)
    assert t.vehicle_speed_mps == 0.0 and t.gear == 0
    assert (t.clutch1_locked, t.clutch2_locked) == (0, 0)
    s = plant.sensors()
    assert s.oil_temp_c == 80.0 and s.line_pressure_bar == 18.0
    assert plant.time_s == 0.0 and plant.dt_s == 0.001


def test_time_is_integer_steps_times_dt(paper: VehicleParams) -> None:
    plant = Plant(paper, dt_s=0.001)
    run(plant, PlantInputs(), 1.0)
    assert plant.steps == 1000
    assert plant.time_s == 1.0
    assert plant.truth.time_s == 1.0


@pytest.mark.parametrize("dt", [0.0, -0.001, 0.05, "1ms", True])
def test_bad_step_size_is_a_config_error(paper: VehicleParams, dt: object) -> None:
    with pytest.raises(PlantConfigError, match="dt_s"):
        Plant(paper, dt_s=dt)  # type: ignore[arg-type]


def test_same_inputs_same_run(paper: VehicleParams) -> None:
    def once() -> tuple[float, ...]:
        plant = Plant(paper)
        inputs = PlantInputs(pedal_pct=30.0, rail1_target_mm=-8.0)
        run(plant, inputs, 0.5)
        inputs.clutch1_pressure_cmd_bar = 4.0
        run(plant, inputs, 1.0)
        t = plant.truth
        return (t.vehicle_speed_mps, t.engine_speed_rpm, t.clutch1_energy_j, t.distance_m)

    assert once() == once()


def test_set_initial_speed_only_before_the_first_step(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.step(PlantInputs())
    with pytest.raises(ValueError, match="before the first step"):
        plant.set_initial_speed(50.0)


def test_tie_up_two_gears_two_closed_clutches_one_slips(paper: VehicleParams) -> None:
    """Both clutches commanded closed on 1st and 2nd: physical tie-up, no exception."""
    plant = Plant(paper)
    plant.set_initial_speed(20.0, 2)
    inputs = PlantInputs(clutch2_pressure_cmd_bar=12.0, rail3_target_mm=-8.0, pedal_pct=30.0)
    run(plant, inputs, 0.3)
    inputs.rail1_target_mm = -8.0
    run(plant, inputs, 0.6)
    assert plant.truth.shaft1_gear == 1  # 1st preselected
    inputs.clutch1_pressure_cmd_bar = 12.0
    decel = []
    run(plant, inputs, 0.3, lambda p: decel.append(p.truth.vehicle_accel_mps2))
    t = plant.truth
    assert t.clutch1_locked + t.clutch2_locked <= 1
    assert min(decel) < -3.0  # the tie-up brakes the car hard
    assert t.clutch1_energy_j + t.clutch2_energy_j > 1000.0
