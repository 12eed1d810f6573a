"""Container PDUs (AUTOSAR, as cantools models them): each contained PDU a map uses is sent in a
container frame of its own (its short header, then its payload, as cantools packs it) and
received out of any container frame, supervised on its own."""

from __future__ import annotations

import can
import pytest

from hil.can.codec import BusDatabase, MessageSettings, contained_key
from hil.can.frame import Frame
from hil.can.supervision import BusReceiver
from hil.errors import DbcError
from hil.resources import dbc_dir

ARXML = dbc_dir() / "foreign_fd" / "fdx_vehicle.arxml"
MS = 1_000_000


@pytest.fixture(scope="module")
def db() -> BusDatabase:
    used = {name: MessageSettings() for name in ("WheelSpeeds_01", "Brake_01")}
    return BusDatabase.load(ARXML, messages=used)


def _frame(db: BusDatabase, name: str, counter: int, values: dict[str, float]) -> Frame:
    codec = db.by_name(name)
    payload = codec.container_header + codec.encode(values, counter)
    return Frame.data_frame(codec.frame_id, payload, is_fd=codec.is_fd, bitrate_switch=codec.brs)


def test_a_contained_pdu_is_a_codec_of_its_own_in_its_container_s_frames(db: BusDatabase) -> None:
    wheels, brake = db.by_name("WheelSpeeds_01"), db.by_name("Brake_01")
    assert wheels.frame_id == brake.frame_id == 0x110 and wheels.is_fd
    assert wheels.key == contained_key(0x110001) and brake.key == contained_key(0x120001)
    assert wheels.e2e is not None and wheels.e2e.profile == "autosar_p04"
    assert brake.e2e is not None and brake.e2e.profile == "autosar_p05"
    assert wheels.cycle_time_ms == 20 and brake.cycle_time_ms == 20
    container = db.by_name("Chassis_Container_01").cantools_message
    payload = brake.encode({"BrakePressure": 12.5}, 3)
    # the header and payload are what cantools packs for the container
    assert brake.container_header + payload == container.encode([(brake.cantools_message, payload)])


def test_each_contained_pdu_is_supervised_on_its_own(db: BusDatabase) -> None:
    wheels, brake = db.by_name("WheelSpeeds_01"), db.by_name("Brake_01")
    receiver = BusReceiver("veh", db, [wheels.key, brake.key])
    for k in range(5):
        for name, codec in (("WheelSpeeds_01", wheels), ("Brake_01", brake)):
            frame = _frame(db, name, k, {})
            parts = receiver.split(frame)
            assert parts is not None and len(parts) == 1
            assert receiver.check(parts[0], k * 20 * MS) is codec
    assert receiver.is_valid(wheels.key) and receiver.is_valid(brake.key)
    # only the brake PDU goes on: the wheel speeds time out, the brake stays valid
    for k in range(5, 12):
        parts = receiver.split(_frame(db, "Brake_01", k, {}))
        assert parts is not None and receiver.check(parts[0], k * 20 * MS) is brake
        receiver.poll(k * 20 * MS)
    assert not receiver.is_valid(wheels.key) and receiver.is_valid(brake.key)
    # a bad CRC in one PDU invalidates that one only
    bad = bytearray(_frame(db, "Brake_01", 12, {}).data)
    bad[4] ^= 0xFF  # the first CRC byte after the 4-byte header
    parts = receiver.split(Frame.data_frame(0x110, bytes(bad), is_fd=True, bitrate_switch=True))
    assert parts is not None and receiver.check(parts[0], 12 * 20 * MS) is None
    assert not receiver.is_valid(brake.key)
    assert receiver.rejected.get("bad_crc") == 1


def test_a_pdu_the_container_does_not_list_is_rejected(db: BusDatabase) -> None:
    brake = db.by_name("Brake_01")
    receiver = BusReceiver("veh", db, [brake.key])
    stranger = (0x777777).to_bytes(3, "big") + bytes([2]) + b"\x01\x02"
    parts = receiver.split(Frame.data_frame(0x110, stranger, is_fd=True))
    assert parts == [] and receiver.rejected == {"unknown_id": 1}
    other = can.Message(arbitration_id=0x0C0, data=bytes(16), is_fd=True, is_extended_id=False)
    assert receiver.split(other) is None  # not a container frame: checked as it is


def test_the_container_itself_in_a_map_is_one_line_naming_its_pdus() -> None:
    with pytest.raises(DbcError) as info:
        BusDatabase.load(ARXML, messages={"Chassis_Container_01": MessageSettings()})
    text = str(info.value)
    assert "\n" not in text and "WheelSpeeds_01, Brake_01" in text, text
