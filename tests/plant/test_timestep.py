"""The model converges: 1 ms and 0.5 ms steps give the same run."""

from __future__ import annotations

import pytest
from plant_helpers import LaunchAndShift, drive

from plant import Plant, VehicleParams


def _run(paper: VehicleParams, dt: float) -> tuple[Plant, LaunchAndShift]:
    plant = Plant(paper, dt_s=dt)
    script = LaunchAndShift()
    drive(plant, script, 3.0)
    return plant, script


def test_half_millisecond_steps_agree_with_one_millisecond(paper: VehicleParams) -> None:
    coarse, s_coarse = _run(paper, 0.001)
    fine, s_fine = _run(paper, 0.0005)
    a, b = coarse.truth, fine.truth
    assert b.time_s == pytest.approx(a.time_s)
    assert s_coarse.shift_t == pytest.approx(s_fine.shift_t, abs=0.005)
    assert a.vehicle_speed_mps == pytest.approx(b.vehicle_speed_mps, rel=0.005)
    assert a.distance_m == pytest.approx(b.distance_m, rel=0.005)
    assert a.engine_speed_rpm == pytest.approx(b.engine_speed_rpm, rel=0.005)
    assert a.clutch1_energy_j == pytest.approx(b.clutch1_energy_j, rel=0.02)
    assert a.clutch2_energy_j == pytest.approx(b.clutch2_energy_j, rel=0.02)
    assert a.gear == b.gear == 2
