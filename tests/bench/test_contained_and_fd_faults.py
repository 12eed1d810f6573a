"""CAN faults on contained PDUs and on CAN FD frames act on what they name, and only that.

A receive fault on a contained PDU (AUTOSAR container, ``fdx_vehicle.arxml``) acts on that PDU
once its container frame is split, not on the container frame (whose id no fault names: the
faults used to be looked up by it and never acted); the other PDU of the same frame goes on.  A
delayed PDU is supervised when it is delivered, and a delayed CAN FD frame the bench sends
keeps its bit-rate switch.
"""

from __future__ import annotations

from pathlib import Path
from typing import cast

import can
import pytest

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock
from hil.faults import CanFault, Window
from hil.resources import dbc_dir
from hil.signal_map import load_signal_map

MS = 1_000_000
ARXML = dbc_dir() / "foreign_fd" / "fdx_vehicle.arxml"


@pytest.fixture
def receiving_map(tmp_path: Path) -> Path:
    """The bench on the FD vehicle bus, receiving the two PDUs of Chassis_Container_01."""
    path = tmp_path / "rx_container_map.yaml"
    path.write_text(
        "version: 1\n"
        "buses:\n"
        "  vehicle:\n"
        f"    dbc: {ARXML}\n"
        "    send:\n"
        "      EngineData_01: {EngineSpeed: engine_speed_rpm}\n"
        "    receive:\n"
        "      WheelSpeeds_01:\n"
        "        on_invalid: hold\n"
        "        signals:\n"
        "          WheelSpeedFL: {observe: wheel_fl}\n"
        "      Brake_01:\n"
        "        on_invalid: hold\n"
        "        signals:\n"
        "          BrakePressure: {observe: brake_bar}\n"
    )
    return path


def _run_container_sender(
    bench: Bench, channel: str, duration_ms: int
) -> list[tuple[float, float]]:
    """Step the bench 1 ms at a time while a node sends, every 20 ms, one container frame
    holding both PDUs (the brake pressure is the frame's number, the wheel speed its double);
    the bench's observed (wheel_fl, brake_bar) after each step, by ms."""
    db = bench.map.buses["vehicle"].db
    wheels, brake = db.by_name("WheelSpeeds_01"), db.by_name("Brake_01")
    container = db.by_name("Chassis_Container_01")
    seen = []
    with can.Bus(interface="virtual", channel=channel, fd=True) as tcu:
        for ms in range(duration_ms):
            if ms % 20 == 0:
                k = ms // 20
                payload = (
                    wheels.container_header
                    + wheels.encode({"WheelSpeedFL": 2.0 * k}, k)
                    + brake.container_header
                    + brake.encode({"BrakePressure": float(k)}, k)
                )
                data = payload.ljust(container.frame_length, b"\0")
                tcu.send(
                    can.Message(
                        arbitration_id=container.frame_id,
                        data=data,
                        is_extended_id=False,
                        is_fd=True,
                        bitrate_switch=True,
                    )
                )
            bench.run(1 * MS)
            seen.append((bench.observed["wheel_fl"], bench.observed["brake_bar"]))
    return seen


def _events(bench: Bench, message: str) -> list[str]:
    return [e.reason for e in bench.events if e.message == message and not e.valid]


def test_a_stopped_contained_pdu_times_out_and_its_neighbour_goes_on(receiving_map: Path) -> None:
    fault = CanFault("stop", "vehicle", Window(200 * MS, None), message="Brake_01")
    config = BenchConfig(run_tag="rx-cont-stop", signal_map=receiving_map)
    with Bench(config, VirtualClock(), faults=[fault]) as bench:
        seen = _run_container_sender(bench, "dct-hil-rx-cont-stop-vehicle", 600)
        counts = cast(dict[str, dict[str, int]], bench.rx_counts()["vehicle"]["messages"])
        valid_brake = bench.receivers["vehicle"].is_valid(
            bench.map.buses["vehicle"].db.by_name("Brake_01").key
        )
        dropped = bench.frame_counts()["vehicle"]["dropped_by_fault"]
    assert _events(bench, "Brake_01"), "the stopped PDU never timed out"
    assert not valid_brake
    assert _events(bench, "WheelSpeeds_01") == []
    # the wheel speeds kept coming (frame 29 at 580 ms), the brake pressure held at frame 9
    assert seen[-1] == (2.0 * 29, 9.0)
    assert counts["Brake_01"]["accepted"] == 10 and counts["WheelSpeeds_01"]["accepted"] == 30
    assert dropped == 20  # the brake PDU of frames 10..29, one each


def test_a_delayed_contained_pdu_arrives_late_and_alone(receiving_map: Path) -> None:
    fault = CanFault(
        "delay", "vehicle", Window(200 * MS, 400 * MS), message="Brake_01", delay_ms=10
    )
    config = BenchConfig(run_tag="rx-cont-delay", signal_map=receiving_map)
    with Bench(config, VirtualClock(), faults=[fault]) as bench:
        seen = _run_container_sender(bench, "dct-hil-rx-cont-delay-vehicle", 600)
        counts = cast(dict[str, dict[str, int]], bench.rx_counts()["vehicle"]["messages"])
    # frame 10 leaves at 200 ms: its wheel speed is seen after that step, its brake pressure
    # 10 ms later (the step of 210 ms), and every frame of the window alike
    wheel = {ms: w for ms, (w, _) in enumerate(seen)}
    brake = {ms: b for ms, (_, b) in enumerate(seen)}
    assert wheel[200] == 20.0 and brake[200] == 9.0
    assert brake[209] == 9.0 and brake[210] == 10.0
    assert wheel[380] == 38.0 and brake[380] == 18.0 and brake[390] == 19.0
    assert brake[400] == 20.0  # the fault is over: on time again
    assert _events(bench, "Brake_01") == [] and _events(bench, "WheelSpeeds_01") == []
    assert counts["Brake_01"]["accepted"] == 30 and counts["WheelSpeeds_01"]["accepted"] == 30


_FD_DBC = (
    'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: BENCH TCU\n\n'
    "BO_ 256 FD_BRS: 16 BENCH\n"
    ' SG_ A : 0|16@1+ (1,0) [0|65535] "" TCU\n\n'
    "BO_ 257 FD_NO_BRS: 16 BENCH\n"
    ' SG_ B : 0|16@1+ (1,0) [0|65535] "" TCU\n\n'
    'BA_DEF_ BO_  "GenMsgCycleTime" INT 0 65535;\n'
    'BA_DEF_ BO_  "CANFD_BRS" ENUM  "0","1";\n'
    'BA_DEF_ BO_  "VFrameFormat" ENUM  "StandardCAN","ExtendedCAN","reserved","reserved",'
    '"reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved",'
    '"reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";\n'
    'BA_DEF_DEF_  "GenMsgCycleTime" 0;\n'
    'BA_DEF_DEF_  "CANFD_BRS" "1";\n'
    'BA_DEF_DEF_  "VFrameFormat" "StandardCAN";\n'
    'BA_ "GenMsgCycleTime" BO_ 256 10;\nBA_ "GenMsgCycleTime" BO_ 257 10;\n'
    'BA_ "VFrameFormat" BO_ 256 14;\nBA_ "VFrameFormat" BO_ 257 14;\n'
    'BA_ "CANFD_BRS" BO_ 257 0;\n'
)


@pytest.mark.parametrize("message", ["FD_BRS", "FD_NO_BRS"])
def test_a_delayed_fd_frame_keeps_its_bit_rate_switch(tmp_path: Path, message: str) -> None:
    (tmp_path / "fd.dbc").write_text(_FD_DBC)
    smap = tmp_path / "fd_map.yaml"
    smap.write_text(
        "version: 1\nbuses:\n  vehicle:\n    dbc: fd.dbc\n    send:\n"
        "      FD_BRS: {A: engine_speed_rpm}\n      FD_NO_BRS: {B: engine_speed_rpm}\n"
    )
    fault = CanFault("delay", "vehicle", Window(100 * MS, 200 * MS), message=message, delay_ms=5)
    codec = load_signal_map(smap).buses["vehicle"].db.by_name(message)
    assert codec.is_fd and codec.brs == (message == "FD_BRS")
    frames = []
    config = BenchConfig(run_tag=f"tx-fd-delay-{message}", signal_map=smap)
    with (
        Bench(config, VirtualClock(), faults=[fault]) as bench,
        can.Bus(interface="virtual", channel=f"dct-hil-tx-fd-delay-{message}-vehicle") as tcu,
    ):
        for _ in range(300):
            bench.run(1 * MS)
            while (msg := tcu.recv(0)) is not None:
                if msg.arbitration_id == codec.frame_id:
                    frames.append((bench.now_ns // MS, msg.is_fd, msg.bitrate_switch))
    late = [t for t, _, _ in frames if 100 < t < 200]
    assert late == [t + 5 for t in range(101, 200, 10)]  # the delay acted
    assert len(frames) == 30
    assert {(fd, brs) for _, fd, brs in frames} == {(True, codec.brs)}


def test_a_bad_dlc_on_a_contained_pdu_shortens_that_pdu(receiving_map: Path) -> None:
    # Brake_01 is 16 bytes in a 20-byte slot of its container: one byte short of the PDU is
    # 15 bytes, not the FD length below the container frame's (16, the PDU's own: no fault)
    fault = CanFault("bad_dlc", "vehicle", Window(200 * MS, 300 * MS), message="Brake_01")
    config = BenchConfig(run_tag="rx-cont-dlc", signal_map=receiving_map)
    with Bench(config, VirtualClock(), faults=[fault]) as bench:
        _run_container_sender(bench, "dct-hil-rx-cont-dlc-vehicle", 400)
        rejected = cast(dict[str, int], bench.rx_counts()["vehicle"]["rejected"])
        counts = cast(dict[str, dict[str, int]], bench.rx_counts()["vehicle"]["messages"])
    assert rejected.get("bad_dlc") == 5  # the brake PDUs of frames 10..14
    assert counts["WheelSpeeds_01"]["accepted"] == 20
    assert "Brake_01" in {e.message for e in bench.events if not e.valid}
    assert _events(bench, "WheelSpeeds_01") == []


def test_a_delayed_sent_pdu_holds_back_no_other_pdu_of_its_container() -> None:
    # the bench sends WheelSpeeds_01 and Brake_01 each in a container frame of its own, both
    # with the container's id: a delay of one must not make the other queue behind it
    smap = load_signal_map(dbc_dir() / "foreign_fd" / "fdx_map.yaml")
    db = smap.buses["vehicle"].db
    wheels, brake = db.by_name("WheelSpeeds_01"), db.by_name("Brake_01")
    fault = CanFault(
        "delay", "vehicle", Window(100 * MS, 200 * MS), message="WheelSpeeds_01", delay_ms=15
    )
    heard: dict[str, list[int]] = {"WheelSpeeds_01": [], "Brake_01": []}
    config = BenchConfig(run_tag="tx-cont-delay")
    with (
        Bench(config, VirtualClock(), faults=[fault], signal_map=smap) as bench,
        can.Bus(interface="virtual", channel="dct-hil-tx-cont-delay-vehicle", fd=True) as tcu,
    ):
        for _ in range(300):
            bench.run(1 * MS)
            while (msg := tcu.recv(0)) is not None:
                for codec in (wheels, brake):
                    if msg.arbitration_id == codec.frame_id and bytes(msg.data).startswith(
                        codec.container_header
                    ):
                        heard[codec.name].append(bench.now_ns // MS)
    assert heard["Brake_01"] == list(range(1, 300, 20))  # on time throughout
    late = [t for t in heard["WheelSpeeds_01"] if 100 < t < 200]
    assert late == [t + 15 for t in range(101, 200, 20)]
