"""What the issue asks of replay: feeding the bench's side of a recorded run to a TCU alone
reproduces what that TCU did.  The reference TCU is deterministic, so replaying the sensor
frames (``only="tx"``) of a run with it must make a fresh one send the very frames it sent."""

from __future__ import annotations

from pathlib import Path

import can

import hil.tcu.calibration as calibration_module
import hil.tcu.node as node_module
from hil.bench import Bench, BenchConfig
from hil.can.channels import BusSpec, open_bus
from hil.clock import VirtualClock
from hil.recorder import CanRecorder
from hil.replay import Replayer, ReplayOptions, read_log
from hil.resources import dbc_dir
from tests.replay.conftest import EPOCH_S, MS

BUSES = ("vehicle", "plant")


def _tcu(buses: dict[str, can.BusABC]) -> object:
    return node_module.TcuNode(
        buses,
        vehicle_dbc=dbc_dir() / "vehicle.dbc",
        plant_dbc=dbc_dir() / "plant_io.dbc",
        calibration=calibration_module.load_calibration("paper_dsg"),
    )


def _frames(messages: list[can.Message]) -> list[tuple[int, int, bytes]]:
    return [(m.channel, m.arbitration_id, bytes(m.data)) for m in messages]


def test_replaying_the_bench_side_reproduces_the_tcu(tmp_path: Path) -> None:
    log_path = tmp_path / "can.blf"
    recorder = CanRecorder(log_path, list(BUSES), start_epoch_s=EPOCH_S)
    with Bench(BenchConfig(run_tag="replay-tcu-rec"), VirtualClock(), recorder=recorder) as b:
        tcu_buses = {n: open_bus(s) for n, s in b.bus_specs.items()}
        b.add_node(_tcu(tcu_buses))  # type: ignore[arg-type]
        b.inputs.selector = 3
        b.inputs.brake_pressure_bar = 30.0
        b.run(500 * MS)
        b.inputs.brake_pressure_bar = 0.0
        b.inputs.pedal_pct = 30.0
        b.run(1500 * MS)
        for bus in tcu_buses.values():
            bus.shutdown()
        recorder.close()
    recorded = [m for m in can.BLFReader(log_path) if m.is_rx]  # what the TCU sent
    assert len({m.arbitration_id for m in recorded}) >= 5

    # replay the bench's frames at their bench times onto a fresh TCU, polled like the bench's
    opts = (("preserve_timestamps", True),)
    send = {n: open_bus(BusSpec(n, "virtual", f"replay-tcu-{n}", opts)) for n in BUSES}
    tcu_side = {n: open_bus(BusSpec(n, "virtual", f"replay-tcu-{n}")) for n in BUSES}
    spy = {n: open_bus(BusSpec(n, "virtual", f"replay-tcu-{n}")) for n in BUSES}
    try:
        tcu = _tcu(tcu_side)
        log = read_log(log_path, ReplayOptions(only="tx", offset_s=0.001))
        Replayer(log, send, VirtualClock(), nodes=[tcu]).run()  # type: ignore[list-item]
        replayed: list[can.Message] = []
        for index, name in enumerate(BUSES):
            while (msg := spy[name].recv(0)) is not None:
                if msg.arbitration_id in {m.arbitration_id for m in recorded if m.channel == index}:
                    msg.channel = index
                    replayed.append(msg)
    finally:
        for bus in (*send.values(), *tcu_side.values(), *spy.values()):
            bus.shutdown()
    for index in range(len(BUSES)):
        want = _frames([m for m in recorded if m.channel == index])
        got = _frames([m for m in replayed if m.channel == index])
        # the bench logs a TCU frame at its next step: the very last ones may be missing
        assert got[: len(want)] == want and 0 <= len(got) - len(want) <= 3, BUSES[index]
