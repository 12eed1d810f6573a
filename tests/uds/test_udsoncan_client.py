"""A tester written with udsoncan's ``Client`` reads, writes and clears what the reference TCU
serves, in virtual time.

udsoncan's Client (its request encoders, response parsers, NRC and response-pending handling,
DID codecs from the TCU's description) talks through a udsoncan connection whose transport is
ISO-TP on a virtual bus beside the TCU; the connection moves virtual time only while it waits
for an answer, so the exchange is the same on any machine (the same client across processes
over udp_multicast in real time is ``benchmarks/bench_cross_process.py``).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator

import pytest
import udsoncan
from udsoncan.client import Client
from udsoncan.connections import BaseConnection
from udsoncan.exceptions import NegativeResponseException
from udsoncan.services import ReadDTCInformation

from hil.tcu.calibration import TcuCalibration
from hil.tcu.dtc import UDS_NUMBERS, Dtc
from hil.uds.description import did_config
from hil.uds.tester import Exchange
from tests.uds.rig import Rig


class VirtualTimeConnection(BaseConnection):
    """A udsoncan connection to the rig's TCU: each request runs the rig (1 ms steps) until its
    exchange is over; the responses (0x78 pending ones too) are then read one by one."""

    def __init__(self, rig: Rig) -> None:
        super().__init__("virtual time")
        self.rig = rig
        self._opened = False
        self._received: deque[bytes] = deque()
        self.exchanges: list[Exchange] = []

    def open(self) -> VirtualTimeConnection:
        self._opened = True
        return self

    def close(self) -> None:
        self._opened = False

    def is_open(self) -> bool:
        return self._opened

    def empty_rxqueue(self) -> None:
        self._received.clear()

    def specific_send(self, payload: bytes, timeout: float | None = None) -> None:
        exchange = self.rig.tester.submit(payload)
        self.exchanges.append(exchange)
        for _ in range(20_000):
            self.rig.run_ms(1)
            if exchange.done_ns is not None:
                break
        self._received.extend(response for _, response in exchange.responses)

    def specific_wait_frame(self, timeout: float | None = None) -> bytes | None:
        return self._received.popleft() if self._received else None


@pytest.fixture
def client(rig: Rig) -> Iterator[Client]:
    config = dict(udsoncan.configs.default_client_config)
    config["data_identifiers"] = did_config()
    config["extended_data_size"] = 1
    # udsoncan's own timeouts are wall-clock ones: generous, the virtual exchange takes ms
    config["request_timeout"] = 60.0
    config["p2_timeout"] = 60.0
    config["p2_star_timeout"] = 60.0
    with Client(VirtualTimeConnection(rig), config=config) as uds:
        yield uds


@pytest.fixture
def connection(client: Client) -> VirtualTimeConnection:
    conn = client.conn
    assert isinstance(conn, VirtualTimeConnection)
    return conn


def test_a_udsoncan_client_reads_writes_and_clears(
    rig: Rig, client: Client, connection: VirtualTimeConnection, cal: TcuCalibration
) -> None:
    for code in (Dtc.WHEEL_SPEED_MSG_LOST, Dtc.BRAKE_MSG_LOST):
        rig.node.memory.fail(code, rig.now, rig.node.controller.snapshot)
    rig.run_ms(100)
    mask = 0x08
    dtcs = client.get_dtc_by_status_mask(mask).service_data.dtcs
    confirmed = {f"0x{d.id:06X}": d.status.get_byte_as_int() for d in dtcs}
    assert set(confirmed) == {"0xC12987", "0xC12187"}  # BRAKE_, WHEEL_SPEED_MSG_LOST
    assert {d.id for d in dtcs} == {
        UDS_NUMBERS[Dtc.WHEEL_SPEED_MSG_LOST],
        UDS_NUMBERS[Dtc.BRAKE_MSG_LOST],
    }
    count = client.get_number_of_dtc_by_status_mask(mask).service_data.dtc_count
    assert count == len(confirmed)

    values = client.read_data_by_identifier([0xF195, 0x0102, 0x0105]).service_data.values
    assert values[0xF195].startswith("DCTHIL REF")
    assert values[0x0105]["dtc_count"] >= count
    assert values[0x0102] == {"actual": 0.0, "target": 0.0}  # no ignition yet: Init

    snap = client.get_dtc_snapshot_by_dtc_number(dtcs[0].id, record_number=0xFF)
    assert sorted(s.did for s in snap.service_data.dtcs[0].snapshots) == [
        0x0100,
        0x0101,
        0x0102,
        0x0103,
    ]
    ext = client.get_dtc_extended_data_by_dtc_number(dtcs[0].id, 0x01)
    assert ext.service_data.dtcs[0].extended_data[0].raw_data[0] >= 1  # occurrences

    session = client.change_session(0x03).service_data
    assert session.p2_server_max == pytest.approx(cal.diagnostics.p2_ms / 1000)
    assert session.p2_star_server_max == pytest.approx(cal.diagnostics.p2_star_ms / 1000)
    client.write_data_by_identifier(0x0110, 42)
    read = client.read_data_by_identifier(0x0110).service_data.values[0x0110]
    assert read["creep_torque"] == 42.0
    client.tester_present()
    with pytest.raises(NegativeResponseException) as refused:
        client.change_session(0x02)
    assert refused.value.response.code == 0x12  # programming: subFunctionNotSupported

    clear = client.clear_dtc(0xFFFFFF)  # answered 0x78 first: udsoncan waits for the final
    assert clear.positive
    assert connection.exchanges[-1].pending_count == 1
    assert client.get_dtc_by_status_mask(0x2F).service_data.dtcs == []
    supported = client.read_dtc_information(ReadDTCInformation.Subfunction.reportSupportedDTCs)
    assert {d.id for d in supported.service_data.dtcs} == set(UDS_NUMBERS.values())
    client.change_session(0x01)
