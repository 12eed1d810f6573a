"""Clutches: capacity from pressure through dead time and lag, stick/slip, faults, heat."""

from __future__ import annotations

import math

import pytest
from plant_helpers import run

from plant import Plant, PlantInputs, VehicleParams
from plant.hydraulics import PressureActuator, clutch_capacity


def test_capacity_is_gain_times_pressure_above_kiss(paper: VehicleParams) -> None:
    c = paper.clutches
    assert clutch_capacity(0.5, c.kiss_pressure_bar, c.torque_gain_nm_per_bar) == 0.0
    assert clutch_capacity(10.0, c.kiss_pressure_bar, c.torque_gain_nm_per_bar) == pytest.approx(
        60.0 * 9.2
    )


def test_pressure_follows_dead_time_then_first_order_lag() -> None:
    act = PressureActuator(dead_time_s=0.010, lag_s=0.030, dt_s=0.001)
    trace = [act.update(10.0, 18.0, False) for _ in range(60)]
    assert trace[9] == 0.0  # nothing in the first 10 ms
    assert trace[10] > 0.0
    # one lag time constant after the dead time: 63 %
    assert trace[39] == pytest.approx(10.0 * (1 - math.exp(-30 / 30)), rel=0.02)


def test_line_pressure_caps_and_stuck_holds() -> None:
    act = PressureActuator(dead_time_s=0.0, lag_s=0.030, dt_s=0.001)
    for _ in range(500):
        act.update(25.0, 18.0, False)
    assert act.pressure_bar == 18.0
    for _ in range(100):
        act.update(0.0, 18.0, True)
    assert act.pressure_bar == 18.0
    act.update(0.0, 5.0, True)
    assert act.pressure_bar == 5.0


def _cruising(paper: VehicleParams, pedal: float) -> tuple[Plant, PlantInputs]:
    plant = Plant(paper)
    plant.set_initial_speed(60.0, 4)  # ~1940 rpm
    inputs = PlantInputs(pedal_pct=pedal, clutch2_pressure_cmd_bar=12.0, rail3_target_mm=8.0)
    run(plant, inputs, 0.5)
    return plant, inputs


def test_a_clutch_loaded_below_its_capacity_stays_locked(paper: VehicleParams) -> None:
    plant, inputs = _cruising(paper, 60.0)
    carried = plant.truth.clutch2_torque_nm
    assert 100.0 < carried < plant.truth.clutch2_capacity_nm
    # capacity just above the load: still locked, no slip, every step
    inputs.clutch2_pressure_cmd_bar = 0.8 + 1.15 * carried / 60.0

    def locked(p: Plant) -> None:
        assert p.truth.clutch2_locked == 1
        assert p.truth.clutch2_slip_rpm == 0.0

    run(plant, inputs, 1.0, locked)


def test_a_clutch_loaded_above_its_capacity_slips_with_capacity_torque(
    paper: VehicleParams,
) -> None:
    plant, inputs = _cruising(paper, 60.0)
    carried = plant.truth.clutch2_torque_nm
    inputs.clutch2_pressure_cmd_bar = 0.8 + 0.7 * carried / 60.0
    run(plant, inputs, 0.3)
    t = plant.truth
    assert t.clutch2_locked == 0
    assert t.clutch2_slip_rpm > 50.0  # the engine flares above the shaft
    drag = paper.clutches.drag_nm_per_rad_s * t.clutch2_slip_rpm * math.pi / 30
    assert t.clutch2_torque_nm == pytest.approx(t.clutch2_capacity_nm + drag, rel=1e-4)
    assert t.clutch2_slip_power_w > 0.0


def test_no_lock_unlock_chatter_near_capacity(paper: VehicleParams) -> None:
    plant, inputs = _cruising(paper, 60.0)
    carried = plant.truth.clutch2_torque_nm
    # capacity slowly swept down through the load and back up
    changes = 0
    last = plant.truth.clutch2_locked
    for k in range(2000):
        frac = 1.2 - 0.4 * k / 1000 if k < 1000 else 0.8 + 0.4 * (k - 1000) / 1000
        inputs.clutch2_pressure_cmd_bar = 0.8 + frac * carried / 60.0
        plant.step(inputs)
        if plant.truth.clutch2_locked != last:
            changes += 1
            last = plant.truth.clutch2_locked
    assert 1 <= changes <= 2


def test_capacity_fault_and_line_pressure_fault(paper: VehicleParams) -> None:
    plant, inputs = _cruising(paper, 60.0)
    plant.faults.clutch2_capacity_factor = 0.5
    plant.step(inputs)
    assert plant.truth.clutch2_capacity_nm == pytest.approx(0.5 * 60.0 * (12.0 - 0.8), rel=1e-3)
    plant.faults.clutch2_capacity_factor = 1.0
    plant.faults.line_pressure_factor = 0.25
    plant.step(inputs)
    assert plant.sensors().clutch2_pressure_bar == pytest.approx(18.0 * 0.25, abs=0.01)
    assert plant.sensors().line_pressure_bar == pytest.approx(4.5, abs=0.01)


def test_slip_heats_its_clutch_and_the_heat_reaches_the_oil(paper: VehicleParams) -> None:
    plant, inputs = _cruising(paper, 100.0)
    inputs.clutch2_pressure_cmd_bar = 0.8 + 150.0 / 60.0
    run(plant, inputs, 2.0)
    t = plant.truth
    assert t.clutch2_energy_j > 10_000.0
    # lumped: most of the slip energy is still in the pack after 2 s (pack-to-oil τ ~ 13 s)
    rise = t.clutch2_temp_c - 80.0
    c = paper.clutches.heat_capacity_j_per_k
    assert 0.8 * t.clutch2_energy_j / c < rise < t.clutch2_energy_j / c
    # clutch 1 is open: only its drag heats it, a small fraction
    assert t.clutch1_temp_c - 80.0 <= t.clutch1_energy_j / c
    assert t.clutch1_energy_j < 0.1 * t.clutch2_energy_j
    assert plant.sensors().oil_temp_c >= 80.0


def test_overheat_fault_heats_the_clutch(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.faults.clutch1_heat_w = 8000.0
    run(plant, PlantInputs(), 1.0)
    assert plant.truth.clutch1_temp_c > 85.0
    assert plant.truth.clutch2_temp_c == pytest.approx(80.0, abs=0.1)
