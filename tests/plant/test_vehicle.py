"""Vehicle: the paper's resistances, the issue's analytic figures, brakes, grade, reverse."""

from __future__ import annotations

import math

import pytest
from plant_helpers import LaunchAndShift, drive, run

from plant import Plant, PlantInputs, VehicleParams

G = 9.81


def test_grip_limited_acceleration_in_first_from_standstill(paper: VehicleParams) -> None:
    """(μ g − f0 g) / δ = 7.54 m/s²: the launch has more clutch torque than the tyres can take."""
    plant = Plant(paper)
    script = LaunchAndShift(launch_bar=8.0, shift_rpm=9999.0)
    samples: list[float] = []

    def watch(p: Plant) -> None:
        if p.truth.wheel_slip_limited and p.truth.vehicle_speed_mps < 2.0:
            samples.append(p.truth.vehicle_accel_mps2)

    drive(plant, script, 1.5, watch)
    assert len(samples) > 50
    expected = (0.8 * G - 0.0161 * G) / 1.02
    assert expected == pytest.approx(7.54, abs=0.005)
    for a in samples:
        assert a == pytest.approx(expected, rel=0.01)
    # the driven wheels spin faster than the car rolls
    s = plant.sensors()
    assert s.wheel_speed_fl_kmh > s.wheel_speed_rl_kmh


def test_adhesion_input_overrides_the_vehicle_file(paper: VehicleParams) -> None:
    """On a low-grip road (μ = 0.3) the same launch is grip-limited at (μ g − f0 g) / δ."""
    plant = Plant(paper)
    script = LaunchAndShift(launch_bar=5.0, shift_rpm=9999.0)
    script.inputs.adhesion = 0.3
    limited: list[float] = []

    def watch(p: Plant) -> None:
        if p.truth.wheel_slip_limited and 0.5 < p.truth.vehicle_speed_mps < 2.0:
            limited.append(p.truth.vehicle_accel_mps2)

    drive(plant, script, 1.5, watch)
    assert limited
    expected = (0.3 * G - 0.0161 * G) / 1.02
    assert max(limited) == pytest.approx(expected, rel=0.01)
    assert min(limited) == pytest.approx(expected, rel=0.01)


def test_steady_top_speed_in_sixth(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(200.0, 6)
    inputs = PlantInputs(pedal_pct=100.0, clutch2_pressure_cmd_bar=12.0, rail4_target_mm=-8.0)
    run(plant, inputs, 60.0)
    t = plant.truth
    assert t.clutch2_locked == 1
    assert t.gear == 6
    assert t.vehicle_speed_mps * 3.6 == pytest.approx(209.3, rel=0.005)
    assert t.engine_speed_rpm == pytest.approx(4390.0, rel=0.005)
    assert abs(t.vehicle_accel_mps2) < 0.005


def test_coast_down_at_100_kmh_with_both_clutches_open(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(100.0)
    plant.step(PlantInputs())
    t = plant.truth
    assert t.resistance_force_n == pytest.approx(568.0, rel=0.01)
    assert -t.vehicle_accel_mps2 == pytest.approx(0.423, rel=0.01)
    v_kmh = 100.0
    f = 0.0161 - 1.0002e-5 * v_kmh + 2.9152e-7 * v_kmh**2
    # the inertia: δ·m plus the driven-wheel node (differential, half-shafts) outside δ
    mass = 1.02 * 1316 + paper.body.driven_wheel_inertia_kgm2 / 0.3**2
    analytic = (f * 1316 * G + 0.5 * 1.225 * 0.32 * 2.22 * (v_kmh / 3.6) ** 2) / mass
    assert -t.vehicle_accel_mps2 == pytest.approx(analytic, rel=1e-3)


def test_standstill_does_not_creep(paper: VehicleParams) -> None:
    plant = Plant(paper)
    inputs = PlantInputs(rail1_target_mm=-8.0, brake_pressure_bar=20.0)  # 1st in, clutches open
    run(plant, inputs, 0.5)
    inputs.brake_pressure_bar = 0.0
    start = plant.truth.distance_m
    # 3 Nm (+ open-clutch drag) creep through 1st: ~165 N at the tyres, under the 208 N of f0·m·g
    inputs.clutch1_pressure_cmd_bar = 0.8 + 3.0 / 60.0
    run(plant, inputs, 10.0)
    assert plant.truth.vehicle_speed_mps == 0.0
    assert plant.truth.distance_m == start
    assert plant.sensors().driving_direction == 0


def test_a_grade_rolls_the_car_back_and_a_brake_holds_it(paper: VehicleParams) -> None:
    plant = Plant(paper)
    inputs = PlantInputs(grade_pct=10.0, brake_pressure_bar=30.0)
    run(plant, inputs, 2.0)
    assert plant.truth.vehicle_speed_mps == 0.0
    inputs.brake_pressure_bar = 0.0
    run(plant, inputs, 1.0)
    theta = math.atan(0.10)
    a = -(G * math.sin(theta) - 0.0161 * G * math.cos(theta)) / 1.02
    assert plant.truth.vehicle_accel_mps2 == pytest.approx(a, rel=0.01)
    assert plant.truth.vehicle_speed_mps == pytest.approx(a * 1.0, rel=0.02)
    s = plant.sensors()
    assert s.driving_direction == 2
    assert s.output_speed_rpm < 0.0
    assert s.vehicle_speed_kmh > 0.0
    # the accelerometer reads the grade too: a + g·sin(θ)
    assert s.longitudinal_accel_mps2 == pytest.approx(a + G * math.sin(theta), abs=0.03125)


def test_braking_to_a_stop_stays_stopped(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(50.0)
    inputs = PlantInputs(brake_pressure_bar=50.0)
    plant.step(inputs)
    decel = -plant.truth.vehicle_accel_mps2
    resist = plant.truth.resistance_force_n
    mass = 1.02 * 1316 + paper.body.driven_wheel_inertia_kgm2 / 0.3**2
    assert decel == pytest.approx((129.1 * 50.0 + resist) / mass, rel=1e-3)
    assert plant.truth.brake_force_n == pytest.approx(129.1 * 50.0)
    run(plant, inputs, 5.0)
    assert plant.truth.vehicle_speed_mps == 0.0
    stopped_at = plant.truth.distance_m
    run(plant, inputs, 2.0)
    assert plant.truth.distance_m == stopped_at


def test_brake_force_is_capped_by_grip(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(80.0)
    plant.step(PlantInputs(brake_pressure_bar=200.0))
    assert plant.truth.brake_force_n == pytest.approx(0.8 * 1316 * G)


def test_reverse_drives_the_car_backwards(paper: VehicleParams) -> None:
    plant = Plant(paper)
    inputs = PlantInputs(rail2_target_mm=8.0)
    run(plant, inputs, 0.5)
    assert plant.truth.shaft1_gear == -1
    inputs.clutch1_pressure_cmd_bar = 0.8 + 40.0 / 60.0
    run(plant, inputs, 3.0)
    t = plant.truth
    assert t.vehicle_speed_mps < -0.2
    assert t.gear == -1
    assert t.clutch1_torque_nm > 0.0  # the engine drives; the gear turns it round
    assert plant.sensors().driving_direction == 2
