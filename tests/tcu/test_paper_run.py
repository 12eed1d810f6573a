"""The paper's run over CAN: 60 s full-throttle standing start, selector D from t = 0.

The bench steps the plant in virtual time and talks to the reference TCU only through frames;
the figures are those of the paper (CONAT 2010, Table 3 and text) with the issue's tolerances.
"""

from __future__ import annotations

import pytest

from tests.tcu.conftest import BenchRun


def test_peak_first_gear_acceleration(paper_run: BenchRun) -> None:
    peak = max(a for a, g in zip(paper_run.accel, paper_run.gear, strict=True) if g == 1)
    assert peak == pytest.approx(7.6, abs=0.2)


def test_quarter_mile_and_kilometre(paper_run: BenchRun) -> None:
    assert paper_run.first_time(paper_run.distance_m, 400.0) == pytest.approx(15.07, abs=0.4)
    assert paper_run.first_time(paper_run.distance_m, 1000.0) == pytest.approx(28.09, abs=0.6)


def test_top_speed_after_60_s(paper_run: BenchRun) -> None:
    assert max(paper_run.speed_kmh) == pytest.approx(207.5, abs=3.0)


def test_zero_to_100(paper_run: BenchRun) -> None:
    assert 6.6 <= paper_run.first_time(paper_run.speed_kmh, 100.0) <= 8.1


def test_sixth_gear_engaged_near_140(paper_run: BenchRun) -> None:
    i = paper_run.gear.index(6)
    assert paper_run.speed_kmh[i] == pytest.approx(140.0, abs=10.0)


def test_upshifts_near_3550_rpm(paper_run: BenchRun, cal) -> None:  # type: ignore[no-untyped-def]
    log = paper_run.node.controller.shift_log
    assert [(f, t) for _, f, t, _, _ in log] == [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6)]
    for start_ns, frm, _, kind, _ in log:
        i = round(start_ns / 1e7) - 1
        speed = paper_run.speed_kmh[i]
        rpm = (
            speed
            / 3.6
            / cal.gearbox.wheel_radius_m
            * 60
            / (2 * 3.14159265)
            * (cal.gearbox.overall_ratio(frm))
        )
        assert rpm == pytest.approx(3550.0, abs=150.0), (frm, rpm)
        assert kind == "upshift_power_on"


def test_no_fault_and_normal_state_on_can(paper_run: BenchRun) -> None:
    assert paper_run.node.controller.diagnostics.memory.count == 0
    late = [s for s in paper_run.status if s[0] > 1.0]
    assert all(state == 1 and dtc == 0 and limp == 0 for _, state, dtc, limp in late)
    counts = paper_run.node.frame_counts
    for bus in ("vehicle", "plant"):
        assert counts[bus]["rejected"] == {}
        assert counts[bus]["sent"] > 0
    assert paper_run.bench.rx_counts()["plant"]["rejected"] == {}
