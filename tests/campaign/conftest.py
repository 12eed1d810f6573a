"""Fixtures of the campaign tests: a short base scenario, a campaign writer, a LocalCluster.

Variants are 2 s runs (a launch from rest, optionally on a grade), so a campaign of 4 variants
costs about a second of worker time; one 2-worker LocalCluster serves a whole test module.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

BASE = """\
scenario: short_launch
description: a 2 s launch from rest, the campaign tests' base
duration_s: 2
road: {grade_pct: 0}
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.3, brake_pressure_bar: 0}
  - {at_s: 0.4, pedal_pct: 40}
faults:
  - can: stop
    message: TCU_CLUTCH_CMD
    start_s: 1.8
    duration_s: 0.1
    label: clutch commands lost
checks:
  - name: moving
    metric: vmax_kmh
    at_least: 2
  - name: no roll-back
    measure: speed_kmh
    stat: min
    unit: km/h
    at_least: -0.5
"""

GRID = """\
campaign: pedal_grade
description: pedal x grade on the short launch
base: base.yaml
seed: 7
parameters:
  pedal:
    path: timeline[2].pedal_pct
    values: [10, 60]
  grade:
    path: road.grade_pct
    values: [0, 25]
design: grid
report:
  worst: 1
  metrics: [vmax_kmh]
"""


@pytest.fixture
def campaign_dir(tmp_path: Path) -> Path:
    """A folder with the base scenario ``base.yaml``."""
    (tmp_path / "base.yaml").write_text(BASE, encoding="utf-8")
    return tmp_path


@pytest.fixture
def write_campaign(campaign_dir: Path) -> Callable[..., Path]:
    """Write a campaign file (dedented) beside base.yaml; returns its path."""

    def write(text: str = GRID, name: str = "c.yaml") -> Path:
        path = campaign_dir / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    """A 2-worker LocalCluster made the way ``hil campaign`` makes it, per test module."""
    from hil.campaign import dask_client

    with dask_client(workers=2) as c:
        yield c
