"""Windowed checks on scripted signals (no bench)."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from hil.scenario.checks import CheckMonitor
from hil.scenario.loader import load_scenario_text
from hil.scenario.measurements import Measurement
from hil.scenario.metrics import RunMetrics

MS = 1_000_000


def run_checks(
    checks_yaml: str, signals: dict[str, Callable[[float], float]], duration_s: float = 5.0
) -> dict[str, Measurement]:
    """Load the checks into a scenario, drive them with ``signals(t)`` every ms."""
    text = (
        f"scenario: t\nduration_s: {duration_s}\nfaults:\n"
        "  - {can: stop, message: ESP_WHEELS, start_s: 1.0, duration_s: 1.0, label: f}\n"
        f"checks:\n{checks_yaml}"
    )
    scenario = load_scenario_text(text)
    clock = {"t": 0.0}
    getters = {name: (lambda f=f: f(clock["t"])) for name, f in signals.items()}
    monitor = CheckMonitor(scenario.checks, getters)
    steps = int(duration_s * 1000)
    for i in range(1, steps + 1):
        clock["t"] = i / 1000
        monitor.sample(i * MS)
    return {m.name: m for m in monitor.results(RunMetrics(0.001))}


def test_always_never_eventually_over_windows() -> None:
    gear = lambda t: 3.0 if 2.0 <= t < 4.0 else 2.0  # noqa: E731
    r = run_checks(
        "  - {name: a, always: gear == 3, from_s: 2.0, to_s: 3.999}\n"
        "  - {name: b, always: gear == 3, from_s: 1.9, to_s: 3.0}\n"
        "  - {name: c, never: gear == 3, from_s: 4.0}\n"
        "  - {name: d, never: gear == 3}\n"
        "  - {name: e, eventually: gear == 3, from_s: 3.0}\n"
        "  - {name: f, eventually: gear == 3, from_s: 4.0}\n",
        {"gear": gear},
    )
    assert r["a"].passed and r["a"].value == 1.0
    assert not r["b"].passed and "false at 1.900 s" in r["b"].detail
    assert r["c"].passed
    assert not r["d"].passed and r["d"].value == pytest.approx(2000 / 5000)
    assert r["e"].passed and r["e"].value == pytest.approx(3.0)
    assert not r["f"].passed and r["f"].value is None


def test_latency_after_a_fault_and_after_a_trigger() -> None:
    dtc = lambda t: 260.0 if t >= 1.042 else (math.nan if t < 0.5 else 0.0)  # noqa: E731
    temp = lambda t: 250.0 + 20.0 * t  # 300 degC at 2.5 s  # noqa: E731
    flag = lambda t: 1.0 if t >= 2.6 else 0.0  # noqa: E731
    r = run_checks(
        "  - {name: fast, dtc: WHEEL_SPEED_MSG_LOST, after_fault: f, within_ms: 50}\n"
        "  - {name: slow, dtc: WHEEL_SPEED_MSG_LOST, after_fault: f, within_ms: 40}\n"
        "  - {name: trig, eventually: tcu_limp_home == 1, after: sensors.clutch1_temp_c > 300,"
        " within_ms: 200}\n"
        "  - {name: late, eventually: tcu_limp_home == 1, after: sensors.clutch1_temp_c > 300,"
        " within_ms: 50}\n"
        "  - {name: never, eventually: tcu_limp_home == 1, after: sensors.clutch1_temp_c > 900}\n",
        {"tcu_active_dtc": dtc, "sensors.clutch1_temp_c": temp, "tcu_limp_home": flag},
    )
    assert r["fast"].passed and r["fast"].value == pytest.approx(42.0) and r["fast"].unit == "ms"
    assert not r["slow"].passed
    assert r["trig"].passed and r["trig"].value == pytest.approx(100.0, abs=1.01)
    assert not r["late"].passed
    assert not r["never"].passed and "never became true" in r["never"].detail


def test_during_fault_with_skip_and_statistics() -> None:
    speed = lambda t: 10.0 * t  # noqa: E731
    r = run_checks(
        "  - {name: held, always: speed_kmh < 20.001, during_fault: f, skip_ms: 0}\n"
        "  - {name: mean, measure: speed_kmh, stat: mean, from_s: 1.0, to_s: 3.0,"
        " within: {target: 20, tolerance: 0.01}}\n"
        "  - {name: range, measure: speed_kmh, stat: range, during_fault: f, skip_ms: 500,"
        " at_most: 5.0}\n"
        "  - {name: first, measure: speed_kmh, stat: first, from_s: 2.0, equals: 20}\n"
        "  - {name: min, measure: speed_kmh, stat: min, at_least: 0.01}\n",
        {"speed_kmh": speed},
    )
    assert r["held"].passed  # the fault window [1, 2] s
    assert r["mean"].passed and r["mean"].value == pytest.approx(20.0)
    assert r["range"].passed and r["range"].value == pytest.approx(5.0)
    assert r["first"].passed
    assert r["min"].passed and r["min"].value == pytest.approx(0.01)


def test_a_measure_of_a_never_valid_signal_fails() -> None:
    r = run_checks(
        "  - {name: m, measure: tcu_gear_target, stat: max, at_most: 10}\n",
        {"tcu_gear_target": lambda t: math.nan},
    )
    assert not r["m"].passed and r["m"].value is None
