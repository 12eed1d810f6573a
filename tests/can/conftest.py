"""Fixtures of the CAN-layer tests: the default DBCs, the Motorola/signed test DBC, and a guard
that fails any test leaving a virtual bus open (as python-can's own test suite does)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import can.interfaces.virtual
import pytest

from hil.can.codec import BusDatabase
from hil.resources import dbc_dir
from tests.can.support import FILES


@pytest.fixture(autouse=True)
def _no_virtual_bus_left_open() -> Iterator[None]:
    before = set(can.interfaces.virtual.channels)
    yield
    left = set(can.interfaces.virtual.channels) - before
    assert not left, f"virtual bus channel(s) left open: {sorted(map(str, left))}"


@pytest.fixture(scope="session")
def files_dir() -> Path:
    return FILES


@pytest.fixture(scope="session")
def vehicle_db() -> BusDatabase:
    return BusDatabase.load(dbc_dir() / "vehicle.dbc")


@pytest.fixture(scope="session")
def plant_db() -> BusDatabase:
    return BusDatabase.load(dbc_dir() / "plant_io.dbc")


@pytest.fixture(scope="session")
def motorola_db() -> BusDatabase:
    return BusDatabase.load(FILES / "motorola.dbc")
