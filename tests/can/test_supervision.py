"""Supervision: DLC, CRC, counter and timeout rules, validity events, recovery after 2 good
frames, and the receiver's filtering and counting."""

from __future__ import annotations

import can
import pytest

from hil.can.codec import BusDatabase, MessageCodec
from hil.can.supervision import BusReceiver, MessageSupervisor, RxReason, SupervisionEvent

MS = 1_000_000


@pytest.fixture
def codec(plant_db: BusDatabase) -> MessageCodec:
    return plant_db.by_name("TCU_CLUTCH_CMD")


def cycle_ns(codec: MessageCodec) -> int:
    assert codec.cycle_time_ms is not None
    return codec.cycle_time_ms * MS


class Sender:
    """Frames of one message as a well-behaved ECU sends them."""

    def __init__(self, codec: MessageCodec) -> None:
        self.codec = codec
        self.counter = 0
        self.t = 0

    def next(self, *, skip: int = 0) -> tuple[int, bytes]:
        self.counter = (self.counter + skip) % 15
        payload = self.codec.encode({"Clutch1PressureCmd": 5.0}, self.counter)
        self.counter = self.codec.next_counter(self.counter)
        t = self.t
        self.t += cycle_ns(self.codec)
        return t, payload


def test_invalid_until_first_good_frame(codec: MessageCodec) -> None:
    events: list[SupervisionEvent] = []
    sup = MessageSupervisor(codec, "plant", sink=events.append)
    assert not sup.valid
    assert sup.poll(10**12) is None  # never received: nothing to time out
    t, p = Sender(codec).next()
    assert sup.on_frame(t, p) is RxReason.OK
    assert sup.valid
    assert events == [SupervisionEvent(t, "plant", codec.name, True, "ok")]


def test_counter_sequence_with_wrap_is_accepted(codec: MessageCodec) -> None:
    sup, tx = MessageSupervisor(codec), Sender(codec)
    for _ in range(40):
        assert sup.on_frame(*tx.next()) is RxReason.OK
    assert sup.valid and sup.accepted == 40 and sup.lost_frames == 0


def test_one_lost_frame_is_tolerated_and_counted(codec: MessageCodec) -> None:
    sup, tx = MessageSupervisor(codec), Sender(codec)
    sup.on_frame(*tx.next())
    assert sup.on_frame(*tx.next(skip=1)) is RxReason.OK
    assert sup.valid and sup.lost_frames == 1


@pytest.mark.parametrize(
    ("corrupt", "reason"),
    [
        ("repeat", RxReason.COUNTER_REPEAT),
        ("jump", RxReason.COUNTER_JUMP),
        ("crc", RxReason.BAD_CRC),
        ("short", RxReason.BAD_DLC),
        ("long", RxReason.BAD_DLC),
        ("reserved_counter", RxReason.COUNTER_INVALID),
    ],
)
def test_each_corruption_is_rejected_and_invalidates(
    codec: MessageCodec, corrupt: str, reason: RxReason
) -> None:
    events: list[SupervisionEvent] = []
    sup, tx = MessageSupervisor(codec, "plant", sink=events.append), Sender(codec)
    for _ in range(3):
        sup.on_frame(*tx.next())
    t = tx.t
    if corrupt == "repeat":
        tx.counter = (tx.counter - 1) % 15
        payload = tx.next()[1]
    elif corrupt == "jump":
        payload = tx.next(skip=2)[1]  # delta 3
    elif corrupt == "crc":
        payload = codec.encode({}, tx.counter, corrupt_crc=True)
    elif corrupt == "short":
        payload = tx.next()[1][:-1]
    elif corrupt == "long":
        payload = tx.next()[1] + b"\x00"
    else:
        payload = codec.encode({}, 15)
    assert sup.on_frame(t, payload) is reason
    assert not sup.valid
    assert events[-1] == SupervisionEvent(t, "plant", codec.name, False, reason.value)
    assert sup.rejected == {reason.value: 1}


def test_valid_again_only_after_two_consecutive_good_frames(codec: MessageCodec) -> None:
    events: list[SupervisionEvent] = []
    sup, tx = MessageSupervisor(codec, sink=events.append), Sender(codec)
    sup.on_frame(*tx.next())
    sup.on_frame(tx.t, codec.encode({}, tx.counter, corrupt_crc=True))
    assert not sup.valid
    sup.on_frame(*tx.next(skip=1))  # good (the bad frame used one counter value)
    assert not sup.valid
    sup.on_frame(tx.t, codec.encode({}, tx.counter, corrupt_crc=True))  # run broken
    sup.on_frame(*tx.next(skip=1))
    assert not sup.valid
    t, p = tx.next()
    sup.on_frame(t, p)
    assert sup.valid
    assert [(e.valid, e.reason) for e in events] == [
        (True, "ok"),
        (False, "bad_crc"),
        (True, "ok"),
    ]
    assert events[-1].time_ns == t


def test_counter_jump_resynchronises(codec: MessageCodec) -> None:
    sup, tx = MessageSupervisor(codec), Sender(codec)
    sup.on_frame(*tx.next())
    assert sup.on_frame(*tx.next(skip=5)) is RxReason.COUNTER_JUMP
    assert sup.on_frame(*tx.next()) is RxReason.OK  # delta 1 from the jumped-to counter
    assert sup.on_frame(*tx.next()) is RxReason.OK
    assert sup.valid


def test_timeout_is_factor_times_cycle(plant_db: BusDatabase) -> None:
    for name in ("TCU_CLUTCH_CMD", "MECH_TEMPS"):
        codec = plant_db.by_name(name)
        timeout = codec.timeout_factor * cycle_ns(codec)
        sup = MessageSupervisor(codec, "plant")
        payload = codec.encode({}, 0)
        sup.on_frame(1000, payload)
        assert sup.poll(1000 + timeout) is None and sup.valid
        event = sup.poll(1000 + timeout + 1)
        assert event == SupervisionEvent(1000 + timeout + 1, "plant", name, False, "timeout")
        assert sup.poll(1000 + 10 * timeout) is None  # reported once


def test_after_timeout_any_counter_then_two_good_frames(codec: MessageCodec) -> None:
    events: list[SupervisionEvent] = []
    sup, tx = MessageSupervisor(codec, sink=events.append), Sender(codec)
    sup.on_frame(*tx.next())
    tx.t += 100 * cycle_ns(codec)
    t, p = tx.next(skip=7)
    assert sup.on_frame(t, p) is RxReason.OK  # the timeout is noticed on the frame itself
    assert [e.reason for e in events] == ["ok", "timeout"]
    assert not sup.valid
    sup.on_frame(*tx.next())
    assert sup.valid


def test_message_without_e2e_checks_dlc_and_timeout_only(vehicle_db: BusDatabase) -> None:
    codec = vehicle_db.by_name("TCU_DISPLAY")
    assert codec.e2e is None
    sup = MessageSupervisor(codec)
    for t in range(5):
        assert sup.on_frame(t, b"\x12\x34") is RxReason.OK  # same payload: no counter check
    assert sup.on_frame(6, b"\x12") is RxReason.BAD_DLC
    assert sup.timeout_ns == codec.timeout_factor * cycle_ns(codec)


def test_message_without_cycle_time_never_times_out(motorola_db: BusDatabase) -> None:
    codec = motorola_db.by_name("NEG")
    sup = MessageSupervisor(codec)
    sup.on_frame(0, bytes(codec.length))
    assert sup.timeout_ns is None and sup.poll(10**15) is None and sup.valid


# ---------------------------------------------------------------- BusReceiver


def frame(arbitration_id: int, data: bytes, **kw: object) -> can.Message:
    return can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False, **kw)  # type: ignore[arg-type]


@pytest.fixture
def receiver(plant_db: BusDatabase) -> BusReceiver:
    ids = [plant_db.by_name(n).frame_id for n in ("TCU_CLUTCH_CMD", "TCU_RAIL_CMD")]
    return BusReceiver("plant", plant_db, ids)


def test_receiver_decodes_accepted_frames(receiver: BusReceiver, codec: MessageCodec) -> None:
    payload = codec.encode({"Clutch1PressureCmd": 12.34, "Clutch2PressureCmd": 0.5}, 0)
    result = receiver.accept(frame(codec.frame_id, payload), 0)
    assert result is not None
    got_codec, values = result
    assert got_codec is codec and values == codec.decode(payload)
    assert receiver.is_valid(codec.frame_id)


def test_receiver_rejections_are_counted_by_reason(
    receiver: BusReceiver, plant_db: BusDatabase, codec: MessageCodec
) -> None:
    fid = codec.frame_id
    good = codec.encode({}, 0)
    tx_only = plant_db.by_name("MECH_SPEEDS")  # in the DBC but sent, not received, by the bench
    cases = [
        (frame(fid, good), RxReason.OK),
        (can.Message(arbitration_id=fid, data=good, is_extended_id=True), RxReason.WRONG_ID_TYPE),
        (frame(fid, b"", is_remote_frame=True, dlc=8), RxReason.REMOTE_FRAME),
        (can.Message(is_error_frame=True), RxReason.ERROR_FRAME),
        (frame(fid, good, is_fd=True), RxReason.FD_MISMATCH),
        (frame(tx_only.frame_id, tx_only.encode({}, 0)), RxReason.UNKNOWN_ID),
        (frame(0x7FF, b""), RxReason.UNKNOWN_ID),
        (frame(fid, codec.encode({}, 0)), RxReason.COUNTER_REPEAT),
    ]
    for i, (msg, expected) in enumerate(cases):
        result = receiver.accept(msg, i * MS)
        assert (result is not None) == (expected is RxReason.OK), expected
    counts = receiver.counts
    assert counts["received"] == len(cases)
    expected_rejected: dict[str, int] = {}
    for _, reason in cases[1:]:
        expected_rejected[reason.value] = expected_rejected.get(reason.value, 0) + 1
    assert counts["rejected"] == expected_rejected
    assert counts["accepted"] == 1
    per_message = counts["messages"][codec.name]  # type: ignore[index]
    assert per_message["accepted"] == 1
    # only the FD mismatch and the counter repeat were data frames of the message: invalidating
    assert [e.reason for e in receiver.pending_events()] == ["ok", "fd_mismatch"]


def test_events_are_handed_out_once(receiver: BusReceiver, codec: MessageCodec) -> None:
    receiver.accept(frame(codec.frame_id, codec.encode({}, 0)), 0)
    first = receiver.pending_events()
    assert [e.valid for e in first] == [True]
    assert receiver.pending_events() == []
    timeout = codec.timeout_factor * cycle_ns(codec)
    events = receiver.poll(timeout + 1)
    assert [(e.message, e.valid, e.reason) for e in events] == [(codec.name, False, "timeout")]
    assert receiver.poll(timeout + 2) == []
    assert receiver.event_count == 2  # counted; none kept once handed out


def test_receiver_rejects_unknown_rx_id(plant_db: BusDatabase) -> None:
    from hil.errors import DbcError

    with pytest.raises(DbcError, match="0x7FF"):
        BusReceiver("plant", plant_db, [0x7FF])
