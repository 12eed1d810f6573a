"""The shipped campaigns load (every parameter's ends make valid scenarios) from where the
package finds them, and stay small enough for two cores."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.campaign import load_campaign
from hil.resources import campaigns_dir

SHIPPED = sorted(campaigns_dir().glob("*.yaml"))


def test_three_campaigns_ship() -> None:
    assert {p.stem for p in SHIPPED} >= {
        "hill_start",
        "clutch_loss_1_2_shift",
        "shift_points_0_100",
    }


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_campaign_loads_and_sizes(path: Path) -> None:
    campaign = load_campaign(path)
    size = campaign.design.count if campaign.design else campaign.search.budget  # type: ignore[union-attr]
    assert size <= 60  # minutes on 2 cores
    bigger = load_campaign(path, budget=4 * size)
    big = bigger.design.count if bigger.design else bigger.search.budget  # type: ignore[union-attr]
    assert big > size
