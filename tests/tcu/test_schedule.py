"""Shift schedule: full-load upshifts near 3550 rpm, hysteresis, kickdown, sport, manual."""

from __future__ import annotations

import pytest

from hil.tcu.calibration import TcuCalibration
from hil.tcu.schedule import ShiftSchedule, interp


def test_interp_clamps_and_interpolates() -> None:
    xs, ys = (0.0, 10.0, 20.0), (1.0, 3.0, 2.0)
    assert [interp(x, xs, ys) for x in (-5.0, 0.0, 5.0, 15.0, 25.0)] == [1.0, 1.0, 2.0, 2.5, 2.0]


@pytest.mark.parametrize("gear", [1, 2, 3, 4, 5])
def test_full_load_upshift_near_3550_rpm(cal: TcuCalibration, gear: int) -> None:
    s = ShiftSchedule(cal)
    assert s.engine_rpm(gear, s.upshift_kmh(gear, 100.0)) == pytest.approx(3550.0, abs=10.0)


def test_sixth_at_140_km_h(cal: TcuCalibration) -> None:
    assert ShiftSchedule(cal).upshift_kmh(5, 100.0) == pytest.approx(140.0, abs=1.0)


@pytest.mark.parametrize("pedal", [0.0, 15.0, 35.0, 50.0, 75.0, 90.0, 100.0])
@pytest.mark.parametrize("gear", [1, 2, 3, 4, 5])
def test_no_hunting_after_an_upshift(cal: TcuCalibration, gear: int, pedal: float) -> None:
    s = ShiftSchedule(cal)
    speed = s.upshift_kmh(gear, pedal) + 0.1
    assert s.automatic(gear, pedal, speed, False) == gear + 1
    assert s.automatic(gear + 1, pedal, speed, False) == gear + 1
    down = s.downshift_kmh(gear + 1, pedal) - 0.1
    assert s.automatic(gear + 1, pedal, down, False) == gear
    assert s.automatic(gear, pedal, down, False) == gear


def test_kickdown(cal: TcuCalibration) -> None:
    s = ShiftSchedule(cal)
    assert s.automatic(4, 90.0, 70.0, False) == 4
    assert s.automatic(4, 100.0, 65.0, False) == 3
    assert s.engine_rpm(3, cal.schedule.kickdown_kmh["4-3"]) < 3550.0


def test_sport_shifts_later_but_within_the_rev_limit(cal: TcuCalibration) -> None:
    s = ShiftSchedule(cal)
    for gear in range(1, 6):
        assert s.upshift_kmh(gear, 40.0, True) > s.upshift_kmh(gear, 40.0)
        rpm = s.engine_rpm(gear, s.upshift_kmh(gear, 100.0, True))
        assert rpm <= cal.schedule.manual_max_rpm


def test_manual_paddles_within_limits(cal: TcuCalibration) -> None:
    s = ShiftSchedule(cal)
    assert s.manual(3, True, False, 60.0) == 4
    assert s.manual(3, False, True, 60.0) == 2
    assert s.manual(2, False, True, 60.0) == 2, "would over-rev first gear"
    assert s.manual(4, True, False, 40.0) == 4, "would lug the engine in fifth"
    assert s.manual(2, False, False, s.upshift_kmh(2, 100.0) * 1.4) == 3, "rev limit upshift"
    assert s.manual(3, False, False, 12.0) == 2, "low-speed protection downshift"
