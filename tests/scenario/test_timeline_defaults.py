"""A ramp on an input left at "the vehicle's value" starts from that value, not from zero."""

from __future__ import annotations

import pytest

from hil.scenario.model import InputChange
from hil.scenario.timeline import TimelinePlayer
from plant.interface import PlantInputs

S = 1_000_000_000


def test_adhesion_ramp_starts_from_the_vehicle_value() -> None:
    inputs = PlantInputs()
    assert inputs.adhesion is None
    player = TimelinePlayer(
        [InputChange("adhesion", 1 * S, 0.3, ramp_ns=1 * S)], defaults={"adhesion": 0.8}
    )
    player.start(inputs)
    seen = []
    for t in (1.0, 1.5, 2.0, 2.5):
        player.apply(inputs, int(t * S))
        seen.append(inputs.adhesion)
    assert seen[0] == pytest.approx(0.8)
    assert seen[1] == pytest.approx(0.55)
    assert seen[2] == pytest.approx(0.3) and seen[3] == pytest.approx(0.3)
    assert min(seen) >= 0.3  # never a moment without grip
