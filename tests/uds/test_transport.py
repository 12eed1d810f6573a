"""hil.uds.transport: building a link costs no wall time (issue 27)."""

from __future__ import annotations

import time

import pytest

from hil.uds.addressing import DEFAULT_ADDRESSING
from hil.uds.transport import IsoTpLink


def test_building_an_iso_tp_link_does_not_sleep(monkeypatch: pytest.MonkeyPatch) -> None:
    """can-isotp checks its ``wait_func`` by calling it with 1 ms; the links' does not sleep
    (the reference TCU built two such links, 4 ms of every run's start)."""
    slept: list[float] = []
    monkeypatch.setattr(time, "sleep", slept.append)
    for role in ("server", "tester"):
        link = IsoTpLink(DEFAULT_ADDRESSING, lambda msg: None, lambda: 0, role=role)
        link.step()
    assert slept == []
