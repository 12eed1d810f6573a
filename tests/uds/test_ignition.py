"""Start-up like a car: terminal 15 on the vehicle bus, operation cycles, and the fault memory
over ignition cycles (confirmation, pending, aging, clear)."""

from __future__ import annotations

from pathlib import Path

import can
import pytest

from hil.bench import Bench, BenchConfig
from hil.can.channels import BusSpec
from hil.clock import VirtualClock
from hil.resources import dbc_dir
from hil.scenario.loader import load_scenario_text
from hil.scenario.runner import RunOptions, run_scenario
from hil.signal_map import load_signal_map
from hil.tcu.calibration import TcuCalibration
from hil.tcu.dtc import Dtc
from hil.tcu.dtc_memory import INITIAL_STATUS, DtcMemory
from hil.tcu.node import TcuNode

MS = 1_000_000
ROOT = Path(__file__).resolve().parents[2]


class _Later:
    """The TCU's own clock: it was powered ``offset_ns`` before the bench started."""

    def __init__(self, node: TcuNode, offset_ns: int) -> None:
        self.node, self.offset_ns = node, offset_ns

    def poll(self, now_ns: int) -> None:
        self.node.poll(now_ns + self.offset_ns)


def _no_ignition_map(tmp_path: Path) -> Path:
    text = (ROOT / "hil" / "tcu" / "default_tcu_map.yaml").read_text()
    lines = [ln for ln in text.splitlines() if "IGNITION" not in ln and "Terminal15" not in ln]
    path = tmp_path / "no_ignition.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _powered_before_the_bench(
    tag: str, cal: TcuCalibration, tcu_map: Path | None
) -> tuple[list[float], TcuNode]:
    """A TCU alone on its buses for 3 s, then a bench starts (ignition off, then on at its
    t = 0, as the runner does); the TCU_STATUS ActiveDtc the bench saw in its first 2 s."""
    channels = {name: f"ign-{tag}-{name}" for name in ("vehicle", "plant")}
    tcu_buses = {
        name: can.Bus(interface="virtual", channel=ch, receive_own_messages=False)
        for name, ch in channels.items()
    }
    node = TcuNode(
        tcu_buses,
        vehicle_dbc=dbc_dir() / "vehicle.dbc",
        plant_dbc=dbc_dir() / "plant_io.dbc",
        calibration=cal,
        tcu_map=tcu_map,
    )
    try:
        for ms in range(3000):
            node.poll(ms * MS)
        specs = {n: BusSpec(n, "virtual", ch) for n, ch in channels.items()}
        seen: list[float] = []
        with Bench(BenchConfig(run_tag=tag, buses=specs), VirtualClock()) as bench:
            bench.add_node(_Later(node, 3000 * MS))
            bench.add_observer(MS, lambda b, t: seen.append(b.observed["tcu_active_dtc"]))
            bench.send_now("ignition", 0.0)
            bench.inputs.selector = 0
            bench.run(2000 * MS)
        return seen, node
    finally:
        for bus in tcu_buses.values():
            bus.shutdown()


def test_a_tcu_powered_before_the_bench_carries_no_dtc_into_the_run(
    cal: TcuCalibration, tmp_path: Path
) -> None:
    """Issue 13's "an external TCU started before the bench carries DTCs into the run": with
    terminal 15 the TCU monitors nothing until the bench switches the ignition on."""
    seen, node = _powered_before_the_bench("with", cal, None)
    assert seen and all(v == 0 or v != v for v in seen), sorted({v for v in seen if v == v})
    assert node.memory.count == 0 and node.ignition_on and node.ignition_cycles == 1
    # the same TCU without the ignition input (how every TCU started before this change): it
    # counted the bench's absence as a fault and the run starts with a DTC active
    seen, node = _powered_before_the_bench("without", cal, _no_ignition_map(tmp_path))
    first_100_ms = [v for v in seen[:100] if v == v]
    assert first_100_ms and all(v != 0 for v in first_100_ms), first_100_ms
    assert Dtc.NO_INPUTS_AT_START in node.memory.stored


def _run(text: str, tmp_path: Path):  # type: ignore[no-untyped-def]
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return run_scenario(load_scenario_text(text, path), tmp_path / "run", RunOptions(plots=False))


def test_the_bench_sends_ignition_off_before_time_zero_and_after_the_run(tmp_path: Path) -> None:
    text = """
scenario: ignition_frames
duration_s: 1
timeline:
  - {at_s: 0.4, ignition: off}
  - {at_s: 0.6, ignition: on}
"""
    result = _run(text, tmp_path)
    codec = load_signal_map().buses["vehicle"].db.by_name("IGNITION")
    frames = [
        (m.timestamp, codec.decode(m.data)["Terminal15"])
        for m in can.BLFReader(tmp_path / "run" / "can.blf")
        if m.arbitration_id == codec.frame_id
    ]
    t0 = frames[0][0]
    values = [v for _, v in frames]
    assert values[0] == 0.0 and frames[0][0] - t0 == 0.0  # off before scenario time 0
    assert values[1] == 1.0  # on from the first cycle
    assert values[-1] == 0.0  # off after the run
    assert 0.0 in values[2:-1] and values[-2] == 1.0  # the timeline's off and on
    assert result.frames["vehicle"]["rejected"] == 0


def test_an_ignition_cycle_restarts_the_strategy_and_delays_monitoring(tmp_path: Path) -> None:
    """Ignition off at 2 s, on at 2.5 s: a new controller, and a message lost within the
    enable delay after ignition on (250 ms) sets nothing, while the same loss later does."""
    text = """
scenario: ignition_cycle
duration_s: 5
timeline:
  - {at_s: 2.0, ignition: off}
  - {at_s: 2.5, ignition: on}
faults:
  - {can: stop, message: ESP_BRAKE, start_s: 2.45, duration_s: 0.25, label: early}
  - {can: stop, message: ESP_WHEELS, start_s: 3.5, duration_s: 0.25, label: later}
checks:
  - {name: early loss ignored, uds_dtc: BRAKE_MSG_LOST, status: testFailedSinceLastClear,
     reported: false, from_s: 2.4}
  - {name: later loss counted, uds_dtc: WHEEL_SPEED_MSG_LOST, status: confirmedDTC,
     after_fault: later, within_ms: 400, poll_ms: 20}
  - {name: TCU back in drive state after the cycle, eventually: tcu_state == 1, from_s: 3.0}
"""
    result = _run(text, tmp_path)
    failed = [(m.name, m.detail) for m in result.checks if not m.passed]
    assert not failed, failed


def test_confirmation_pending_and_aging_over_operation_cycles() -> None:
    memory = DtcMemory(confirm_cycles=2, aging_cycles=2)
    rec = memory.records[Dtc.CLUTCH1_SLIP]
    assert rec.status_byte == INITIAL_STATUS
    memory.start_cycle()
    memory.fail(Dtc.CLUTCH1_SLIP, 1, None)
    assert rec.status.pending and not rec.status.confirmed  # one failed cycle of two
    memory.end_cycle()
    memory.start_cycle()
    assert not rec.status.test_failed and rec.status.pending  # bit 0 is volatile
    assert rec.status.test_not_completed_this_operation_cycle
    memory.fail(Dtc.CLUTCH1_SLIP, 2, None)
    assert rec.status.confirmed and rec.occurrence == 2
    memory.end_cycle()
    memory.start_cycle()
    memory.passed(Dtc.CLUTCH1_SLIP)  # latched: ignored while failed, fine once not failed
    assert not rec.status.test_not_completed_this_operation_cycle
    memory.end_cycle()  # a good cycle: aging 1, pending off
    assert rec.aging == 1 and not rec.status.pending and rec.status.confirmed
    memory.start_cycle()
    memory.end_cycle()  # the test did not run: no aging
    assert rec.aging == 1
    memory.start_cycle()
    memory.passed(Dtc.CLUTCH1_SLIP)
    memory.end_cycle()  # second good cycle: erased
    assert not rec.status.confirmed and rec.occurrence == 0 and memory.count == 0
    assert memory.stored == []


def test_a_latched_code_stays_failed_until_the_cycle_ends() -> None:
    memory = DtcMemory()
    memory.start_cycle()
    memory.fail(Dtc.CLUTCH1_SLIP, 1, None)
    memory.passed(Dtc.CLUTCH1_SLIP)
    assert memory.is_active(Dtc.CLUTCH1_SLIP) and memory.active_dtc == int(Dtc.CLUTCH1_SLIP)
    memory.fail(Dtc.WHEEL_SPEED_MSG_LOST, 2, None)
    memory.passed(Dtc.WHEEL_SPEED_MSG_LOST)  # not latched: heals
    assert memory.active == [Dtc.CLUTCH1_SLIP]
    assert memory.stored == [Dtc.CLUTCH1_SLIP, Dtc.WHEEL_SPEED_MSG_LOST]
    memory.end_cycle()
    memory.start_cycle()
    assert memory.active == [] and memory.count == 2
    memory.clear()
    assert memory.count == 0
    assert {r.status_byte for r in memory.records.values()} == {INITIAL_STATUS}


@pytest.mark.parametrize("bad", [0, 256])
def test_fault_memory_refuses_impossible_thresholds(bad: int) -> None:
    with pytest.raises(ValueError):
        DtcMemory(confirm_cycles=bad) if bad == 0 else DtcMemory(aging_cycles=0)
