"""Driver timeline: steps, ramps from the present value, paddle pulses."""

from __future__ import annotations

import pytest

from hil.scenario.loader import load_scenario_text
from hil.scenario.timeline import TimelinePlayer
from plant.interface import PlantInputs

MS = 1_000_000


def play(timeline: str, times_ms: list[int], road: str = "") -> dict[int, PlantInputs]:
    s = load_scenario_text(f"scenario: t\nduration_s: 10\n{road}timeline:\n{timeline}")
    inputs = PlantInputs()
    player = TimelinePlayer(s.changes, s.initial)
    player.start(inputs)
    seen: dict[int, PlantInputs] = {}
    for ms in range(1, max(times_ms) + 1):
        player.apply(inputs, ms * MS)
        if ms in times_ms:
            seen[ms] = PlantInputs(**{f: getattr(inputs, f) for f in PlantInputs.__slots__})
    return seen


def test_steps_ramps_and_paddles() -> None:
    seen = play(
        "  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}\n"
        "  - {at_s: 1.0, pedal_pct: 80, brake_pressure_bar: 0}\n"
        "  - {at_s: 2.0, pedal_pct: 0, ramp_s: 0.5}\n"
        "  - {at_s: 3.0, paddle: up, paddle_hold_s: 0.1}\n",
        [999, 1000, 2000, 2250, 2500, 2600, 3000, 3099, 3100],
        road="road: {grade_pct: 10}\n",
    )
    assert seen[999].selector == 3 and seen[999].brake_pressure_bar == 30
    assert seen[999].pedal_pct == 0 and seen[999].grade_pct == 10
    assert seen[1000].pedal_pct == 80 and seen[1000].brake_pressure_bar == 0
    assert seen[2000].pedal_pct == 80  # a ramp starts from the present value
    assert seen[2250].pedal_pct == pytest.approx(40.0)
    assert seen[2500].pedal_pct == 0 and seen[2600].pedal_pct == 0
    assert seen[3000].paddle_up == 1 and seen[3099].paddle_up == 1 and seen[3100].paddle_up == 0
    assert isinstance(seen[3000].paddle_up, int) and isinstance(seen[999].selector, int)


def test_a_new_step_ends_a_running_ramp() -> None:
    seen = play(
        "  - {at_s: 0.0, pedal_pct: 100}\n"
        "  - {at_s: 1.0, pedal_pct: 0, ramp_s: 2.0}\n"
        "  - {at_s: 1.5, pedal_pct: 60}\n",
        [1250, 1500, 2500],
    )
    assert seen[1250].pedal_pct == pytest.approx(87.5)
    assert seen[1500].pedal_pct == 60 and seen[2500].pedal_pct == 60


def test_selector_starts_in_park() -> None:
    s = load_scenario_text("scenario: t\nduration_s: 1\n")
    assert dict(s.initial)["selector"] == 0
