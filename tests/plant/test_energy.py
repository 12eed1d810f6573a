"""Energy: what the engine puts in is found again as kinetic + potential energy and losses."""

from __future__ import annotations

import pytest
from plant_helpers import LaunchAndShift, drive, run

from plant import Plant, PlantInputs, VehicleParams


def test_energy_balance_closes_over_a_launch_and_shift(paper: VehicleParams) -> None:
    plant = Plant(paper)
    script = LaunchAndShift()
    drive(plant, script, 4.0)
    assert script.shift_t is not None
    ledger = plant.energy_ledger()
    assert ledger.engine_j > 100_000.0
    gained = ledger.kinetic_j - ledger.kinetic_start_j
    assert gained + ledger.potential_j + ledger.losses_j == pytest.approx(ledger.engine_j, rel=0.01)
    assert abs(ledger.residual_j) < 1e-6 * ledger.engine_j
    assert ledger.engine_j == pytest.approx(plant.truth.engine_energy_j)
    assert ledger.clutch1_j == pytest.approx(plant.truth.clutch1_energy_j)
    for name in (
        "clutch1_j",
        "clutch2_j",
        "mesh_j",
        "tyre_j",
        "rolling_j",
        "aero_j",
        "shaft_drag_j",
    ):
        assert getattr(ledger, name) >= 0.0, name


def test_energy_balance_closes_braking_down_a_grade(paper: VehicleParams) -> None:
    plant = Plant(paper)
    plant.set_initial_speed(80.0, 4)
    inputs = PlantInputs(grade_pct=-6.0, clutch2_pressure_cmd_bar=12.0, rail3_target_mm=8.0)
    run(plant, inputs, 2.0)
    inputs.clutch2_pressure_cmd_bar = 0.0
    inputs.rail3_target_mm = 0.0
    inputs.brake_pressure_bar = 40.0
    run(plant, inputs, 8.0)
    assert plant.truth.vehicle_speed_mps == 0.0
    ledger = plant.energy_ledger()
    assert ledger.potential_j < 0.0  # went downhill
    assert ledger.brake_j > 100_000.0
    scale = ledger.brake_j
    assert abs(ledger.residual_j) < 1e-6 * scale


def test_clutch_slip_energy_never_decreases(paper: VehicleParams) -> None:
    """Monotone but for the step a clutch locks in: that step's slip work is booked with its
    mean slip, whose sign may already be the other way (the slip crossed zero within it), and
    the snap gives back only what the inertias hold; the difference is at most the capacity
    times half a step's change of slip, times the step (0.14 J at this launch's 300 Nm lock
    with the tyres spinning; it is in the ledger, which closes)."""
    plant = Plant(paper)
    script = LaunchAndShift()
    last = [0.0, 0.0]
    slips = [0.0, 0.0]
    change = [0.0, 0.0]
    rpm = 3.141592653589793 / 30.0

    def monotone(p: Plant) -> None:
        tr = p.truth
        e = (tr.clutch1_energy_j, tr.clutch2_energy_j)
        now = (tr.clutch1_slip_rpm, tr.clutch2_slip_rpm)
        caps = (tr.clutch1_capacity_nm, tr.clutch2_capacity_nm)
        for k in (0, 1):
            locked_now = now[k] == 0.0 and slips[k] != 0.0
            # a step's change of slip (the one before the lock's) at the capacity: twice the bound
            bound = caps[k] * change[k] * rpm * p.dt_s if locked_now else 1e-6
            assert e[k] >= last[k] - bound, (p.time_s, k, e[k] - last[k])
            change[k] = abs(now[k] - slips[k])
        last[:] = e
        slips[:] = now

    drive(plant, script, 3.0, monotone)
