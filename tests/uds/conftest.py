from __future__ import annotations

from collections.abc import Iterator

import pytest

from hil.tcu.calibration import TcuCalibration, load_calibration
from tests.uds.rig import Rig


@pytest.fixture(scope="session")
def cal() -> TcuCalibration:
    return load_calibration("paper_dsg")


@pytest.fixture()
def rig(request: pytest.FixtureRequest, cal: TcuCalibration) -> Iterator[Rig]:
    r = Rig(request.node.name, cal)
    try:
        yield r
    finally:
        r.close()
