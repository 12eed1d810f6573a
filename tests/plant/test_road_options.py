"""The paper's sources of error as road options (issue 28, item 4), each held to its formula.

* ISO 28580 rolling resistance: the drum coefficient at 25 °C, on a flat road
  ``Cr·sqrt(R / (R + r))`` and at the ambient temperature ``/ (1 + 0.008·(T - 25))``, constant
  with speed (the paper's ``f(V)`` grows with it);
* an ambient temperature: the air's density ``ρ·288.15 / (273.15 + T)``;
* load transfer: a front-driven car's grip-limited acceleration
  ``(μ·coef·g - f0·g) / (δ + μ·h/L)`` (the acceleration takes ``m·a·h/L`` off the front axle).
All off by default: the shipped car has none of them.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from plant_helpers import LaunchAndShift, drive, run
from test_compliant_driveline import _raw

from plant import Plant, PlantConfigError, PlantInputs, VehicleParams
from plant.loader import parse_vehicle
from plant.road import iso28580_flat_coefficient

G = 9.81


def _iso(p: VehicleParams, temp_c: float | None = None) -> VehicleParams:
    return replace(
        p,
        body=replace(
            p.body,
            rolling_model="iso28580",
            rolling_iso_cr_n_per_kn=10.0,
            rolling_iso_drum_radius_m=1.0,
            ambient_temp_c=temp_c,
        ),
    )


def _coasting_resistance(p: VehicleParams, kmh: float) -> float:
    """The resistance force (N) on the car rolling in neutral at ``kmh``."""
    plant = Plant(p)
    plant.set_initial_speed(kmh)
    run(plant, PlantInputs(), 0.01)
    return plant.truth.resistance_force_n


def test_the_shipped_car_has_no_option_on(paper: VehicleParams) -> None:
    b = paper.body
    assert b.rolling_model == "paper" and b.ambient_temp_c is None
    assert b.cog_height_m is None and b.wheelbase_m is None
    assert paper.gearbox.gear_efficiencies is None


@pytest.mark.parametrize("temp_c", [None, 5.0, 35.0])
def test_iso28580_rolling_resistance_is_the_flat_road_coefficient(
    paper: VehicleParams, temp_c: float | None
) -> None:
    p = _iso(paper, temp_c)
    cr = 0.010 * math.sqrt(1.0 / 1.3)
    if temp_c is not None:
        cr /= 1.0 + 0.008 * (temp_c - 25.0)
    assert iso28580_flat_coefficient(p.body) == pytest.approx(cr, rel=1e-12)
    rho = 1.225 * (288.15 / (273.15 + temp_c) if temp_c is not None else 1.0)
    for kmh in (20.0, 80.0, 140.0):
        v = kmh / 3.6
        aero = 0.5 * rho * 0.32 * 2.22 * v * v
        # constant with speed: the same coefficient at 20, 80 and 140 km/h
        want = cr * 1316.0 * G + aero
        assert _coasting_resistance(p, kmh) == pytest.approx(want, rel=2e-3), kmh


def test_the_papers_rolling_resistance_grows_with_speed(paper: VehicleParams) -> None:
    for kmh in (20.0, 140.0):
        f = 0.0161 - 1.0002e-5 * kmh + 2.9152e-7 * kmh * kmh
        aero = 0.5 * 1.225 * 0.32 * 2.22 * (kmh / 3.6) ** 2
        assert _coasting_resistance(paper, kmh) == pytest.approx(f * 1316 * G + aero, rel=2e-3)


def test_the_air_density_follows_the_ambient_temperature(paper: VehicleParams) -> None:
    hot = replace(paper, body=replace(paper.body, ambient_temp_c=35.0))
    cold = replace(paper, body=replace(paper.body, ambient_temp_c=-10.0))
    roll = (0.0161 - 1.0002e-5 * 100 + 2.9152e-7 * 100**2) * 1316 * G
    for p, temp in ((hot, 35.0), (cold, -10.0)):
        aero = _coasting_resistance(p, 100.0) - roll
        want = 0.5 * 1.225 * 288.15 / (273.15 + temp) * 0.32 * 2.22 * (100 / 3.6) ** 2
        assert aero == pytest.approx(want, rel=2e-3), temp


def test_load_transfer_takes_grip_from_the_front_axle(paper: VehicleParams) -> None:
    coef, h, wheelbase = 0.61, 0.55, 2.578
    p = replace(
        paper,
        body=replace(paper.body, drive_axle_load_coef=coef, cog_height_m=h, wheelbase_m=wheelbase),
    )
    plant = Plant(p)
    script = LaunchAndShift(launch_bar=8.0, shift_rpm=9999.0)
    samples: list[float] = []

    def watch(q: Plant) -> None:
        if q.truth.wheel_slip_limited and 0.5 < q.truth.vehicle_speed_mps < 2.0:
            samples.append(q.truth.vehicle_accel_mps2)

    drive(plant, script, 1.5, watch)
    assert len(samples) > 50
    mu, delta = 0.8, 1.02
    want = (mu * coef * G - 0.0161 * G) / (delta + mu * h / wheelbase)
    without = (mu * coef * G - 0.0161 * G) / delta  # the static axle load alone
    assert want < 0.9 * without
    for a in samples[10:]:  # (the first steps settle the one-step lag of the transfer)
        assert a == pytest.approx(want, rel=0.01)


def test_the_loader_checks_the_options() -> None:
    with pytest.raises(PlantConfigError, match="cog_height_m and wheelbase_m go together"):
        parse_vehicle(_raw(cog_height_m=0.5), source="v.yaml", default_name="v")
    with pytest.raises(PlantConfigError, match="iso28580 needs"):
        parse_vehicle(_raw(rolling_model="iso28580"), source="v.yaml", default_name="v")
    with pytest.raises(PlantConfigError, match="rolling_model: expected one of paper, iso28580"):
        parse_vehicle(_raw(rolling_model="sae"), source="v.yaml", default_name="v")
    ok = parse_vehicle(
        _raw(rolling_model="iso28580", rolling_iso_cr_n_per_kn=8, rolling_iso_drum_radius_m=1),
        source="v.yaml",
        default_name="v",
    )
    assert ok.body.rolling_model == "iso28580"
