"""Streaming metrics on synthetic plant data with known answers."""

from __future__ import annotations

import math
import tracemalloc

import pytest

from hil.scenario.metrics import RunMetrics, metric_info
from plant.interface import Truth

DT = 0.001


def drive(metrics: RunMetrics, n: int, fill, target=lambda t: math.nan, pedal=lambda t: 100.0):
    """Feed ``n`` steps; ``fill(truth, t)`` sets the truth fields at time t."""
    truth = Truth()
    for i in range(1, n + 1):
        t = i * DT
        truth.time_s = t
        fill(truth, t)
        metrics.sample(truth, pedal(t), target(t))
    metrics.finish()
    return truth


def test_standing_start_times_match_constant_acceleration() -> None:
    a, t0 = 2.5, 1.0

    def fill(tr: Truth, t: float) -> None:
        tau = max(0.0, t - t0)
        tr.vehicle_speed_mps = a * tau
        tr.vehicle_accel_mps2 = a if t > t0 else 0.0
        tr.distance_m = 0.5 * a * tau * tau

    m = RunMetrics(DT)
    drive(m, 30_000, fill, pedal=lambda t: 100.0 if t >= t0 else 0.0)
    assert m.value("launch_time_s") == pytest.approx(t0, abs=DT)
    assert m.value("t_0_100_kmh_s") == pytest.approx(100 / 3.6 / a, abs=2e-3)
    assert m.value("t_0_400_m_s") == pytest.approx(math.sqrt(2 * 400 / a), abs=2e-3)
    assert m.value("t_0_1000_m_s") == pytest.approx(math.sqrt(2 * 1000 / a), abs=2e-3)
    assert m.value("peak_accel_mps2") == pytest.approx(a, rel=1e-9)
    assert m.value("vmax_kmh") == pytest.approx(a * (30.0 - t0) * 3.6, rel=1e-9)
    assert m.value("distance_m") == pytest.approx(0.5 * a * 29.0**2, rel=1e-9)


def test_a_moving_start_is_no_standing_start() -> None:
    def fill(tr: Truth, t: float) -> None:
        tr.vehicle_speed_mps = 20.0 + t
        tr.distance_m = 20.0 * t

    m = RunMetrics(DT)
    drive(m, 20_000, fill)
    assert m.value("t_0_100_kmh_s") is None and m.value("launch_time_s") is None


def _shift_profile(tr: Truth, t: float) -> None:
    tr.vehicle_speed_mps = 10.0
    tr.shaft1_gear = 1
    tr.clutch1_locked = 1 if t < 2.1 else 0
    tr.shaft2_gear = 2 if t >= 1.5 else 0
    tr.clutch2_locked = 1 if t >= 2.3 else 0
    tr.gear = 1 if t < 2.2 else 2
    tr.vehicle_accel_mps2 = 3.0 if t < 2.1 else 1.0
    tr.wheel_torque_nm = 1000.0 if t < 2.1 else (200.0 if t < 2.2 else 600.0)
    tr.clutch1_energy_j = 100.0
    tr.clutch2_energy_j = min(500.0, max(0.0, (t - 2.0) / 0.3 * 500.0))


def test_a_shift_is_timed_from_the_request_to_the_oncoming_lock() -> None:
    m = RunMetrics(DT)
    drive(m, 3000, _shift_profile, target=lambda t: 1.0 if t < 2.0 else 2.0)
    assert len(m.shifts) == 1
    s = m.shifts[0]
    assert (s.from_gear, s.to_gear) == (1, 2)
    assert s.start_s == pytest.approx(2.0, abs=DT / 2)
    assert s.duration_s == pytest.approx(0.3, abs=DT * 1.5)
    assert s.speed_kmh == pytest.approx(36.0)
    # hole: below the lower of pre (1000) and post (600) levels, down to 200
    assert s.torque_hole_nm == pytest.approx(400.0, abs=0.5)
    assert s.torque_hole_pct == pytest.approx(400.0 / 600.0 * 100.0, abs=0.1)
    # a first-order 10 Hz low-pass turns a -2 m/s2 step into -2 / (tau + dt) m/s3 at most
    tau = 1.0 / (2 * math.pi * 10.0)
    assert s.peak_jerk == pytest.approx(2.0 / (tau + DT), rel=1e-6)
    assert s.slip_energy_j == pytest.approx((0.0, 500.0), abs=2.0)
    assert m.value("max_shift_slip_energy_kj") == pytest.approx(0.5, abs=0.002)
    assert m.value("gear_2_time_s") == pytest.approx(2.2, abs=DT)
    assert m.value("gear_2_speed_kmh") == pytest.approx(36.0)
    record = m.results()["shifts"][0]
    assert set(record) >= {"from", "to", "start_s", "duration_s", "speed_kmh"}


def test_superseded_and_unfinished_shifts_are_incomplete() -> None:
    def target(t: float) -> float:
        if t < 1.0:
            return math.nan  # TCU status not valid yet
        if t < 2.0:
            return 1.0
        if t < 2.1:
            return 2.0  # superseded at 2.1 before clutch 2 locks
        return 3.0  # never completes (clutch 1 never locks on gear 3)

    def fill(tr: Truth, t: float) -> None:
        tr.shaft1_gear = 1
        tr.clutch1_locked = 1

    m = RunMetrics(DT)
    drive(m, 3000, fill, target=target)
    assert [(s.from_gear, s.to_gear, s.duration_s) for s in m.shifts] == [
        (1, 2, None),
        (2, 3, None),
    ]
    assert m.value("shift_count") == 2
    assert m.value("shift_count", "1-2") == 1
    assert m.value("shift_count", "down") == 0
    assert m.value("incomplete_shift_count") == 2
    assert m.value("max_shift_duration_s") is None  # only completed shifts count
    assert m.value("upshift_count") == 2


def test_launch_is_not_a_shift_and_temperatures_peak() -> None:
    def fill(tr: Truth, t: float) -> None:
        tr.clutch1_temp_c = 80.0 + 100.0 * math.sin(math.pi * t / 2.0)
        tr.clutch2_temp_c = 90.0

    m = RunMetrics(DT)
    drive(m, 2000, fill, target=lambda t: 0.0 if t < 0.5 else 1.0)
    assert m.shifts == []
    assert m.value("clutch1_peak_temp_c") == pytest.approx(180.0, abs=1e-3)
    assert m.value("clutch_peak_temp_c") == pytest.approx(180.0, abs=1e-3)
    assert m.results()["shift_count"] == 0


def test_metric_catalog_knows_gear_metrics_and_units() -> None:
    assert metric_info("gear_6_speed_kmh").unit == "km/h"  # type: ignore[union-attr]
    assert metric_info("gear_7_speed_kmh") is None
    assert metric_info("peak_accel_mps2").unit == "m/s2"  # type: ignore[union-attr]


def test_memory_does_not_grow_with_run_length() -> None:
    def fill(tr: Truth, t: float) -> None:
        tr.vehicle_speed_mps = 30.0 + math.sin(t)
        tr.vehicle_accel_mps2 = math.cos(t)
        tr.distance_m = 30.0 * t
        tr.wheel_torque_nm = 500.0 * math.cos(t)

    m = RunMetrics(DT)
    truth = Truth()
    tracemalloc.start()
    try:
        for i in range(1, 20_001):
            truth.time_s = i * DT
            fill(truth, truth.time_s)
            m.sample(truth, 50.0, 4.0)
        before, _ = tracemalloc.get_traced_memory()
        for i in range(20_001, 220_001):
            truth.time_s = i * DT
            fill(truth, truth.time_s)
            m.sample(truth, 50.0, 4.0)
        after, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert after - before < 4096


def _launch_profile(clunk_nm: float):
    """A launch at 1 s: the clutch slips until 2 s, then locks; the wheel torque falls by
    ``clunk_nm`` in the sample after the lock; the acceleration follows the torque."""

    def fill(tr: Truth, t: float) -> None:
        tr.shaft1_gear = 1
        moving = t > 1.0
        tr.vehicle_speed_mps = (t - 1.0) * 2.0 if moving else 0.0
        locked = t >= 2.0
        tr.clutch1_locked = 1 if locked else 0
        torque = 900.0 if moving else 0.0
        if t > 2.0005:  # the sample after the lock's
            torque -= clunk_nm
        tr.wheel_torque_nm = torque
        tr.vehicle_accel_mps2 = torque / 400.0
        tr.clutch1_energy_j = 5000.0 * min(max(t - 1.0, 0.0), 1.0)

    return fill


def test_a_launch_is_judged_from_pedal_to_settled_lock_up() -> None:
    m = RunMetrics(DT)
    drive(m, 4000, _launch_profile(200.0), pedal=lambda t: 40.0 if t >= 1.0 else 0.0)
    assert m.value("launch_time_s") == pytest.approx(1.0, abs=DT)
    assert m.value("launch_time_to_lock_s") == pytest.approx(1.0, abs=DT)
    assert m.value("launch_lockup_step_nm") == pytest.approx(200.0)
    # the 0.5 m/s2 step through the 10 Hz filter: far above the shift limit
    assert m.value("launch_peak_jerk_mps3") > 25.0
    settle = m.value("launch_settle_s")
    assert settle is not None and 1.05 < settle < 2.0
    assert m.value("launch_slip_energy_kj") == pytest.approx(5.0, rel=1e-3)


def test_a_smooth_lock_up_has_no_step_and_little_jerk() -> None:
    m = RunMetrics(DT)
    drive(m, 4000, _launch_profile(0.0), pedal=lambda t: 40.0 if t >= 1.0 else 0.0)
    assert m.value("launch_lockup_step_nm") == pytest.approx(0.0)
    assert m.value("launch_settle_s") == pytest.approx(1.05, abs=2 * DT)


def test_a_launch_that_never_locks_has_no_lock_figures() -> None:
    def fill(tr: Truth, t: float) -> None:
        _launch_profile(0.0)(tr, t)
        tr.clutch1_locked = 0

    m = RunMetrics(DT)
    drive(m, 4000, fill, pedal=lambda t: 40.0 if t >= 1.0 else 0.0)
    assert m.value("launch_time_s") == pytest.approx(1.0, abs=DT)
    for name in ("launch_time_to_lock_s", "launch_settle_s", "launch_peak_jerk_mps3"):
        assert m.value(name) is None, name
        assert metric_info(name) is not None
