"""Windowed checks on scripted signals (no bench)."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


def _naive_sample(monitor: CheckMonitor, t_ns: int) -> None:
    """The definition the schedule must match: every check looks at its window every step."""
    for tally in monitor._tallies.values():
        if not tally.start_ns <= t_ns <= tally.end_ns:
            continue
        searching = tally.trigger is not None and tally.triggered_ns is None
        if searching and (tally.trigger_early_ns is not None or not monitor._fires(tally, t_ns)):
            continue
        if t_ns < tally.start_ns:
            continue  # a trigger's skip
        if tally.first_sample_ns is None:
            tally.first_sample_ns = t_ns
        tally.sample(t_ns)


@st.composite
def _check(draw: st.DrawFn) -> str:
    """One windowed check in YAML: a condition or a statistic, a fixed or triggered window."""
    kind = draw(
        st.sampled_from(
            [
                "always: gear > 0",
                "never: gear == 2",
                "eventually: gear == 1",
                "never: tcu_limp_home",
                "measure: gear, stat: max, at_most: 5",
                "measure: tcu_limp_home, stat: mean, at_least: 0",
            ]
        )
    )
    start = draw(st.integers(0, 20))
    text = f"{kind}, from_s: {start / 10}"
    within = draw(st.sampled_from([None, None, None, 1, 50, 1000]))
    if within is None:
        text += f", to_s: {(start + draw(st.integers(1, 20))) / 10}"
    else:
        text += f", within_ms: {within}"
    trigger = draw(st.sampled_from([None, None, None, "tcu_limp_home == 1", "gear >= 2", "gear"]))
    if trigger is not None:
        text += f", after: {trigger}"
        skip = draw(st.sampled_from([0, 1, 30, 300]))
        if skip and within is None:
            text += f", skip_ms: {skip}"
    return text


_RUN_MS = 4100
"""The windows drawn end by 4 s."""
_STEPS = st.lists(
    st.tuples(st.integers(0, 4000), st.sampled_from([0.0, 1.0, 2.0, math.nan])), max_size=12
)


@settings(max_examples=100, deadline=None)
@given(st.lists(_check(), min_size=1, max_size=6), _STEPS, _STEPS)
def test_scheduled_windows_sample_what_every_window_every_step_samples(
    checks: list[str], gear_steps: list[tuple[int, float]], limp_steps: list[tuple[int, float]]
) -> None:
    def signal(steps: list[tuple[int, float]]) -> Callable[[], float]:
        """A step function of the time: 0 until the first change, then each change's value."""
        values = [0.0] * (_RUN_MS + 1)
        for at_ms, value in sorted(steps, key=lambda s: s[0]):
            values[at_ms:] = [value] * (_RUN_MS + 1 - at_ms)
        return lambda: values[clock["ms"]]

    text = f"scenario: t\nduration_s: {_RUN_MS / 1000}\nchecks:\n" + "".join(
        f"  - {{name: c{i}, {c}}}\n" for i, c in enumerate(checks)
    )
    scenario = load_scenario_text(text)
    clock = {"ms": 0}
    getters = {"gear": signal(gear_steps), "tcu_limp_home": signal(limp_steps)}
    scheduled = CheckMonitor(scenario.checks, getters)
    naive = CheckMonitor(scenario.checks, getters)
    for ms in range(1, _RUN_MS + 1):
        clock["ms"] = ms
        scheduled.sample(ms * MS)
        _naive_sample(naive, ms * MS)
    metrics = RunMetrics(0.001)
    assert repr(scheduled.results(metrics)) == repr(naive.results(metrics))
    for name, tally in scheduled._tallies.items():
        assert _counters(tally) == _counters(naive._tallies[name]), name


def _counters(tally: object) -> dict[str, object]:
    return {k: repr(v) for k, v in vars(tally).items() if not callable(v)}
