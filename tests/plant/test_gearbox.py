"""Gearbox: fork travel, synchroniser phases, interlock, ratios by output shaft, efficiency."""

from __future__ import annotations

from dataclasses import replace

import pytest
from plant_helpers import RPM, run

from plant import Plant, PlantInputs, VehicleParams
from plant.synchro import advance_fork, cone_pressing

FORK = dict(sync_mm=3.0, engaged_mm=6.0, end_mm=8.5)


def test_fork_moves_at_finite_speed_and_stops_at_target() -> None:
    pos = 0.0
    for _ in range(79):
        pos = advance_fork(pos, 8.0, 0.1, limit_mm=1e30, blocked=False, held_in=False, **FORK)
    assert pos == pytest.approx(7.9)
    pos = advance_fork(pos, 8.0, 0.1, limit_mm=1e30, blocked=False, held_in=False, **FORK)
    assert pos == 8.0
    assert advance_fork(8.0, 8.0, 0.1, limit_mm=1e30, blocked=False, held_in=False, **FORK) == 8.0


def test_blocker_holds_the_fork_at_the_sync_point_only_on_the_way_in() -> None:
    assert advance_fork(2.95, 8.0, 0.1, limit_mm=1e30, blocked=True, held_in=False, **FORK) == 3.0
    assert advance_fork(3.0, 8.0, 0.1, limit_mm=1e30, blocked=True, held_in=False, **FORK) == 3.0
    assert (
        advance_fork(-2.95, -8.0, 0.1, limit_mm=1e30, blocked=True, held_in=False, **FORK) == -3.0
    )
    # moving out of a gear is never blocked by the synchroniser
    assert advance_fork(3.5, 0.0, 0.1, limit_mm=1e30, blocked=True, held_in=False, **FORK) == 3.4
    assert cone_pressing(3.0, 8.0, 3.0, 6.0)
    assert cone_pressing(-4.0, -8.0, 3.0, 6.0)
    assert not cone_pressing(6.0, 8.0, 3.0, 6.0)
    assert not cone_pressing(3.0, 3.0, 3.0, 6.0)


def test_loaded_dogs_and_the_interlock_hold_the_fork() -> None:
    assert advance_fork(6.0, 0.0, 0.1, limit_mm=1e30, blocked=False, held_in=True, **FORK) == 6.0
    assert advance_fork(6.5, 0.0, 0.1, limit_mm=1e30, blocked=False, held_in=True, **FORK) == 6.4
    assert advance_fork(0.95, 8.0, 0.1, limit_mm=1.0, blocked=False, held_in=False, **FORK) == 1.0
    assert advance_fork(1.0, -8.0, 0.1, limit_mm=1.0, blocked=False, held_in=False, **FORK) == 0.9


def test_preselect_at_standstill_synchronises_then_engages(paper: VehicleParams) -> None:
    """The cone at full torque from the contact (no force profile: the closed form of the
    profile's phases is in test_synchro_phases.py)."""
    paper = replace(
        paper,
        synchronisers=replace(
            paper.synchronisers, cone_rise_nm_per_s=None, cone_release_nm_per_s=None
        ),
    )
    plant = Plant(paper)
    inputs = PlantInputs(rail1_target_mm=-8.0, brake_pressure_bar=30.0)
    shaft_start = plant.truth.shaft1_speed_rpm
    assert shaft_start > 500.0  # open-clutch drag keeps the free shaft near engine speed
    blocked_steps = 0
    engaged_at = None
    for k in range(400):
        plant.step(inputs)
        t = plant.truth
        if t.rail1_position_mm == -3.0:
            blocked_steps += 1
            assert t.shaft1_gear == 0
        if t.shaft1_gear == 1 and engaged_at is None:
            engaged_at = k
            assert abs(t.shaft1_speed_rpm) < 1.0  # synchronised to the standing gear
        if t.rail1_position_mm > -6.0:
            assert t.shaft1_gear == 0
    # blocked while the cone (30 Nm) pulled ~700 rpm out of 0.035 kg m²: ~85 ms
    j, cone = paper.gearbox.shaft1_inertia_kgm2, paper.synchronisers.cone_torque_nm
    expected_block = j * (shaft_start - 30.0) / RPM / cone
    assert blocked_steps * plant.dt_s == pytest.approx(expected_block, rel=0.15)
    assert engaged_at is not None
    # 3 mm free + 3 mm dogs at 100 mm/s after the block
    assert engaged_at * plant.dt_s == pytest.approx(0.06 + expected_block, abs=0.015)
    assert plant.truth.rail1_position_mm == -8.0
    assert plant.sensors().rail1_position_mm == -8.0


def test_a_failed_synchroniser_blocks_forever(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.faults.sync_fail_rails = frozenset({3})
    inputs = PlantInputs(rail3_target_mm=-8.0, brake_pressure_bar=30.0)
    run(plant, inputs, 1.0)
    assert plant.truth.rail3_position_mm == -3.0
    assert plant.truth.shaft2_gear == 0
    plant.faults.sync_fail_rails = frozenset()
    run(plant, inputs, 0.2)
    assert plant.truth.shaft2_gear == 2


def test_interlock_keeps_the_second_rail_of_a_shaft_in_neutral(paper: VehicleParams) -> None:
    plant = Plant(paper)
    inputs = PlantInputs(rail1_target_mm=-8.0, rail2_target_mm=8.0, brake_pressure_bar=30.0)
    run(plant, inputs, 0.5)
    t = plant.truth
    assert abs(t.rail1_position_mm) > 1.0 and abs(t.rail2_position_mm) <= 1.0
    assert t.shaft1_gear in (0, 1)
    # rail 3 (other shaft) is free to move meanwhile
    inputs.rail3_target_mm = 8.0
    run(plant, inputs, 0.5)
    assert plant.truth.shaft2_gear == 4


@pytest.mark.parametrize("gear", [1, 2, 3, 4, 5, 6])
def test_speed_ratios_use_the_final_drive_of_the_gears_output_shaft(
    paper: VehicleParams, gear: int
) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(30.0 if gear < 3 else 80.0, gear)
    rail = {1: 1, 2: 3, 3: 1, 4: 3, 5: 2, 6: 4}[gear]
    mm = 8.0 if gear in (3, 4) else -8.0
    inputs = PlantInputs(
        pedal_pct=40.0, clutch1_pressure_cmd_bar=12.0, clutch2_pressure_cmd_bar=12.0
    )
    setattr(inputs, f"rail{rail}_target_mm", mm)
    run(plant, inputs, 0.2)
    t = plant.truth
    shaft = t.shaft1_speed_rpm if gear % 2 else t.shaft2_speed_rpm
    final = 4.059 if gear <= 4 else 3.136
    ratio = paper.gearbox.gear_ratios[gear - 1] * final
    assert shaft / plant.sensors().output_speed_rpm == pytest.approx(ratio, rel=2e-3)
    assert t.gear == gear


def _mesh_ratio(plant: Plant, gear: int) -> float:
    """Wheel torque over the torque that entered the mesh (clutch torque less shaft inertia)."""
    t = plant.truth
    n = plant.params.overall_ratio(gear)
    shaft_accel = n * t.vehicle_accel_mps2 / plant.params.body.wheel_radius_m
    mesh_in = t.clutch2_torque_nm - plant.params.gearbox.shaft2_inertia_kgm2 * shaft_accel
    return t.wheel_torque_nm / (mesh_in * n)


def _wheel_over_engine_torque(params: VehicleParams, gear: int) -> float:
    plant = Plant(params)
    plant.set_initial_speed(60.0, gear)
    inputs = PlantInputs(pedal_pct=40.0, clutch2_pressure_cmd_bar=12.0, rail3_target_mm=8.0)
    run(plant, inputs, 0.5)
    assert plant.truth.vehicle_accel_mps2 > 0.3
    return _mesh_ratio(plant, gear)


def test_efficiency_in_drive_is_0_92(paper: VehicleParams) -> None:
    assert _wheel_over_engine_torque(paper, 4) == pytest.approx(0.92, rel=1e-3)


def test_per_gear_efficiency_option(paper: VehicleParams) -> None:
    gb = replace(paper.gearbox, gear_efficiencies=(0.9, 0.9, 0.9, 0.95, 0.9, 0.9))
    assert _wheel_over_engine_torque(replace(paper, gearbox=gb), 4) == pytest.approx(0.95, rel=1e-3)


def test_coasting_power_flows_back_through_the_mesh_with_losses(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(60.0, 4)
    inputs = PlantInputs(clutch2_pressure_cmd_bar=12.0, rail3_target_mm=8.0)  # engine braking
    run(plant, inputs, 0.5)
    t = plant.truth
    assert t.clutch2_torque_nm < 0.0  # the wheels turn the engine
    assert _mesh_ratio(plant, 4) == pytest.approx(1 / 0.92, rel=1e-3)
    assert plant.energy_ledger().mesh_j > 0.0


def test_loaded_dogs_cannot_be_pulled_out(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(60.0, 4)
    inputs = PlantInputs(pedal_pct=60.0, clutch2_pressure_cmd_bar=12.0, rail3_target_mm=0.0)
    run(plant, inputs, 0.3)
    assert plant.truth.rail3_position_mm == 6.0
    assert plant.truth.shaft2_gear == 4
    inputs.clutch2_pressure_cmd_bar = 0.0  # unload the gear: now it comes out
    run(plant, inputs, 0.3)
    assert plant.truth.shaft2_gear == 0
    assert plant.truth.rail3_position_mm == 0.0
