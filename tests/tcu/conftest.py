"""Fixtures of the reference-TCU tests: the calibration, a TCU on the bench over CAN, and the
paper's full-throttle run (run once per session: 60 s of virtual time, a few seconds of CPU)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import can
import can.interfaces.virtual
import pytest

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock
from hil.resources import dbc_dir
from hil.tcu.calibration import TcuCalibration, load_calibration
from hil.tcu.node import TcuNode


@pytest.fixture(autouse=True)
def _no_virtual_bus_left_open() -> Iterator[None]:
    before = set(can.interfaces.virtual.channels)
    yield
    left = set(can.interfaces.virtual.channels) - before
    assert not left, f"virtual bus channel(s) left open: {sorted(map(str, left))}"


@pytest.fixture(scope="session")
def cal() -> TcuCalibration:
    return load_calibration("paper_dsg")


@dataclass
class BenchRun:
    """Truth samples (every 10 ms) of a bench run with the reference TCU on CAN."""

    t: list[float]
    speed_kmh: list[float]
    distance_m: list[float]
    accel: list[float]
    gear: list[int]
    node: TcuNode
    bench: Bench
    status: list[tuple[float, float, float, float]]
    """(t, TcuState, ActiveDtc, LimpHome) as the bench received them in TCU_STATUS."""

    def first_time(self, values: list[float], threshold: float) -> float:
        for i, v in enumerate(values):
            if v >= threshold:
                if i == 0:
                    return self.t[0]
                v0 = values[i - 1]
                return self.t[i - 1] + (self.t[i] - self.t[i - 1]) * (threshold - v0) / (v - v0)
        return float("nan")


class TcuOnBench:
    """A bench in virtual time with the reference TCU polled every plant step."""

    def __init__(self, tag: str, cal: TcuCalibration, *, add_node: bool = True) -> None:
        self.bench = Bench(BenchConfig(run_tag=tag), VirtualClock())
        self.buses = {
            name: can.Bus(
                interface="virtual",
                channel=self.bench.bus_specs[name].channel,
                receive_own_messages=False,
            )
            for name in ("vehicle", "plant")
        }
        self.node = TcuNode(
            self.buses,
            vehicle_dbc=dbc_dir() / "vehicle.dbc",
            plant_dbc=dbc_dir() / "plant_io.dbc",
            calibration=cal,
        )
        if add_node:
            self.bench.add_node(self.node)

    def close(self) -> None:
        for bus in self.buses.values():
            bus.shutdown()
        self.bench.close()


def run_on_bench(tag: str, cal: TcuCalibration, seconds: float, pedal: float = 100.0) -> BenchRun:
    rig = TcuOnBench(tag, cal)
    run = BenchRun([], [], [], [], [], rig.node, rig.bench, [])

    def observe(bench: Bench, now_ns: int) -> None:
        tr = bench.plant.truth
        run.t.append(now_ns / 1e9)
        run.speed_kmh.append(tr.vehicle_speed_mps * 3.6)
        run.distance_m.append(tr.distance_m)
        run.accel.append(tr.vehicle_accel_mps2)
        run.gear.append(tr.gear)
        obs = bench.observed
        run.status.append(
            (now_ns / 1e9, obs["tcu_state"], obs["tcu_active_dtc"], obs["tcu_limp_home"])
        )

    rig.bench.add_observer(10_000_000, observe)
    rig.bench.inputs.selector = 3
    rig.bench.inputs.pedal_pct = pedal
    try:
        rig.bench.run(int(seconds * 1e9))
    finally:
        rig.close()
    return run


@pytest.fixture(scope="session")
def paper_run(cal: TcuCalibration) -> BenchRun:
    return run_on_bench("tcu-paper", cal, 60.0)
