"""The compliant driveline (issue 28, item 1): half-shafts as a spring and damper.

With ``vehicle.halfshaft_stiffness_nm_per_rad`` set, the wheel node (final drive, with the
engine and shafts geared to it) and the car body (``δ·m·r²``) are two masses on a spring ``k``
and a damper ``c``.  A constant torque ``T`` on the wheel node from rest gives the twist of the
textbook second-order step: ``x_ss = T·J2 / ((J1 + J2)·k)``, natural frequency
``ω = sqrt(k·(1/J1 + 1/J2))``, damping ratio ``ζ = c / (2·sqrt(k·J1·J2/(J1 + J2)))``, first
peak at ``π/ω_d`` with the overshoot ``exp(-ζπ/sqrt(1 - ζ²))``.  The plant is held to that
closed form, every step, and its energy ledger still closes with the spring and the damper in it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import yaml
from plant_helpers import LaunchAndShift, drive, without_drags

from plant import Plant, PlantConfigError, PlantInputs, VehicleParams
from plant.loader import parse_vehicle

K = 15000.0
C = 150.0


def compliant(params: VehicleParams, k: float = K, c: float | None = C) -> VehicleParams:
    return replace(
        params,
        body=replace(
            params.body, halfshaft_stiffness_nm_per_rad=k, halfshaft_damping_nm_s_per_rad=c
        ),
    )


def free_car(params: VehicleParams) -> VehicleParams:
    """No road loads, no drags, no torque lag: the two masses and their spring alone."""
    p = without_drags(params)
    return replace(
        p,
        body=replace(
            p.body,
            rolling_f0=0.0,
            rolling_f1_h_per_km=0.0,
            rolling_f2_h2_per_km2=0.0,
            air_density_kg_m3=1e-12,
        ),
        engine=replace(p.engine, torque_lag_s=0.0),
    )


def two_masses(p: VehicleParams, gear: int) -> tuple[float, float]:
    """J1 (wheel node + engine and the gear's shaft through the driving mesh), J2 (the body)."""
    n = p.overall_ratio(gear)
    shaft = p.gearbox.shaft1_inertia_kgm2 if gear % 2 else p.gearbox.shaft2_inertia_kgm2
    j1 = p.body.driven_wheel_inertia_kgm2 + p.gear_efficiency(gear) * n * n * (
        p.engine.inertia_kgm2 + shaft
    )
    j2 = p.body.rotating_mass_factor * p.body.mass_kg * p.body.wheel_radius_m**2
    return j1, j2


_RAIL_TARGET = {1: ("rail1_target_mm", -8.0), 2: ("rail3_target_mm", -8.0),
                3: ("rail1_target_mm", 8.0)}  # fmt: skip


@pytest.mark.parametrize("gear", [1, 2, 3])
@pytest.mark.parametrize("dt", [0.001, 0.005])
def test_torque_step_gives_the_two_mass_step_response(
    paper: VehicleParams, gear: int, dt: float
) -> None:
    p = compliant(free_car(paper))
    j1, j2 = two_masses(p, gear)
    omega = math.sqrt(K * (1.0 / j1 + 1.0 / j2))
    zeta = C / (2.0 * math.sqrt(K * j1 * j2 / (j1 + j2)))
    omega_d = omega * math.sqrt(1.0 - zeta * zeta)
    te = 150.0  # held by a type-1 intervention under full pedal (the map gives more)
    torque = p.gear_efficiency(gear) * p.overall_ratio(gear) * te
    x_ss = torque * j2 / ((j1 + j2) * K)

    plant = Plant(p, dt)
    plant.set_initial_speed(20.0, gear)
    rail, mm = _RAIL_TARGET[gear]
    inputs = PlantInputs(pedal_pct=100.0, engine_intervention=1, engine_torque_request_nm=te)
    setattr(inputs, rail, mm)
    setattr(inputs, "clutch1_pressure_cmd_bar" if gear % 2 else "clutch2_pressure_cmd_bar", 12.0)
    worst = 0.0
    peak = (0.0, 0.0)
    for _ in range(round(1.0 / dt)):
        plant.step(inputs)
        tr = plant.truth
        assert tr.engine_torque_nm == pytest.approx(te)
        t = tr.time_s
        x = tr.halfshaft_twist_rad
        decay = math.exp(-zeta * omega * t)
        exact = x_ss * (
            1.0
            - decay
            * (math.cos(omega_d * t) + zeta / math.sqrt(1 - zeta**2) * math.sin(omega_d * t))
        )
        worst = max(worst, abs(x - exact))
        if x > peak[1]:
            peak = (t, x)
    assert worst < 0.01 * x_ss  # the whole trajectory, within 1 % of the final twist
    assert peak[0] == pytest.approx(math.pi / omega_d, abs=dt)
    overshoot = peak[1] / x_ss - 1.0
    assert overshoot == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=0.01)
    # the shuffle is a few Hz, as in cars: about 3.8 Hz in 1st, 5.4 in 2nd, 8.6 in 3rd
    assert 3.0 < omega_d / (2 * math.pi) < 10.0


def test_undamped_shaft_keeps_its_energy(paper: VehicleParams) -> None:
    """With c = 0 the implicit midpoint neither adds nor removes energy: kinetic + spring
    equal the engine's work to round-off, the damper books nothing, and the twist keeps
    swinging to twice its static value."""
    p = compliant(free_car(paper), c=0.0)
    plant = Plant(p)
    plant.set_initial_speed(20.0, 2)
    inputs = PlantInputs(
        pedal_pct=100.0,
        engine_intervention=1,
        engine_torque_request_nm=150.0,
        rail3_target_mm=-8.0,
        clutch2_pressure_cmd_bar=12.0,
    )
    most = 0.0
    for _ in range(2000):
        plant.step(inputs)
        most = max(most, plant.truth.halfshaft_twist_rad)
    j1, j2 = two_masses(p, 2)
    x_ss = p.gear_efficiency(2) * p.overall_ratio(2) * 150.0 * j2 / ((j1 + j2) * K)
    assert most == pytest.approx(2.0 * x_ss, rel=1e-3)
    ledger = plant.energy_ledger()
    assert ledger.halfshaft_damper_j == 0.0
    assert abs(ledger.residual_j) < 1e-9 * ledger.engine_j


@pytest.mark.parametrize("c", [C, 0.0])
def test_energy_ledger_closes_over_a_launch_and_shift(paper: VehicleParams, c: float) -> None:
    """Full pedal: the launch spins the tyres (adhesion caps the shaft torque: the massless
    hub slips while spring and damper carry the cap), the shift excites the shuffle; the
    spring, the damper and the tyres' slip are all in the books, and no step books a negative
    loss to the tyres or the damper."""
    plant = Plant(compliant(paper, c=c))
    script = LaunchAndShift()
    slipped = []
    last = [0.0, 0.0]

    def each(p: Plant) -> None:
        slipped.append(p.truth.wheel_slip_limited)
        books = p.energy_ledger()
        assert books.tyre_j >= last[0] and books.halfshaft_damper_j >= last[1]
        last[:] = [books.tyre_j, books.halfshaft_damper_j]

    drive(plant, script, 4.0, each)
    assert script.shift_t is not None
    assert any(slipped) and not slipped[-1]
    ledger = plant.energy_ledger()
    assert abs(ledger.residual_j) < 1e-6 * ledger.engine_j
    assert (ledger.halfshaft_damper_j > 0.0) == (c > 0.0)
    assert ledger.tyre_j > 0.0
    assert ledger.halfshaft_spring_j == pytest.approx(0.5 * K * plant.truth.halfshaft_twist_rad**2)


def test_rigid_by_default(paper: VehicleParams) -> None:
    assert paper.body.halfshaft_stiffness_nm_per_rad is None
    plant = Plant(paper)
    plant.set_initial_speed(50.0, 3)
    inputs = PlantInputs(pedal_pct=40.0, rail1_target_mm=8.0, clutch1_pressure_cmd_bar=12.0)
    for _ in range(500):
        plant.step(inputs)
    assert plant.truth.halfshaft_twist_rad == 0.0
    assert plant.energy_ledger().halfshaft_spring_j == 0.0


SHIPPED = Path(__file__).resolve().parents[2] / "plant" / "vehicles" / "paper_dsg.yaml"


def _raw(**vehicle: object) -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load(SHIPPED.read_text(encoding="utf-8"))
    data["vehicle"].update(vehicle)
    return data


def test_loader_checks_the_options() -> None:
    ok = parse_vehicle(
        _raw(halfshaft_stiffness_nm_per_rad=12000, halfshaft_damping_nm_s_per_rad=80),
        source="v.yaml",
        default_name="v",
    )
    assert ok.body.halfshaft_stiffness_nm_per_rad == 12000.0
    with pytest.raises(PlantConfigError, match="halfshaft_damping_nm_s_per_rad: needs"):
        parse_vehicle(_raw(halfshaft_damping_nm_s_per_rad=80), source="v.yaml", default_name="v")
    with pytest.raises(PlantConfigError, match=r"halfshaft_stiffness_nm_per_rad: must be > 0"):
        parse_vehicle(_raw(halfshaft_stiffness_nm_per_rad=0), source="v.yaml", default_name="v")


def test_a_tip_in_rings_at_the_shuffle_frequency(paper: VehicleParams) -> None:
    """A pedal step at cruise in 2nd (the engine's torque lag, the map, the road loads all on):
    the twist swings at the analytic damped frequency within 5 %."""
    p = compliant(paper)
    plant = Plant(p)
    plant.set_initial_speed(40.0, 2)
    inputs = PlantInputs(pedal_pct=10.0, rail3_target_mm=-8.0, clutch2_pressure_cmd_bar=12.0)
    for _ in range(1500):  # settle the start's transient
        plant.step(inputs)
    inputs.pedal_pct = 60.0
    twist = []
    for _ in range(800):
        plant.step(inputs)
        twist.append((plant.truth.time_s, plant.truth.halfshaft_twist_rad))
    extrema = [
        twist[i][0]
        for i in range(1, len(twist) - 1)
        if (twist[i][1] - twist[i - 1][1]) * (twist[i + 1][1] - twist[i][1]) < 0.0
    ]
    assert len(extrema) >= 5
    hz = 2.0 / (extrema[4] - extrema[0])
    j1, j2 = two_masses(p, 2)
    omega = math.sqrt(K * (1.0 / j1 + 1.0 / j2))
    zeta = C / (2.0 * math.sqrt(K * j1 * j2 / (j1 + j2)))
    want = omega * math.sqrt(1.0 - zeta * zeta) / (2.0 * math.pi)
    assert hz == pytest.approx(want, rel=0.05), (hz, want)
