"""Synchroniser phases with a force profile (issue 28, item 2): no phase change is a torque step.

A preselection of 3rd on a car cruising in 2nd, the odd shaft at rest and every drag and road
load off, so the cone alone changes the slip.  The phases: fork travel to the sync point (no
torque), the cone's torque building at ``R_u`` to its capacity ``C``, the speed
synchronisation at ``C``, the release at ``R_d`` ahead of the synchronisation (the torque that
takes the slip to zero on that ramp, ``sqrt(2·R_d·j·|Δω|)``), the blocker releasing, the sleeve
indexing and the dogs going in.  The slip obeys ``d|Δω|/dt = -T/j_eff`` with ``j_eff`` the shaft
against the wheel side (``1/j_eff = 1/j + n²/J_wheel``), so the trapezoid is closed-form: the
plateau removes what the ramps do not, ``t_p = (j_eff·|Δω| - C²/(2R_u) - C²·j_eff/(2R_d·j))/C``,
and the synchronisation takes ``C/R_u + t_p + C·j_eff/(R_d·j)`` after the cone's contact.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import pytest
from plant_helpers import without_drags

from plant import Plant, PlantInputs, VehicleParams

RPM = 30.0 / math.pi


def _quiet(p: VehicleParams, rise: float | None, release: float | None) -> VehicleParams:
    p = without_drags(p)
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
        synchronisers=replace(
            p.synchronisers, cone_rise_nm_per_s=rise, cone_release_nm_per_s=release
        ),
    )


def _preselect_third(
    p: VehicleParams, seconds: float = 0.4
) -> tuple[Plant, list[tuple[float, ...]]]:
    """(time, cone torque on the shaft, its reaction at the wheels, slip rad/s, fork mm, gear)."""
    plant = Plant(p)
    plant.set_initial_speed(20.0, 2)
    # the engine's torque held at 0 (a type-2 intervention lifts its drag): the car coasts
    inputs = PlantInputs(
        rail3_target_mm=-8.0,
        clutch2_pressure_cmd_bar=12.0,
        engine_intervention=2,
        engine_torque_request_nm=0.0,
    )
    n3 = p.overall_ratio(3)
    rows: list[tuple[float, ...]] = []
    inputs.rail1_target_mm = 8.0
    for _ in range(round(seconds / plant.dt_s)):
        plant.step(inputs)
        tr = plant.truth
        slip = abs(tr.shaft1_speed_rpm - n3 * tr.vehicle_speed_mps / p.body.wheel_radius_m * RPM)
        rows.append(
            (
                tr.time_s,
                -tr.synchro_torque_nm / n3,
                tr.synchro_torque_nm,
                slip / RPM,
                tr.rail1_position_mm,
                tr.shaft1_gear,
            )
        )
    return plant, rows


def _trapezoid(p: VehicleParams, rise: float, release: float) -> tuple[float, float, float]:
    """Closed form: (the plateau's length, the synchronisation's length, j_eff)."""
    j = p.gearbox.shaft1_inertia_kgm2
    n2, n3 = p.overall_ratio(2), p.overall_ratio(3)
    wheel = (
        p.body.rotating_mass_factor * p.body.mass_kg * p.body.wheel_radius_m**2
        + p.body.driven_wheel_inertia_kgm2
        + p.gear_efficiency(2) * n2 * n2 * (p.engine.inertia_kgm2 + p.gearbox.shaft2_inertia_kgm2)
    )
    j_eff = 1.0 / (1.0 / j + n3 * n3 / wheel)
    dw = n3 * 20.0 / 3.6 / p.body.wheel_radius_m  # the odd shaft starts at rest
    cap = p.synchronisers.cone_torque_nm
    plateau = (j_eff * dw - cap * cap / (2 * rise) - cap * cap * j_eff / (2 * release * j)) / cap
    return plateau, cap / rise + plateau + cap * j_eff / (release * j), j_eff


@pytest.mark.parametrize(("rise", "release"), [(400.0, 400.0), (1000.0, 250.0)])
def test_the_cone_torque_is_the_closed_form_trapezoid(
    paper: VehicleParams, rise: float, release: float
) -> None:
    p = _quiet(paper, rise, release)
    _, rows = _preselect_third(p)
    cap = p.synchronisers.cone_torque_nm
    contact = next(t for t, tc, *_ in rows if tc > 0.0) - 0.001  # the step it touched the cone
    plateau, sync_s, j_eff = _trapezoid(p, rise, release)
    assert plateau > 0.02  # the synchronisation reaches the cone's capacity
    j = p.gearbox.shaft1_inertia_kgm2
    top = cap / rise
    for t, tc, _, _, _, _ in rows:
        u = t - contact
        if u <= 0.0 or u >= sync_s - 0.002:
            continue
        if u < top:
            want = rise * u
        elif u < top + plateau:
            want = cap
        else:
            want = release * j / j_eff * (sync_s - u)
        assert tc == pytest.approx(want, abs=0.02 * cap), u
    # the synchronisation ends when the closed form says: the slip is gone and the torque too
    done = next(t for t, tc, _, slip, _, _ in rows if t > contact + top and slip < 0.01)
    assert done - contact == pytest.approx(sync_s, abs=0.003)
    # the fork goes through the blocker, indexes and engages the gear
    assert rows[-1][4] == pytest.approx(8.0) and rows[-1][5] == 3


def test_no_phase_change_is_a_step_in_wheel_torque(paper: VehicleParams) -> None:
    """Every step's change of the cones' wheel torque stays within the profile's rate (n·R·dt),
    from the fork's contact to the dogs (and with the default profile of the paper's car)."""
    shipped = paper.synchronisers
    assert shipped.cone_rise_nm_per_s is not None and shipped.cone_release_nm_per_s is not None
    profiles = ((400.0, 400.0), (1000.0, 250.0))
    for rise, release in (*profiles, (shipped.cone_rise_nm_per_s, shipped.cone_release_nm_per_s)):
        p = _quiet(paper, rise, release)
        _, rows = _preselect_third(p)
        n3 = p.overall_ratio(3)
        rate = max(rise, release)
        worst = max(abs(b[2] - a[2]) for a, b in itertools.pairwise(rows))
        assert worst <= n3 * rate * 0.001 * 1.1, (rise, release, worst)
        assert rows[-1][5] == 3


def test_without_a_profile_the_cone_grips_and_lets_go_at_once(paper: VehicleParams) -> None:
    """The rates null: full capacity on contact, and the torque gone at the synchronisation,
    a step of about n·C at the wheels each time (what the profile is there to avoid)."""
    p = _quiet(paper, None, None)
    _, rows = _preselect_third(p)
    n3 = p.overall_ratio(3)
    cap = p.synchronisers.cone_torque_nm
    steps = sorted(abs(b[2] - a[2]) for a, b in itertools.pairwise(rows))
    assert steps[-1] == pytest.approx(n3 * cap)  # the grip
    assert steps[-2] > 0.5 * n3 * cap  # the let-go (the rest of it the step before)
    assert rows[-1][5] == 3


def test_the_synchronisation_time_against_the_cones_capacity(paper: VehicleParams) -> None:
    """Halving the cone's capacity lengthens the plateau as the closed form says."""
    for cap in (30.0, 20.0):
        p = _quiet(paper, 400.0, 400.0)
        p = replace(p, synchronisers=replace(p.synchronisers, cone_torque_nm=cap))
        _, rows = _preselect_third(p, 0.5)
        contact = next(t for t, tc, *_ in rows if tc > 0.0) - 0.001
        _, sync_s, _ = _trapezoid(p, 400.0, 400.0)
        done = next(t for t, tc, _, slip, _, _ in rows if t > contact + 0.05 and slip < 0.01)
        assert done - contact == pytest.approx(sync_s, abs=0.003), cap


def test_a_failing_synchroniser_still_blocks(paper: VehicleParams) -> None:
    """The fault the scenarios use: the blocker never releases, the fork stays at the sync
    point and the gear never engages, whatever the profile."""
    p = _quiet(paper, 400.0, 400.0)
    plant = Plant(p)
    plant.set_initial_speed(20.0, 2)
    plant.faults.sync_fail_rails = frozenset({1})
    inputs = PlantInputs(rail3_target_mm=-8.0, clutch2_pressure_cmd_bar=12.0, rail1_target_mm=8.0)
    for _ in range(1000):
        plant.step(inputs)
    assert plant.truth.shaft1_gear == 0
    assert plant.truth.rail1_position_mm == pytest.approx(p.synchronisers.sync_point_mm)
