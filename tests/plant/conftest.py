"""Fixtures for the plant tests."""

from __future__ import annotations

import pytest

from plant import VehicleParams, load_vehicle


@pytest.fixture(scope="session")
def paper() -> VehicleParams:
    """The paper's car, loaded once."""
    return load_vehicle("paper_dsg")
