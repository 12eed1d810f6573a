"""Shift quality for each shift type, launches, and downshifts while braking to a stop.

Direct plant <-> controller loop (no CAN: the CAN path is covered by the paper run and the node
tests).  Each shift is measured for time, torque hole at the wheels (how far the wheel torque
falls below the lower of its levels before and after, as a share of the larger), jerk (the
largest change of the car's acceleration over one 10 ms sample) and clutch slip energy, and
checked against the limits below.
"""

from __future__ import annotations

from itertools import pairwise

import pytest

from tests.tcu.harness import DirectLoop
from tests.tcu.metrics import ShiftMetrics, shift_metrics

# (max shift time s, max torque hole, max jerk m/s^3, max slip energy J) per shift type.
# Power-on upshifts hold the hand-over one actuator lag (so the off-going clutch is empty
# before the engine is pulled down) and ramp the intervention in and out: at full load the 1-2
# slips longer (about 9.5 kJ, 0.44 s) for a shallower hole (0.16 instead of 0.28).
# Issue 13: the shaped lock-up (the slip rate fades with the slip before the lock) costs up to
# 50 ms of shift time (0.50 s instead of 0.45 s) and cut the full-load jerks (157 -> 53 m/s^3
# for the 1-2); the wheel torque now includes the synchronisers, so a coasting downshift whose
# preselection drags the car (about -110 Nm) shows that as a hole (0.6 instead of 0.05).
LIMITS = {
    "upshift_power_on": (0.50, 0.55, 250.0, 10000.0),
    "upshift_power_off": (0.60, 0.60, 260.0, 500.0),
    "downshift_power_on": (0.45, 0.60, 150.0, 4000.0),
    "downshift_power_off": (0.35, 0.60, 200.0, 200.0),
}


def _check(m: ShiftMetrics) -> None:
    time_s, hole, jerk, energy = LIMITS[m.kind]
    where = f"{m.from_gear}->{m.to_gear} {m.kind} at {m.start_s:.2f} s"
    assert m.duration_s <= time_s, where
    assert m.torque_hole <= hole, where
    assert m.jerk_max_mps3 <= jerk, where
    assert 0.0 <= m.slip_energy_j <= energy, where


@pytest.fixture(scope="module")
def full_load() -> DirectLoop:
    loop = DirectLoop()
    loop.run(20.0, lambda t, p: (setattr(p, "selector", 3), setattr(p, "pedal_pct", 100.0)))
    return loop


@pytest.fixture(scope="module")
def lift_off() -> DirectLoop:
    def driver(t: float, p) -> None:  # type: ignore[no-untyped-def]
        p.selector = 3
        p.pedal_pct = 60.0 if t < 4.3 else 0.0

    loop = DirectLoop()
    loop.run(9.0, driver)
    return loop


@pytest.fixture(scope="module")
def kickdown() -> DirectLoop:
    def driver(t: float, p) -> None:  # type: ignore[no-untyped-def]
        p.selector = 3
        p.pedal_pct = 30.0 if t < 12.0 else 100.0

    loop = DirectLoop()
    loop.run(14.0, driver)
    return loop


@pytest.fixture(scope="module")
def brake_to_stop() -> DirectLoop:
    def driver(t: float, p) -> None:  # type: ignore[no-untyped-def]
        p.selector = 3
        p.pedal_pct = 70.0 if t < 6.0 else 0.0
        p.brake_pressure_bar = 25.0 if t >= 6.5 else 0.0

    loop = DirectLoop()
    loop.run(16.0, driver)
    return loop


def _of(loop: DirectLoop, kind: str) -> list[ShiftMetrics]:
    return [m for m in shift_metrics(loop.samples, loop.tcu.shift_log) if m.kind == kind]


def test_power_on_upshifts(full_load: DirectLoop) -> None:
    shifts = _of(full_load, "upshift_power_on")
    assert [(m.from_gear, m.to_gear) for m in shifts] == [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6)]
    for m in shifts:
        _check(m)
        # the torque phase hands the torque over: the wheel torque never rises above its level
        # before the shift (no tie-up spike) and ends at the new gear's level
        assert m.torque_max_nm <= 1.05 * m.torque_before_nm
        assert m.torque_after_nm < m.torque_before_nm


def test_power_on_upshift_uses_the_engine_intervention(full_load: DirectLoop) -> None:
    limits = [s for s in full_load.samples if s.mode == "shift" and s.out["iv"] == 1]
    assert limits, "no torque reduction during the inertia phases"
    assert min(float(s.out["req"]) for s in limits) < 0.8 * max(s.engine_torque for s in limits)


def test_power_off_upshift(lift_off: DirectLoop) -> None:
    shifts = _of(lift_off, "upshift_power_off")
    assert shifts, lift_off.tcu.shift_log
    for m in shifts:
        _check(m)
    iv = [s.out["iv"] for s in lift_off.samples if s.mode == "shift" and s.t > 4.5]
    assert 1 not in iv, "a power-off upshift needs no torque reduction"


def test_power_on_downshift_on_kickdown(kickdown: DirectLoop) -> None:
    shifts = _of(kickdown, "downshift_power_on")
    assert [(m.from_gear, m.to_gear) for m in shifts] == [(4, 3)]
    m = shifts[0]
    _check(m)
    assert m.start_s - 12.0 < 0.5, "kickdown answered late"
    assert m.torque_after_nm > 1.4 * m.torque_before_nm


def test_power_off_downshifts_braking_to_a_stop(brake_to_stop: DirectLoop) -> None:
    shifts = _of(brake_to_stop, "downshift_power_off")
    assert [(m.from_gear, m.to_gear) for m in shifts] == [(6, 5), (5, 4), (4, 3), (3, 2), (2, 1)]
    for m in shifts:
        _check(m)
    blips = [s for s in brake_to_stop.samples if s.mode == "shift" and s.out["iv"] == 2]
    assert blips, "power-off downshifts blip the engine (raise intervention)"
    end = brake_to_stop.samples[-1]
    assert end.speed_kmh < 0.1
    assert end.engine_rpm > 650.0, "engine stalled"
    assert brake_to_stop.tcu.mode == "engage" and brake_to_stop.tcu.gear == 1  # creeping, braked


def _launch(grade_pct: float, pedal: float) -> DirectLoop:
    loop = DirectLoop()
    loop.pin.grade_pct = grade_pct

    def driver(t: float, p) -> None:  # type: ignore[no-untyped-def]
        p.selector = 3
        p.pedal_pct = pedal if t >= 1.0 else 0.0
        p.brake_pressure_bar = 0.0 if t >= 1.0 else 40.0

    loop.run(6.0, driver)
    return loop


@pytest.mark.parametrize(("grade", "pedal", "min_speed"), [(0.0, 30.0, 20.0), (10.0, 40.0, 12.0)])
def test_launch(grade: float, pedal: float, min_speed: float) -> None:
    loop = _launch(grade, pedal)
    s = loop.samples
    held = [x for x in s if x.t < 1.0]
    assert max(abs(x.speed_kmh) for x in held) < 0.5, "the car rolled while braked in D"
    assert all(x.mode in ("neutral", "engage") for x in held)
    assert min(x.speed_kmh for x in s if x.t >= 1.0) > -0.5, "rolled back on launch"
    assert s[-1].speed_kmh > min_speed
    locked = [x.t for x in s if x.mode == "drive"]
    assert locked and locked[0] < 4.0, "the launch clutch never locked"
    slipping = [x for x in s if x.mode == "engage" and x.t >= 1.2]
    assert max(x.engine_rpm for x in slipping) < loop.cal.launch.target_rpm[-1] + 300.0
    start = next(x for x in s if x.t >= 1.0)
    lock = next(x for x in s if x.mode == "drive")
    energy = lock.c1_energy - start.c1_energy
    assert 0.0 < energy < (20000.0 if grade else 12000.0)
    jerk = max(abs(b.accel - a.accel) / 0.01 for a, b in pairwise(s) if b.t > 1.0)
    assert jerk < 250.0


def test_creep_with_brake_released() -> None:
    def driver(t: float, p) -> None:  # type: ignore[no-untyped-def]
        p.selector = 3
        p.brake_pressure_bar = 30.0 if t < 1.0 else 0.0

    loop = DirectLoop()
    loop.run(10.0, driver)
    end = loop.samples[-1]
    assert 3.0 < end.speed_kmh < 9.0
    assert 650.0 < end.engine_rpm < 900.0
