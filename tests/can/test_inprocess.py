"""The in-process virtual bus (hil.can.inprocess): python-can's virtual bus to everyone who
uses it, a private copy of each frame for each receiver, made cheaply."""

from __future__ import annotations

import logging
import threading
import uuid

import can
import pytest

from hil.can.channels import BusSpec, open_bus, waiting_probe
from hil.can.frame import Frame
from hil.can.inprocess import InProcessBus


@pytest.fixture
def channel() -> str:
    return f"inprocess-test-{uuid.uuid4().hex[:8]}"


def _frame(data: bytes = b"\x01\x02\x03") -> Frame:
    return Frame.data_frame(0x123, data, timestamp=1.5)


def test_open_bus_gives_it_for_a_virtual_spec_without_options(channel: str) -> None:
    with open_bus(BusSpec("vehicle", "virtual", channel)) as bus:
        assert isinstance(bus, InProcessBus)
        assert isinstance(bus, can.BusABC)
    # python-can options: python-can's own virtual bus, which understands them
    with open_bus(BusSpec("vehicle", "virtual", channel, (("rx_queue_size", 8),))) as bus:
        assert type(bus) is can.interfaces.virtual.VirtualBus


def test_each_receiver_owns_its_frame(channel: str) -> None:
    with InProcessBus(channel) as tx, InProcessBus(channel) as rx1, InProcessBus(channel) as rx2:
        sent = _frame()
        tx.send(sent)
        got1, got2 = rx1.recv(0), rx2.recv(0)
        assert got1 is not None and got2 is not None
        assert got1 is not got2 and got1 is not sent and got1.data is not got2.data
        assert isinstance(got1, can.Message)
        assert (got1.arbitration_id, bytes(got1.data), got1.timestamp, got1.is_rx) == (
            0x123,
            b"\x01\x02\x03",
            1.5,  # the sender's (bench) time, not the wall clock
            True,
        )
        assert got1.channel == channel and got1.dlc == 3 and not got1.is_extended_id
        # what one side changes, no other side sees
        got1.data[0] = 0xEE
        got1.channel = 0
        sent.data[1] = 0xFF
        sent.arbitration_id = 0x7FF
        assert bytes(got2.data) == b"\x01\x02\x03" and got2.channel == channel
        assert got2.arbitration_id == 0x123
        assert tx.recv(0) is None  # not its own frames


def test_receive_own_messages(channel: str) -> None:
    with InProcessBus(channel, receive_own_messages=True) as bus:
        bus.send(_frame())
        assert bus.recv(0) is not None


def test_python_can_virtual_buses_on_the_channel_hear_and_are_heard(channel: str) -> None:
    with (
        InProcessBus(channel) as ours,
        can.Bus(interface="virtual", channel=channel) as theirs,
    ):
        ours.send(_frame(b"\x0a"))
        got = theirs.recv(0)
        assert got is not None and bytes(got.data) == b"\x0a" and got.is_rx
        theirs.send(can.Message(arbitration_id=0x55, data=b"\x0b", is_extended_id=False))
        back = ours.recv(0)
        assert back is not None and back.arbitration_id == 0x55 and bytes(back.data) == b"\x0b"


def test_order_filters_and_the_waiting_probe(channel: str) -> None:
    with InProcessBus(channel) as tx, InProcessBus(channel) as rx:
        waiting = waiting_probe(rx)
        assert waiting is not None and waiting() == 0
        for i in range(5):
            tx.send(Frame.data_frame(0x100 + i, bytes([i])))
        assert waiting() == 5
        assert [rx.recv(0).arbitration_id for _ in range(5)] == [0x100 + i for i in range(5)]  # type: ignore[union-attr]
        assert rx.recv(0) is None and waiting() == 0
        rx.set_filters([{"can_id": 0x102, "can_mask": 0x7FF, "extended": False}])
        for i in range(5):
            tx.send(Frame.data_frame(0x100 + i, bytes([i])))
        # through BusABC.recv: the filter holds (recv(0) gives None for a frame it filters out)
        got = [rx.recv(0) for _ in range(5)]
        assert [m.arbitration_id for m in got if m is not None] == [0x102]
        assert waiting() == 0


def test_recv_logs_as_python_can_does_when_asked(
    channel: str, caplog: pytest.LogCaptureFixture
) -> None:
    with InProcessBus(channel) as tx, InProcessBus(channel) as rx:
        tx.send(_frame())
        with caplog.at_level(can.BusABC.RECV_LOGGING_LEVEL, logger="can.bus"):
            assert rx.recv(0) is not None
        assert any("Received" in r.getMessage() for r in caplog.records)
    logging.getLogger("can.bus").setLevel(logging.NOTSET)


def test_a_blocked_recv_wakes_on_a_send_from_another_thread(channel: str) -> None:
    with InProcessBus(channel) as tx, InProcessBus(channel) as rx:
        got: list[can.Message | None] = []
        started = threading.Event()

        def receive() -> None:
            started.set()
            got.append(rx.recv(timeout=30.0))

        thread = threading.Thread(target=receive)
        thread.start()
        started.wait()
        tx.send(_frame())
        thread.join()
        assert got and got[0] is not None and got[0].arbitration_id == 0x123


def test_a_closed_bus_refuses(channel: str) -> None:
    tx = InProcessBus(channel)
    rx = InProcessBus(channel)
    tx.send(_frame())
    rx.shutdown()
    with pytest.raises(can.CanOperationError):
        rx.recv(0)
    tx.send(_frame())  # nobody listening any more: nothing to deliver, no error
    tx.shutdown()
    with pytest.raises(can.CanOperationError):
        tx.send(_frame())
    assert channel not in can.interfaces.virtual.channels
