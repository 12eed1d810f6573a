"""The bench in virtual time: TX schedule, RX actuation, supervision, safe state, log."""

from __future__ import annotations

import itertools
import random
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path

import can
import pytest

from hil.bench import Bench, BenchConfig
from hil.can.channels import open_bus
from hil.clock import VirtualClock
from hil.recorder import CanRecorder
from tests.bench.fake_tcu import FakeTcu, commands

MS = 1_000_000


@pytest.fixture
def bench(request: pytest.FixtureRequest) -> Iterator[Bench]:
    tag = request.node.name.replace("[", "-").replace("]", "")
    with Bench(BenchConfig(run_tag=tag), VirtualClock()) as b:
        yield b


def test_tx_frames_appear_exactly_at_dbc_cycle_times(bench: Bench) -> None:
    tcu = FakeTcu(bench, commands())
    bench.add_node(tcu)
    bench.run(500 * MS)
    tcu.close()
    times: dict[int, list[int]] = defaultdict(list)
    for t, _, frame_id, _ in tcu.received:
        times[frame_id].append(t)
    expected = {
        codec.frame_id: codec.cycle_time_ms
        for bus in bench.map.buses.values()
        for codec in (s.codec for s in bus.send)
    }
    assert set(times) == set(expected)
    for frame_id, cycle_ms in expected.items():
        stamps = times[frame_id]
        assert stamps[0] == 1 * MS  # with the first step
        assert {b - a for a, b in itertools.pairwise(stamps)} == {cycle_ms * MS}
        assert len(stamps) == (500 - 1) // cycle_ms + 1


def test_counters_and_crcs_of_sent_frames_check_out(bench: Bench) -> None:
    tcu = FakeTcu(bench, commands())
    bench.add_node(tcu)
    bench.run(200 * MS)
    tcu.close()
    by_id = {c.frame_id: c for bus in bench.map.buses.values() for c in (s.codec for s in bus.send)}
    last: dict[int, int] = {}
    for _, _, frame_id, data in tcu.received:
        codec = by_id[frame_id]
        crc_ok, counter = codec.check_e2e(data)
        assert crc_ok, codec.name
        if codec.e2e is None:
            continue
        assert counter is not None
        if frame_id in last:
            assert counter == (last[frame_id] + 1) % codec.e2e.counter_modulo
        last[frame_id] = counter


def test_rx_commands_actuate_the_plant(bench: Bench) -> None:
    # clutch 2 closed (its shaft turns with the engine), 1st selected on the free odd shaft
    tcu = FakeTcu(bench, commands(clutch2=6.0, rails=(-8.0, 0.0, 0.0, 0.0)))
    bench.add_node(tcu)
    bench.run(400 * MS)
    tcu.close()
    assert bench.inputs.clutch2_pressure_cmd_bar == pytest.approx(6.0, abs=0.01)
    assert bench.inputs.rail1_target_mm == pytest.approx(-8.0, abs=0.01)
    sensors = bench.sensors
    assert sensors.clutch2_pressure_bar == pytest.approx(6.0, abs=0.1)
    assert sensors.shaft2_speed_rpm == pytest.approx(sensors.engine_speed_rpm, abs=1.0)
    assert sensors.rail1_position_mm == pytest.approx(-8.0, abs=0.2)
    assert bench.plant.truth.shaft1_gear == 1
    assert bench.observed["tcu_state"] == 1
    assert all(e.valid for e in bench.events)


def test_a_stopped_command_message_brings_the_safe_state_and_returns(bench: Bench) -> None:
    tcu = FakeTcu(bench, commands(clutch1=6.0, clutch2=4.0, rails=(0, 0, -8.0, 0)))
    bench.add_node(tcu)
    bench.run(300 * MS)
    assert bench.sensors.clutch1_pressure_bar > 5.5
    stop_at = bench.now_ns
    tcu.messages["TCU_CLUTCH_CMD"].stopped = True
    tcu.messages["TCU_RAIL_CMD"].stopped = True
    rail_before = bench.sensors.rail3_position_mm
    bench.run(300 * MS)
    invalid = [e for e in bench.events if not e.valid]
    names = {e.message for e in invalid}
    assert names == {"TCU_CLUTCH_CMD", "TCU_RAIL_CMD"}
    clutch_event = next(e for e in invalid if e.message == "TCU_CLUTCH_CMD")
    # timeout = 3 cycles of 10 ms after the last good frame, seen within one step
    assert clutch_event.time_ns - stop_at <= 31 * MS
    assert bench.inputs.clutch1_pressure_cmd_bar == 0.0
    assert bench.inputs.clutch2_pressure_cmd_bar == 0.0
    assert bench.sensors.clutch1_pressure_bar < 0.2  # decayed: the clutch is open
    assert bench.sensors.rail3_position_mm == pytest.approx(rail_before, abs=0.05)  # held
    resume_at = bench.now_ns
    tcu.messages["TCU_CLUTCH_CMD"].stopped = False
    tcu.messages["TCU_RAIL_CMD"].stopped = False
    bench.run(300 * MS)
    tcu.close()
    back = [e for e in bench.events if e.valid and e.time_ns > resume_at]
    assert {e.message for e in back} == {"TCU_CLUTCH_CMD", "TCU_RAIL_CMD"}
    assert bench.inputs.clutch1_pressure_cmd_bar == pytest.approx(6.0, abs=0.01)
    assert bench.sensors.clutch1_pressure_bar > 5.5


def test_corrupted_crc_is_rejected_and_counted(bench: Bench) -> None:
    tcu = FakeTcu(bench, commands(clutch1=6.0))
    bench.add_node(tcu)
    bench.run(100 * MS)
    tcu.messages["TCU_CLUTCH_CMD"].corrupt_crc = True
    bench.run(100 * MS)
    tcu.close()
    counts = bench.rx_counts()["plant"]
    assert counts["rejected"].get("bad_crc", 0) >= 9  # type: ignore[union-attr]
    assert any(
        not e.valid and e.message == "TCU_CLUTCH_CMD" and "crc" in e.reason.lower()
        for e in bench.events
    )
    assert bench.inputs.clutch1_pressure_cmd_bar == 0.0


def test_log_reread_with_python_can_equals_what_went_over_the_bus(tmp_path: Path) -> None:
    log_path = tmp_path / "run.blf"
    recorder = CanRecorder(log_path, ["vehicle", "plant"], start_epoch_s=1_700_000_000.0)
    with Bench(BenchConfig(run_tag="log"), VirtualClock(), recorder=recorder) as bench:
        tcu = FakeTcu(bench, commands(clutch1=2.0))
        bench.add_node(tcu)
        bench.run(300 * MS)
        tcu.close()
        recorder.close()
        counts = bench.frame_counts()
    logged = list(can.BLFReader(log_path))
    channel_names = ["vehicle", "plant"]
    bench_tx = sorted(
        (t, b, i, d) for (t, b, i, d) in tcu.received
    )  # what the bench sent, as the TCU saw it
    log_tx = sorted(
        (
            round((m.timestamp - 1_700_000_000.0) * 1e9 / MS) * MS,
            channel_names[m.channel],
            m.arbitration_id,
            bytes(m.data),
        )
        for m in logged
        if not m.is_rx
    )
    assert log_tx == bench_tx
    log_rx = sorted(
        (channel_names[m.channel], m.arbitration_id, bytes(m.data)) for m in logged if m.is_rx
    )
    tcu_tx = sorted((b, i, d) for (_, b, i, d) in tcu.sent)
    # the last frames the TCU sent after the bench's final receive are not yet received
    assert len(tcu_tx) - len(log_rx) <= len(tcu.messages)
    assert set(log_rx) <= set(tcu_tx)
    assert sum(c["logged"] for c in counts.values()) == len(logged)


def test_garbage_on_the_bus_is_counted_and_never_crashes_the_bench(bench: Bench) -> None:
    """100,000 random frames (ids, DLCs, payloads, stale counters) through the whole bench."""
    rng = random.Random(7)
    tcu = FakeTcu(bench, commands(clutch1=3.0))
    bench.add_node(tcu)
    junk = {name: open_bus(spec) for name, spec in bench.bus_specs.items()}
    real_ids = [0x280, 0x290, 0x200, 0x210, 0x220]
    fed = 0
    for _ in range(500):
        for bus in junk.values():
            for _ in range(100):
                frame_id = rng.choice(real_ids) if rng.random() < 0.5 else rng.randrange(0x800)
                fd = rng.random() < 0.05
                size = 64 if fd else rng.randrange(9)
                data = bytes(rng.randrange(256) for _ in range(size))
                bus.send(
                    can.Message(
                        arbitration_id=frame_id,
                        data=data,
                        is_fd=fd,
                        is_extended_id=False,
                        is_remote_frame=False,
                    )
                )
                fed += 1
        bench.run(1 * MS)
    for bus in junk.values():
        bus.shutdown()
    tcu.close()
    rx = bench.rx_counts()
    total_received = sum(c["received"] for c in rx.values())  # type: ignore[misc]
    accepted = sum(c["accepted"] for c in rx.values())  # type: ignore[misc]
    rejected = sum(sum(c["rejected"].values()) for c in rx.values())  # type: ignore[union-attr]
    foreign = sum(c["foreign"] for c in bench.frame_counts().values())
    assert fed == 100_000
    # random ids hit the bench's own: another sender's frames (a virtual bus never echoes),
    # logged and counted as foreign, not supervised
    assert foreign > 0
    assert sum(c["own_echoes"] for c in bench.frame_counts().values()) == 0
    # random ids hit the UDS response id too: handed to the (absent) tester, not supervised
    diagnostic = sum(c["diagnostic"] for c in bench.frame_counts().values())
    assert diagnostic > 0
    assert total_received + foreign + diagnostic == fed + len(tcu.sent)
    assert accepted + rejected == total_received
    # the real commands still get through between the junk: some were accepted and applied
    clutch = rx["plant"]["messages"]["TCU_CLUTCH_CMD"]  # type: ignore[index]
    assert clutch["accepted"] > 0
    assert bench.steps == 500


def test_rx_faults_act_after_the_log_which_keeps_what_was_on_the_wire(tmp_path: Path) -> None:
    from hil.faults import CanFault, Window

    faults = [
        CanFault("bad_crc", "plant", Window(50 * MS, 100 * MS), message="TCU_CLUTCH_CMD"),
        CanFault(
            "delay", "plant", Window(150 * MS, 200 * MS), message="TCU_RAIL_CMD", delay_ms=3.0
        ),
    ]
    log_path = tmp_path / "rx.blf"
    recorder = CanRecorder(log_path, ["vehicle", "plant"], start_epoch_s=1_700_000_000.0)
    with Bench(
        BenchConfig(run_tag="rxlog"), VirtualClock(), faults=faults, recorder=recorder
    ) as bench:
        tcu = FakeTcu(bench, commands(clutch1=2.0))
        bench.add_node(tcu)
        bench.run(300 * MS)
        tcu.close()
        recorder.close()
        plant = bench.frame_counts()["plant"]
        rejected = bench.rx_counts()["plant"]["rejected"]
    assert plant["dropped_by_fault"] == 0  # corrupted and delayed frames are not lost ones
    assert rejected.get("bad_crc", 0) == 5  # type: ignore[union-attr]
    sent_by_tcu = sorted((i, d) for (_, b, i, d) in tcu.sent if b == "plant")
    logged_rx = sorted(
        (m.arbitration_id, bytes(m.data))
        for m in can.BLFReader(log_path)
        if m.is_rx and m.channel == 1
    )
    assert set(logged_rx) <= set(sent_by_tcu)  # the good CRCs as sent, not the corrupted ones
    assert len(sent_by_tcu) - len(logged_rx) <= len(tcu.messages)


def test_a_code_from_the_bus_reaches_the_plant_as_the_int_it_declares(bench: Bench) -> None:
    """InterventionType decodes to a float; PlantInputs.engine_intervention is an int (the
    compiled plant checks it), and a fraction, which no code is, counts as invalid."""
    orders = commands()
    orders["TCU_ENG_REQ"] = {"InterventionType": 2, "TorqueRequest": 150.0}
    tcu = FakeTcu(bench, orders)
    bench.add_node(tcu)
    bench.run(100 * MS)
    assert bench.inputs.engine_intervention == 2
    assert type(bench.inputs.engine_intervention) is int
    assert bench.inputs.engine_torque_request_nm == pytest.approx(150.0)
    # the same frames, decoded as if the DBC scaled the code to a fraction: the safe value (0)
    key = next(k for k, (rm, _, _) in bench._rx._plans.items() if rm.codec.name == "TCU_ENG_REQ")
    rm, unpack, targets = bench._rx._plans[key]
    bench._rx._plans[key] = (rm, lambda data: (1.5, *unpack(data)[1:]), targets)
    bench.run(100 * MS)
    tcu.close()
    assert bench.inputs.engine_intervention == 0
    assert type(bench.inputs.engine_intervention) is int
    assert bench.inputs.engine_torque_request_nm == pytest.approx(150.0)
