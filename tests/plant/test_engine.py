"""Engine: Table 2 bilinear and clamped, drag at zero load, governor, fuel cut, intervention."""

from __future__ import annotations

import math

import pytest
from plant_helpers import RPM, run, without_drags

from plant import Plant, PlantInputs, VehicleParams
from plant.engine import Engine
from plant.engine_map import TorqueMap


def test_map_hits_every_table_2_entry(paper: VehicleParams) -> None:
    tm = TorqueMap(paper.engine)
    table = paper.engine.torque_map
    for n, row in zip(table.speed_rpm, table.torque_nm, strict=True):
        for load, torque in zip(table.load, row, strict=True):
            assert tm.torque(n, load) == pytest.approx(torque)


def test_map_is_bilinear_between_entries(paper: VehicleParams) -> None:
    tm = TorqueMap(paper.engine)
    # halfway between 1792 and 1993 rpm and between 60 % and 70 % load
    corners = (190.0, 236.0, 189.0, 232.0)
    assert tm.torque((1792 + 1993) / 2, 0.65) == pytest.approx(sum(corners) / 4)
    # a quarter of the way along speed only, at full load: 334.5 -> 338.8
    assert tm.torque(1792 + 0.25 * 201, 1.0) == pytest.approx(334.5 + 0.25 * (338.8 - 334.5))


def test_map_is_clamped_at_the_table_edges(paper: VehicleParams) -> None:
    tm = TorqueMap(paper.engine)
    assert tm.torque(400.0, 1.0) == tm.torque(750.0, 1.0) == 120.0
    assert tm.torque(6000.0, 1.0) == tm.torque(5000.0, 1.0) == 153.0
    assert tm.torque(2000.0, 1.7) == tm.torque(2000.0, 1.0)


def test_zero_load_is_drag_and_blends_into_the_5_percent_column(paper: VehicleParams) -> None:
    tm = TorqueMap(paper.engine)
    e = paper.engine
    for n in (750.0, 2000.0, 4377.0):
        assert tm.torque(n, 0.0) == pytest.approx(-(e.drag_nm + e.drag_nm_per_krpm * n / 1000))
    half = tm.torque(750.0, 0.025)
    assert half == pytest.approx(0.5 * (tm.torque(750.0, 0.0) + 10.0))


def _reference_rev(params: VehicleParams, pedal: float, seconds: float, dt: float = 1e-5) -> float:
    """Independent integration of J dω/dt = T, T lagging the Table-2 torque by torque_lag_s."""
    table = params.engine.torque_map
    e = params.engine

    def table_torque(n: float, load: float) -> float:
        speeds = table.speed_rpm
        loads = (0.0, *table.load)
        rows = [
            (-(e.drag_nm + e.drag_nm_per_krpm * s / 1000), *row)
            for s, row in zip(speeds, table.torque_nm, strict=True)
        ]
        n = min(max(n, speeds[0]), speeds[-1])
        i = max(k for k in range(len(speeds) - 1) if speeds[k] <= n)
        j = max(k for k in range(len(loads) - 1) if loads[k] <= load)
        t = (n - speeds[i]) / (speeds[i + 1] - speeds[i])
        u = (load - loads[j]) / (loads[j + 1] - loads[j])
        lo = rows[i][j] * (1 - t) + rows[i + 1][j] * t
        hi = rows[i][j + 1] * (1 - t) + rows[i + 1][j + 1] * t
        return lo * (1 - u) + hi * u

    w = e.idle_rpm / RPM
    torque = 0.0
    for _ in range(round(seconds / dt)):
        target = table_torque(w * RPM, pedal / 100)
        torque += (target - torque) * dt / e.torque_lag_s
        w += torque / e.inertia_kgm2 * dt
    return w * RPM


def test_a_free_revving_engine_follows_map_torque_over_inertia(paper: VehicleParams) -> None:
    params = without_drags(paper)
    plant = Plant(params)
    inputs = PlantInputs(pedal_pct=20.0)
    run(plant, inputs, 0.25)
    expected = _reference_rev(params, 20.0, 0.25)
    assert expected > 1200.0  # the run really revved up through the map
    assert plant.truth.engine_speed_rpm == pytest.approx(expected, rel=0.01)
    # and step by step the speed changes by exactly torque / inertia
    before = plant.truth.engine_speed_rpm
    plant.step(inputs)
    alpha = (plant.truth.engine_speed_rpm - before) / RPM / plant.dt_s
    assert alpha == pytest.approx(
        plant.truth.engine_torque_nm / params.engine.inertia_kgm2, rel=1e-9
    )


def test_idle_governor_holds_idle_under_clutch_drag_load(paper: VehicleParams) -> None:
    plant = Plant(paper)
    # first gear in, car held by the brake, clutch 1 at a creep pressure (~25 Nm)
    inputs = PlantInputs(rail1_target_mm=-8.0, brake_pressure_bar=60.0)
    run(plant, inputs, 0.5)
    assert plant.truth.shaft1_gear == 1
    inputs.clutch1_pressure_cmd_bar = 0.8 + 25.0 / 60.0
    low = math.inf
    for _ in range(3000):
        plant.step(inputs)
        low = min(low, plant.truth.engine_speed_rpm)
    assert plant.truth.clutch1_torque_nm == pytest.approx(25.0, rel=0.05)
    assert low > paper.engine.idle_floor_rpm - 10.0  # a short dip, caught at the floor
    assert plant.truth.engine_speed_rpm == pytest.approx(paper.engine.idle_rpm, abs=5.0)
    assert plant.truth.vehicle_speed_mps == 0.0


def test_fuel_cut_at_max_speed(paper: VehicleParams) -> None:
    plant = Plant(paper)
    inputs = PlantInputs(pedal_pct=100.0)
    peak = 0.0
    cut_seen = False
    for _ in range(3000):
        plant.step(inputs)
        peak = max(peak, plant.truth.engine_speed_rpm)
        cut_seen = cut_seen or plant.truth.fuel_cut == 1
    assert cut_seen
    assert paper.engine.max_rpm <= peak < paper.engine.max_rpm + 30.0
    assert plant.truth.engine_speed_rpm > paper.engine.max_rpm - 100.0


def _engine(paper: VehicleParams) -> Engine:
    return Engine(paper.engine, 0.001)


def test_intervention_limits_torque_after_a_first_order_delay(paper: VehicleParams) -> None:
    eng = _engine(paper)
    for _ in range(500):
        eng.update(3000.0, 100.0, 0, 0.0)
    full = eng.torque_nm
    assert full == pytest.approx(eng.demand_nm, rel=1e-6)
    tau = paper.engine.torque_lag_s
    for _ in range(round(tau / 0.001)):
        eng.update(3000.0, 100.0, 1, 100.0)
    assert eng.intervention_active == 1
    # one time constant: 63 % of the way from full load down to the request
    assert eng.torque_nm == pytest.approx(100.0 + (full - 100.0) * math.exp(-1.0), rel=0.01)
    for _ in range(300):
        eng.update(3000.0, 100.0, 1, 100.0)
    assert eng.torque_nm == pytest.approx(100.0, abs=0.01)
    # a limit above the demand changes nothing and is not active
    eng.update(3000.0, 100.0, 1, 400.0)
    assert eng.intervention_active == 0


def test_intervention_raise_is_capped_at_full_load_and_limit_at_drag(paper: VehicleParams) -> None:
    eng = _engine(paper)
    for _ in range(500):
        eng.update(2000.0, 10.0, 2, 900.0)
    assert eng.intervention_active == 1
    assert eng.torque_nm == pytest.approx(eng.full_nm, rel=1e-6)
    for _ in range(500):
        eng.update(2000.0, 50.0, 1, -300.0)
    assert eng.torque_nm == pytest.approx(eng.drag_nm, abs=1e-3)
    assert eng.drag_nm < 0.0


def test_zero_pedal_above_idle_is_drag(paper: VehicleParams) -> None:
    eng = _engine(paper)
    for _ in range(500):
        eng.update(3000.0, 0.0, 0, 0.0)
    assert eng.torque_nm == pytest.approx(-(10.0 + 5.0 * 3.0), rel=1e-6)


def test_an_overloaded_engine_stalls_and_stays_stalled(paper: VehicleParams) -> None:
    plant = Plant(paper)
    inputs = PlantInputs(rail1_target_mm=-8.0, brake_pressure_bar=100.0)
    run(plant, inputs, 0.5)
    inputs.clutch1_pressure_cmd_bar = 12.0  # clutch dumped against the held car
    run(plant, inputs, 1.0)
    assert plant._engine.running is False
    assert plant.sensors().engine_running == 0
    # the engine-driven pump has no pressure left: the clutch has opened again
    assert plant.sensors().line_pressure_bar < 0.5
    assert plant.truth.clutch1_capacity_nm == 0.0
    assert plant.truth.engine_speed_rpm < 10.0
    inputs.clutch1_pressure_cmd_bar = 0.0
    inputs.pedal_pct = 50.0
    run(plant, inputs, 0.5)
    assert plant.truth.engine_speed_rpm < 10.0
    assert plant.truth.engine_torque_nm <= 0.0
