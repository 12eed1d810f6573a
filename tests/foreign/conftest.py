"""Fixtures of the foreign-DBC tests: the example's paths and its compiled DBCs, and the guard
that fails a test leaving a virtual bus open."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import can.interfaces.virtual
import pytest

from hil.can.codec import BusDatabase
from hil.resources import dbc_dir
from hil.signal_map import SignalMap, load_signal_map

FOREIGN = dbc_dir() / "foreign"
FOREIGN_MAP = FOREIGN / "mqb_map.yaml"
FOREIGN_TCU_MAP = FOREIGN / "mqb_tcu_map.yaml"


@pytest.fixture(autouse=True)
def _no_virtual_bus_left_open() -> Iterator[None]:
    before = set(can.interfaces.virtual.channels)
    yield
    left = set(can.interfaces.virtual.channels) - before
    assert not left, f"virtual bus channel(s) left open: {sorted(map(str, left))}"


@pytest.fixture(scope="session")
def foreign_map() -> SignalMap:
    return load_signal_map(FOREIGN_MAP)


@pytest.fixture(scope="session")
def mechatronik_db(foreign_map: SignalMap) -> BusDatabase:
    return foreign_map.buses["plant"].db


@pytest.fixture(scope="session")
def foreign_dir() -> Path:
    return FOREIGN
