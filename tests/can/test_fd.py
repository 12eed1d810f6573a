"""CAN FD: frames up to 64 bytes padded to an FD length, BRS, FD and classic buses, supervision,
the BLF log, and bus load at both bitrates."""

from __future__ import annotations

from pathlib import Path

import can
import pytest

from hil.can.busload import bus_load, fd_frame_bits, frame_time_s
from hil.can.codec import BusDatabase, MessageSettings, fd_frame_length
from hil.can.frame import Frame
from hil.can.supervision import BusReceiver
from hil.errors import DbcError
from hil.recorder import CanRecorder

HEADER = (
    'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: BENCH TCU\n\n'
    "BO_ 256 FD9: 9 BENCH\n"
    ' SG_ A : 0|16@1+ (1,0) [0|65535] "" TCU\n'
    ' SG_ B : 64|8@1+ (1,0) [0|255] "" TCU\n\n'
    "BO_ 257 FD64: 64 BENCH\n"
    ' SG_ C : 0|32@1+ (1,0) [0|4294967295] "" TCU\n'
    ' SG_ D : 504|8@1+ (1,0) [0|255] "" TCU\n\n'
    "BO_ 258 CLASSIC: 8 BENCH\n"
    ' SG_ E : 0|8@1+ (1,0) [0|255] "" TCU\n\n'
    'BA_DEF_ BO_  "VFrameFormat" ENUM  "StandardCAN","ExtendedCAN","reserved","reserved",'
    '"reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved",'
    '"reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";\n'
    'BA_DEF_DEF_  "VFrameFormat" "StandardCAN";\n'
    'BA_ "VFrameFormat" BO_ 256 14;\nBA_ "VFrameFormat" BO_ 257 14;\n'
)


@pytest.fixture
def fd_dbc(tmp_path: Path) -> Path:
    path = tmp_path / "fd.dbc"
    path.write_text(HEADER)
    return path


def test_fd_lengths_round_up_to_a_dlc() -> None:
    assert [fd_frame_length(n) for n in (0, 8, 9, 12, 13, 33, 48, 49, 64)] == [
        0,
        8,
        12,
        12,
        16,
        48,
        48,
        64,
        64,
    ]


def test_an_fd_database_is_an_fd_bus_and_its_frames_are_padded(fd_dbc: Path) -> None:
    db = BusDatabase.load(fd_dbc)
    assert db.is_fd
    fd9 = db.by_name("FD9")
    assert fd9.is_fd and fd9.length == 9 and fd9.frame_length == 12 and fd9.brs
    payload = fd9.encode({"A": 0x1234, "B": 7})
    frame = Frame.data_frame(0x100, payload, is_fd=True, bitrate_switch=fd9.brs)
    assert bytes(frame.data) == payload + bytes(3) and frame.dlc == 12 and frame.bitrate_switch
    assert fd9.decode(frame.data) == {"A": 0x1234, "B": 7}
    assert fd9.unpacker(["B", "A"])(frame.data) == (7, 0x1234)
    assert db.by_name("CLASSIC").frame_length == 8 and not db.by_name("CLASSIC").brs


def test_supervision_takes_the_padded_frame_and_refuses_a_wrong_dlc_or_kind(fd_dbc: Path) -> None:
    db = BusDatabase.load(fd_dbc)
    fd9 = db.by_name("FD9")
    receiver = BusReceiver("veh", db, [fd9.key])
    payload = fd9.encode({"A": 1})
    good = Frame.data_frame(0x100, payload, is_fd=True, bitrate_switch=True)
    assert receiver.check(good, 0) is fd9
    exact = can.Message(arbitration_id=0x100, data=payload, is_fd=True, is_extended_id=False)
    assert receiver.check(exact, 1_000_000) is fd9  # 9 bytes as a virtual bus passes them
    for data, fd in ((payload + bytes(7), True), (payload[:8], True), (payload[:8], False)):
        msg = can.Message(arbitration_id=0x100, data=data, is_fd=fd, is_extended_id=False)
        assert receiver.check(msg, 2_000_000) is None
    assert receiver.rejected == {"bad_dlc": 2, "fd_mismatch": 1}


def test_an_fd_message_on_a_classic_bus_is_one_line(fd_dbc: Path) -> None:
    with pytest.raises(DbcError) as info:
        BusDatabase.load(fd_dbc, fd=False, messages={"FD64": MessageSettings(cycle_ms=10)})
    text = str(info.value)
    assert "\n" not in text and "message FD64" in text and "classic CAN bus" in text
    said: list[str] = []
    BusDatabase.load(fd_dbc, fd=False, messages={"CLASSIC": MessageSettings()}, warn=said.append)
    said.clear()
    BusDatabase.load(fd_dbc, fd=False, warn=said.append)  # the database alone: warned
    assert any("FD64" in line for line in said)


def test_a_message_longer_than_its_bus_allows_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "long.dbc"
    path.write_text(
        'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: BENCH TCU\n\nBO_ 300 LONG: 12 BENCH\n'
        ' SG_ X : 0|8@1+ (1,0) [0|255] "" TCU\n'
    )
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path, messages={"LONG": MessageSettings(cycle_ms=10)})
    text = str(info.value)
    assert "\n" not in text and "message LONG" in text and "at most 8" in text


def test_fd_frame_bits_of_an_unstuffed_frame() -> None:
    """Id 0x555 and 0x55 bytes alternate: no dynamic stuff bit.  Arbitration SOF..BRS is 17
    bits, the tail (CRC delimiter, ACK, EOF, IFS) 13; the data phase ESI, DLC, 512 data bits,
    stuff count 4, CRC-21 and 7 fixed stuff bits: 549."""
    msg = can.Message(arbitration_id=0x555, data=b"\x55" * 64, is_fd=True, bitrate_switch=True)
    msg.is_extended_id = False
    assert fd_frame_bits(msg) == (30, 549)
    msg.bitrate_switch = False
    assert fd_frame_bits(msg) == (579, 0)
    short = can.Message(
        arbitration_id=0x555,
        data=b"\x55" * 16,
        is_fd=True,
        bitrate_switch=True,
        is_extended_id=False,
    )
    assert fd_frame_bits(short) == (30, 1 + 4 + 128 + 4 + 17 + 6)


def test_fd_frame_bits_with_stuffing_lie_between_bounds() -> None:
    for n in (0, 8, 12, 20, 64):
        for fill in (0x00, 0xFF, 0x0F):
            msg = can.Message(
                arbitration_id=0, data=bytes([fill]) * n, is_fd=True, bitrate_switch=True
            )
            msg.is_extended_id = False
            nominal, fast = fd_frame_bits(msg)
            crc = 17 if n <= 16 else 21
            base_fast = 1 + 4 + 8 * n + 4 + crc + (6 if crc == 17 else 7)
            assert 30 <= nominal <= 30 + 4
            assert base_fast <= fast <= base_fast + (5 + 8 * n + 4) // 4 + 1


def test_bus_load_counts_the_data_phase_at_the_data_bitrate() -> None:
    frames = [
        (
            "veh",
            can.Message(
                timestamp=0.001 * k,
                arbitration_id=0x555,
                data=b"\x55" * 64,
                is_fd=True,
                bitrate_switch=True,
                is_extended_id=False,
            ),
        )
        for k in range(1000)
    ]
    loads = bus_load(frames, {"veh": 500_000}, 1.0, {"veh": 2_000_000})
    expected = 1000 * (30 / 500_000 + 549 / 2_000_000)
    assert loads["veh"].load == pytest.approx(expected)
    assert frame_time_s(frames[0][1], 500_000, 2_000_000) == pytest.approx(expected / 1000)
    assert loads["veh"].as_dict({})["data_bitrate"] == 2_000_000
    slow = bus_load(frames, {"veh": 500_000}, 1.0)  # no data bitrate: all at the nominal one
    assert slow["veh"].load == pytest.approx(1000 * 579 / 500_000)


def test_the_blf_log_keeps_fd_flags_and_payloads(tmp_path: Path) -> None:
    path = tmp_path / "can.blf"
    sent = [
        Frame.data_frame(0x100, bytes(range(9)), is_fd=True, bitrate_switch=True),
        Frame.data_frame(0x101, bytes(range(64)), is_fd=True, bitrate_switch=False),
        Frame.data_frame(0x102, bytes(range(8))),
    ]
    with CanRecorder(path, ["veh"], start_epoch_s=1_704_067_200.0) as rec:
        for i, msg in enumerate(sent):
            rec.log(msg, "veh", False, i * 1_000_000)
    back = list(can.BLFReader(path))
    assert [(m.arbitration_id, m.is_fd, m.bitrate_switch, bytes(m.data)) for m in back] == [
        (0x100, True, True, bytes(range(9)) + bytes(3)),
        (0x101, True, False, bytes(range(64))),
        (0x102, False, False, bytes(range(8))),
    ]


def _socketcan_fd_or_skip(channel: str) -> can.BusABC:
    from hil.can.channels import open_bus, parse_bus_spec
    from hil.errors import BusSpecError

    try:
        return open_bus(parse_bus_spec(f"vehicle=socketcan:{channel}"), fd=True)
    except BusSpecError as exc:
        pytest.skip(f"no SocketCAN channel {channel} here ({exc})")


def test_udp_multicast_carries_fd_frames_with_brs() -> None:
    """python-can's udp_multicast opened as an FD channel, on this machine's loopback."""
    from hil.can.channels import open_bus, parse_bus_spec
    from hil.errors import BusSpecError

    spec = parse_bus_spec("vehicle=udp_multicast:239.74.163.9,port=43199")
    try:
        tx, rx = open_bus(spec, fd=True), open_bus(spec, fd=True)
    except BusSpecError as exc:
        pytest.skip(f"udp_multicast cannot be opened here ({exc})")
    try:
        tx.send(Frame.data_frame(0x123, bytes(range(64)), is_fd=True, bitrate_switch=True))
        got = rx.recv(5.0)
    finally:
        tx.shutdown()
        rx.shutdown()
    assert got is not None and got.is_fd and got.bitrate_switch
    assert bytes(got.data) == bytes(range(64))


def test_socketcan_carries_fd_frames() -> None:
    tx = _socketcan_fd_or_skip("vcan0")
    rx = _socketcan_fd_or_skip("vcan0")
    try:
        tx.send(Frame.data_frame(0x124, bytes(range(48)), is_fd=True, bitrate_switch=True))
        got = rx.recv(5.0)
    finally:
        tx.shutdown()
        rx.shutdown()
    assert got is not None and got.is_fd and bytes(got.data) == bytes(range(48))
