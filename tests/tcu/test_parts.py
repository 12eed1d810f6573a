"""Small parts alone: rail sequencing with retry, DTC memory, clutch characteristic, signal map,
traction limiter (the reference TCU's share of a whole run is in the profile that
benchmarks/bench_virtual.py prints)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.can.codec import BusDatabase
from hil.errors import MapError
from hil.resources import dbc_dir
from hil.tcu.calibration import TcuCalibration
from hil.tcu.clutch import ClutchModel
from hil.tcu.diagnostics import DtcMemory
from hil.tcu.dtc import Dtc, describe
from hil.tcu.rails import ShaftRails
from hil.tcu.signals import DEFAULT_TCU_MAP, bind_tcu_map, read_tcu_map
from hil.tcu.traction import TractionLimiter
from hil.tcu.values import INPUT_GROUPS, OUTPUT_FIELDS


class _Fork:
    """Forks at 100 mm/s that block at the sync point for ``block_cycles`` (or for ever)."""

    def __init__(self, block_cycles: int | None) -> None:
        self.pos = [0.0, 0.0, 0.0, 0.0]
        self.block = block_cycles
        self.blocked_for = 0

    def step(self, targets: dict[int, float]) -> None:
        for rail, target in targets.items():
            p = self.pos[rail]
            step = max(-1.0, min(1.0, target - p))
            new = p + step
            blocking = self.block is None or self.blocked_for < self.block
            if abs(new) > 3.0 >= abs(p) and abs(target) > 3.0 and blocking:
                self.blocked_for += 1
                new = 3.0 if new > 0 else -3.0
            self.pos[rail] = new


def _drive(rails: ShaftRails, fork: _Fork, gear: int, cycles: int) -> int:
    for i in range(cycles):
        rails.update(gear, fork.pos, i * 10_000_000, True)
        fork.step(dict(zip(rails.rail_ids, rails.targets, strict=True)))
        if rails.engaged_gear == gear:
            return i
    return -1


def test_rails_engage_through_the_interlock(cal: TcuCalibration) -> None:
    rails, fork = ShaftRails(2, cal), _Fork(block_cycles=5)
    assert _drive(rails, fork, 4, 50) > 0 and fork.pos[2] >= cal.rails.engaged_threshold_mm
    assert _drive(rails, fork, 6, 60) > 0
    assert fork.pos[2] == 0.0 and fork.pos[3] <= -cal.rails.engaged_threshold_mm


def test_rails_retry_then_fail(cal: TcuCalibration) -> None:
    rails, fork = ShaftRails(1, cal), _Fork(block_cycles=None)
    withdrawn = 0
    for i in range(400):
        rails.update(3, fork.pos, i * 10_000_000, True)
        fork.step(dict(zip(rails.rail_ids, rails.targets, strict=True)))
        withdrawn += rails.targets[0] == 0.0 and abs(fork.pos[0]) >= 1.0
        if rails.failed_gears:
            break
    assert rails.engaged_gear == 0
    assert withdrawn >= cal.timeouts.sync_retries, "no withdraw-and-retry before giving up"
    assert i * 10 >= (cal.timeouts.sync_retries + 1) * cal.timeouts.sync_ms
    assert rails.failed_gears == {3} and rails.failed_rail == 0
    _drive(rails, fork, 3, 10)  # still asked for: the failed gear is no longer tried
    assert rails.targets[0] == 0.0 and abs(fork.pos[0]) < 1.0


def test_dtc_memory() -> None:
    mem = DtcMemory()
    mem.raise_(Dtc.ENGINE_MSG_LOST, 1)
    mem.raise_(Dtc.CLUTCH1_SLIP, 2)
    assert mem.active_dtc == Dtc.CLUTCH1_SLIP and mem.count == 2
    mem.heal(Dtc.CLUTCH1_SLIP)  # latched: stays
    mem.heal(Dtc.ENGINE_MSG_LOST)
    assert mem.active == [Dtc.CLUTCH1_SLIP] and mem.count == 2
    assert describe(0x0303) == "0x0303 CLUTCH1_SLIP" and describe(0x9999) == "0x9999 unknown"
    assert len({int(c) for c in Dtc}) == len(Dtc)


def test_clutch_characteristic(cal: TcuCalibration) -> None:
    c = ClutchModel(cal)
    assert c.pressure_for(120.0) == pytest.approx(2.8)
    assert c.torque_at(c.pressure_for(300.0)) == pytest.approx(300.0)
    assert c.pressure_for(0.0) == cal.clutch.prefill_bar and c.pressure_for(0.0, False) == 0.0
    assert c.pressure_for(5000.0) == cal.clutch.max_pressure_bar


def test_default_map_covers_every_field() -> None:
    spec = read_tcu_map()
    dbs = {
        "vehicle": BusDatabase.load(dbc_dir() / "vehicle.dbc", e2e=spec.e2e),
        "plant": BusDatabase.load(dbc_dir() / "plant_io.dbc", e2e=spec.e2e),
    }
    bound = bind_tcu_map(spec, dbs)
    sent = {f for m in bound.send for _, f in m.signals}
    assert sent == set(OUTPUT_FIELDS)
    assert set(bound.group_sources) == set(INPUT_GROUPS)
    assert all(len(v) == 1 for v in bound.group_sources.values())


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("ENG_2:", "ENG_9:", "has no message 'ENG_9'"),
        (
            "Clutch1PressureCmd: clutch1_pressure_cmd_bar",
            "Clutch1PressureCmd: nonsense",
            "not a controller output",
        ),
        ("        OilTemp: oil_temp_c\n", "", "'oil_temp_c' is not mapped"),
        ("PaddleDown: paddle_down", "PaddleDown: paddle_up", "already mapped"),
        ("version: 1", "version: 7", "line 14: version: 7 is not supported"),
    ],
)
def test_map_errors(tmp_path: Path, old: str, new: str, message: str) -> None:
    text = DEFAULT_TCU_MAP.read_text()
    assert old in text
    path = tmp_path / "tcu_map.yaml"
    path.write_text(text.replace(old, new))
    with pytest.raises(MapError, match=message) as info:
        spec = read_tcu_map(path)
        dbs = {
            "vehicle": BusDatabase.load(dbc_dir() / "vehicle.dbc", e2e=spec.e2e),
            "plant": BusDatabase.load(dbc_dir() / "plant_io.dbc", e2e=spec.e2e),
        }
        bind_tcu_map(spec, dbs)
    assert str(info.value).startswith(f"{path}: ")


def test_traction_limiter_bounds_torque_while_wheels_spin(cal: TcuCalibration) -> None:
    t = TractionLimiter(cal)
    assert t.update(1.0, 300.0, 300.0, 0.01) == float("inf")
    limits = [t.update(6.0, 300.0, 300.0, 0.01) for _ in range(20)]
    assert t.active and max(limits) <= cal.traction.start_fraction * 300.0
    assert limits[-1] < limits[10], "the bound keeps falling while the wheels spin"
    for _ in range(500):
        t.update(0.0, 200.0, 300.0, 0.01)
    assert not t.active and t.limit_nm == float("inf")
