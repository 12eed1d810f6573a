"""Frame copies like can.Message, only faster, and travels over the virtual bus unchanged."""

from __future__ import annotations

import copy

import can

from hil.can.frame import Frame


def test_deepcopy_equals_the_original_and_shares_no_data() -> None:
    frame = Frame(arbitration_id=0x123, data=b"\x01\x02\x03", is_extended_id=False,
                  timestamp=1.5, channel="veh", is_fd=False)
    clone = copy.deepcopy(frame)
    assert clone.equals(frame, timestamp_delta=None)
    assert clone.data is not frame.data
    clone.data[0] = 0xFF
    assert frame.data[0] == 0x01


def test_frame_over_the_virtual_bus() -> None:
    with can.Bus(interface="virtual", channel="frame-test") as tx, \
            can.Bus(interface="virtual", channel="frame-test") as rx:
        tx.send(Frame(arbitration_id=0x7FF, data=bytes(range(8)), is_extended_id=False))
        got = rx.recv(1.0)
    assert got is not None
    assert got.arbitration_id == 0x7FF and bytes(got.data) == bytes(range(8))
